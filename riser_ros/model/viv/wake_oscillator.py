"""A bank of Facchinetti wake oscillators, one per node (docs/physics.md §10).

Each oscillator obeys (Facchinetti, de Langre & Biolley 2004, acceleration coupling)::

    q_tt + eps Omega_f (q^2 - 1) q_t + Omega_f^2 q = (A / D) Y_tt,   Omega_f = 2 pi St U / D

with q the reduced lift coefficient [-], U the normal current speed [m/s], D the outer diameter
[m] and Y_tt [m/s^2] the structural acceleration across the current; the lift per unit length
is f_L = 1/4 rho_w U^2 D C_L0 q [N/m]. Where U <= the threshold speed the oscillator is off:
q and q_t are held at exactly 0 and it gives no lift.

The bank knows nothing about the structure it is coupled to: it is stepped against any
structure (a finite-element riser or a one-degree-of-freedom cylinder) through two calls.

Coupling scheme (second order in dt as a whole)
------------------------------------------------
The structure is advanced by the generalized-alpha method, which balances the loads at
t_{n+1-af}. One step of the coupled system is:

1. :meth:`WakeOscillators.predict_lift_variable`: q* = q_n + (1 - af) dt q_t,n, an estimate of
   q(t_{n+1-af}) with an O(dt^2) error. The structure is solved with the lift of q*, exactly as
   the explicit part of the drag is evaluated at the predicted velocity; an O(dt^2) load error
   per step keeps the structural update second order.
2. The structure is solved for t_{n+1}.
3. :meth:`WakeOscillators.advance` with the increment of the structural velocity across the
   current, dY_t = Y_t,n+1 - Y_t,n [m/s], now known (:meth:`~WakeOscillators.advance_forced`
   takes (A/D) dY_t already formed). The oscillator takes a trapezoidal (Crank-Nicolson) step.
   The forcing enters as the exact integral of (A/D) Y_tt over the step, (A/D) dY_t, so only
   the generalized-alpha velocity (second order at t_n) is needed, not its acceleration
   variable (for am != af only a first-order estimate of the acceleration at t_n, and the
   carrier of the scheme's (-1)^n parasitic mode, which cancels in the velocity increment at
   rho_inf = 1). The van der Pol damping
   coefficient eps Omega_f (q^2 - 1) is frozen at the midpoint prediction
   q_m = q_n + dt/2 q_t,n (error O(dt^2)), which makes the trapezoidal step linear, so each
   node's update is the closed-form scalar solve::

       c  = dt/2 eps Omega_f (q_m^2 - 1),   w = (dt/2)^2 Omega_f^2
       q_t,n+1 = [q_t,n (1 - c - w) - dt Omega_f^2 q_n + (A/D) dY_t] / (1 + c + w)
       q_n+1   = q_n + dt/2 (q_t,n + q_t,n+1)

   A frozen coefficient with O(dt^2) error gives an O(dt^3) local error, so the oscillators,
   and with them the coupled system, converge at second order (test/test_viv_oscillator.py
   measures the rate against a tight-tolerance Runge-Kutta solution). The trapezoidal rule is
   A-stable for the linear part; the only explicit coupling is the lift predictor, stable for
   the time steps the model needs anyway (dt <= T_s / 200, docs/physics.md §8).

Arrays hold one value per oscillator, shape (n,). The state update allocates nothing.
"""

from __future__ import annotations

import math

import numpy as np


class WakeOscillators:
    """n independent wake oscillators stepped by a fixed dt.

    Parameters: n [-]; diameter D [m]; strouhal St [-]; eps [-]; coupling A [-];
    threshold_speed [m/s]; dt [s]; predict_fraction: the fraction of the step at which the
    structure balances its loads, 1 - af for generalized-alpha [-]; seed and
    initial_amplitude: an oscillator that switches on starts from q = initial_amplitude x
    uniform(-1, 1) drawn from ``numpy.random.Generator(seed)``, q_t = 0.

    State: ``q`` (n,) [-] and ``q_t`` (n,) [1/s] (views; exactly 0 where off); ``active``
    (n,) bool; ``omega`` (n,) Omega_f [rad/s] (0 where off).
    """

    def __init__(self, n: int, diameter: float, strouhal: float, eps: float, coupling: float,
                 threshold_speed: float, dt: float, predict_fraction: float = 0.5,
                 seed: int = 0, initial_amplitude: float = 0.1) -> None:
        if int(n) != n or n < 1:
            raise ValueError(f"number of oscillators must be a positive integer, got {n!r}")
        for name, v in (("diameter", diameter), ("strouhal", strouhal), ("eps", eps),
                        ("threshold_speed", threshold_speed), ("dt", dt)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"wake oscillator {name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(coupling) and coupling >= 0):
            raise ValueError(f"wake oscillator coupling must be finite and >= 0, got {coupling!r}")
        if not 0.0 <= predict_fraction <= 1.0:
            raise ValueError(f"predict_fraction must be in [0, 1], got {predict_fraction!r}")
        if not (math.isfinite(initial_amplitude) and initial_amplitude >= 0):
            raise ValueError(f"initial_amplitude must be finite and >= 0, "
                             f"got {initial_amplitude!r}")
        self.n = int(n)
        self.diameter = float(diameter)
        self.strouhal = float(strouhal)
        self.eps = float(eps)
        self.coupling = float(coupling)
        self.threshold_speed = float(threshold_speed)
        self.dt = float(dt)
        self.predict_fraction = float(predict_fraction)
        self.seed = int(seed)
        self.initial_amplitude = float(initial_amplitude)
        n = self.n
        self.q = np.zeros(n)
        self.q_t = np.zeros(n)
        self._qm = np.zeros(n)
        self.active = np.zeros(n, bool)
        self.omega = np.zeros(n)
        self.speed = np.zeros(n)
        # per-node constants of the closed-form step
        self._tau = np.full(n, self.predict_fraction * self.dt)
        self._half = np.full(n, 0.5 * self.dt)
        self._heo = np.zeros(n)       # dt/2 eps Omega
        self._p = np.ones(n)          # 1 - (dt/2)^2 Omega^2 + dt/2 eps Omega
        self._s = np.ones(n)          # 1 + (dt/2)^2 Omega^2 - dt/2 eps Omega
        self._dto2 = np.zeros(n)      # dt Omega^2
        self._kappa = np.zeros(n)     # A / D where on, else 0
        self._t1 = np.zeros(n)
        self._t2 = np.zeros(n)
        self._t3 = np.zeros(n)
        self._forcing = np.zeros(n)
        self.rng = np.random.default_rng(self.seed)

    # -- configuration ---------------------------------------------------------------------
    def kernel_arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays the compiled step (solver/compiled_step.py) advances in place: q, q_t and
        the integration constants (tau, half, heo, p, s, dt/2)."""
        return (self.q, self.q_t, self._tau, self._half, self._heo, self._p, self._s,
                self._dto2)

    def reset(self) -> None:
        """Back to the initial state: all off, the generator re-seeded. Call :meth:`set_speed`
        next to switch the oscillators in the current on (and seed them)."""
        self.q[:] = 0.0
        self.q_t[:] = 0.0
        self.active[:] = False
        self.omega[:] = 0.0
        self.speed[:] = 0.0
        self._kappa[:] = 0.0
        self._update_constants()
        self.rng = np.random.default_rng(self.seed)

    def set_speed(self, speed: np.ndarray) -> None:
        """Set the normal current speed U (n,) [m/s] of every oscillator. Those above the
        threshold are on; one that switches on starts from a seeded random q, one that
        switches off is zeroed."""
        u = np.asarray(speed, dtype=float)
        if u.shape != (self.n,):
            raise ValueError(f"speed of shape {u.shape}: expected ({self.n},)")
        if not math.isfinite(float(u.sum())) or u.min() < 0:   # a NaN or inf makes the sum so
            raise ValueError("oscillator speeds must be finite and >= 0")
        on = u > self.threshold_speed
        if not np.array_equal(on, self.active):
            new = on & ~self.active
            gone = self.active & ~on
            self.q[gone] = 0.0
            self.q_t[gone] = 0.0
            if np.any(new):
                self.q[new] = self.initial_amplitude * self.rng.uniform(-1.0, 1.0,
                                                                        int(new.sum()))
                self.q_t[new] = 0.0
            self.active[:] = on
            self._kappa[:] = np.where(on, self.coupling / self.diameter, 0.0)
        np.multiply(u, on, out=self.speed)
        np.multiply(self.speed, 2.0 * math.pi * self.strouhal / self.diameter, out=self.omega)
        self._update_constants()

    def _update_constants(self) -> None:
        """The per-node constants of the closed-form step from omega (n,) [rad/s]."""
        mul = np.multiply
        mul(self.omega, 0.5 * self.dt * self.eps, out=self._heo)
        mul(self.omega, self.omega, out=self._dto2)
        mul(self._dto2, -0.25 * self.dt**2, out=self._p)      # -w
        self._p += 1.0
        np.subtract(2.0, self._p, out=self._s)                # 1 + w
        self._p += self._heo
        self._s -= self._heo
        self._dto2 *= self.dt

    @property
    def kappa(self) -> np.ndarray:
        """A / D_o where on, 0 where off (n,) [1/m] (a copy)."""
        return self._kappa.copy()

    @property
    def shedding_period_min(self) -> float:
        """The shortest shedding period D / (St U) over the oscillators that are on [s]
        (inf when all are off)."""
        top = float(self.speed.max())
        return self.diameter / (self.strouhal * top) if top > 0 else math.inf

    # -- stepping --------------------------------------------------------------------------
    def predict_lift_variable(self, out: np.ndarray) -> np.ndarray:
        """q* = q_n + predict_fraction dt q_t,n (n,) [-], the second-order estimate of q at
        the time the structure balances its loads; written into ``out`` and returned."""
        np.multiply(self.q_t, self._tau, out=out)
        np.add(out, self.q, out=out)
        return out

    def advance(self, d_velocity: np.ndarray) -> None:
        """One trapezoidal step given the increment over the step of the structural velocity
        across the current (n,) [m/s] (ignored where off)."""
        np.multiply(d_velocity, self._kappa, out=self._forcing)
        self.advance_forced(self._forcing)

    def advance_forced(self, forcing: np.ndarray) -> None:
        """:meth:`advance` with the forcing impulse (A / D) dY_t (n,) [1/s] already formed
        (it must be 0 where an oscillator is off)."""
        mul, add, sub = np.multiply, np.add, np.subtract
        q, r, qm, t1, t2, t3 = self.q, self.q_t, self._qm, self._t1, self._t2, self._t3
        mul(r, self._half, out=qm)
        add(qm, q, out=qm)                 # q_m = q_n + dt/2 q_t,n
        mul(qm, qm, out=t1)
        mul(t1, self._heo, out=t1)         # c' = dt/2 eps Omega q_m^2 (c = c' - dt/2 eps Omega)
        sub(self._p, t1, out=t2)
        mul(t2, r, out=t2)                 # q_t,n (1 - c - w)
        mul(q, self._dto2, out=t3)
        sub(t2, t3, out=t2)
        add(t2, forcing, out=t2)
        add(t1, self._s, out=t1)           # 1 + c + w
        np.divide(t2, t1, out=r)           # q_t,n+1
        mul(r, self._half, out=t3)
        add(qm, t3, out=q)                 # q_n+1 = q_m + dt/2 q_t,n+1

    def lift_per_unit_length(self, water_density: float, lift_coefficient: float,
                             q: np.ndarray | None = None) -> np.ndarray:
        """Lift magnitude 1/4 rho_w U^2 D C_L0 q (n,) [N/m] along the cross-flow direction for
        the present q (or a given q (n,) [-]); 0 where off."""
        qq = self.q if q is None else q
        return 0.25 * water_density * self.speed**2 * self.diameter * lift_coefficient * qq
