"""A bank of VIV synchronisation models, one per point of a line (Thorsen, Saevik & Larsen
2014, 2016; the in-line extension of Ulveseter et al. 2018; docs/physics.md §10).

At a point moving with velocity r_t and acceleration r_tt in a horizontal current c [m/s], all
vectors in the horizontal plane (the line's tangent is vertical in the small-slope theory):

- relative flow v = c - r_t, its speed U_n = |v|, the in-line unit vector l = v / U_n and the
  cross-flow unit vector e = t x v / U_n = (-v_y, v_x) / U_n;
- the motion's phases from the velocity and acceleration along e and l, each normalised by its
  running RMS: phi_y = atan2(-y_tt / sigma(y_tt), y_t / sigma(y_t)), phi_x likewise;
- the shedding phase phi [rad], one state per point, dphi/dt = 2 pi (U_n / D) [f_0 + df
  sin(phi_y - phi)]: the shedding locks onto the motion while f D / U_n lies in f_0 +- df;
- the in-line phase phi_x [rad], dphi_x/dt = 2 (dphi/dt) [1 + alpha sin(phi_xd - phi_x)];
- the force per unit length [N/m], with k_v = 1/2 rho_w D:

      f = k_v U_n { [C_v(A/D) cos(phi) + C_hh cos(phi + phi_x)] (-v_y, v_x) + C_vx cos(phi_x) v };

- C_v a function of the running cross-flow amplitude A/D = sqrt(2) sigma(y) / D, y the
  displacement across the *ambient* current (not the relative flow, which turns with the
  response and would read the amplitude low), its mean removed.

The running mean squares are exponential with the time constant ``rms_window`` T_w [s] (fixed
in seconds, so that the results do not depend on dt): m_t = (x^2 - m) / T_w, stepped by the
implicit midpoint rule on the step's midpoint samples, m_n+1 = [m_n (1 - h) + 2 h x_n+1/2^2] /
(1 + h), h = dt / (2 T_w) (second order); the motion's phase takes the ratio
sigma(y_tt) / sigma(y_t) of the midpoint values (m_n + m_n+1) / 2, so it needs no bias
correction; the amplitudes' means and mean squares (of the midpoint displacement) are
bias-corrected by their accumulated weight.

Phases are held as unit vectors (cos phi, sin phi) and advanced by rotation, the rotation's
cosine and sine by their Taylor series to the 7th power (:func:`rotation`; relative error below
3e-5 for an angle of 1 rad, 2e-15 at the 0.03 rad of 200 steps per shedding period), so a step
needs no trigonometric function: the half step's rotation (for the midpoint) and the load
time's (for the prediction) are formed once per step from the new rate and kept; the full
step's is the half step's squared. With a C_v(A/D) table (or when a drag amplification asks
for it, ``track_amplitude``) the cross-flow RMS over D is formed every step and extrapolated
to the next load time, s* = s_n+1 + (1 - af) (s_n+1 - s_n) (second order; held, it would cost
the first).

Time stepping, second order in dt with the generalized-alpha structure (test/test_viv_
synchronisation.py measures the rate):

1. :meth:`SynchronisationBank.force` before the structural solve: the phases predicted to the
   load time t_{n+1-af} with the rates of the last step, phi* = phi_n + (1 - af) dt omega_n-1/2
   (an O(dt^2) error), and U_n, v at the predicted velocity;
2. the structural solve to t_{n+1};
3. :meth:`SynchronisationBank.advance` with the step means of the motion, r_t = (r_n+1 - r_n) /
   dt and r_tt = (r_t,n+1 - r_t,n) / dt, both second order at t_n+1/2 (the generalized-alpha
   acceleration variable belongs to the shifted time t_n + (am - af) dt and would make the
   coupling first order): the explicit midpoint rule phi_n+1 = phi_n + dt omega(t_n+1/2), the
   midpoint phase predicted as phi_n + dt/2 omega_n-1/2 (O(dt^2), so the local error is
   O(dt^3)). The rate omega_n+1/2 is kept for the next step's predictions.

Points where the ambient current is below ``threshold_speed`` are off: no force, phases held.
A point that switches on starts from a phase drawn from ``numpy.random.Generator(seed)``,
uniform in [0, 2 pi), its in-line phase at twice that (a seed varied along the line: equal
phases would excite only the symmetric modes), and from the mean squares of a harmonic motion
of :data:`SEED_AMPLITUDE` D at the nominal frequencies 2 pi f_0 U / D and twice it (the
motion's phase normalised by mean squares that start at zero would be singular at the start
from rest, and cost the start its second order). Arrays hold one value per point, shape (n,), or
a plane-major pair (2, n) (row 0 x, row 1 y).
"""

from __future__ import annotations

import math

import numpy as np

from .coefficients import SynchronisationCoefficients, excitation_at

TWO_PI = 2.0 * math.pi
#: Rows of SynchronisationBank.state: the phase (cos, sin), the in-line phase, the rates,
#: the turns (4 x (cos, sin)), the mean squares (4), the moments (5), C_v, the ambient
#: cross-flow unit vector (2), the speed, 1 where on, the cross-flow RMS over D and its value
#: extrapolated to the next load time.
(PHASE, INLINE_PHASE, RATE, INLINE_RATE, TURN, MS, MOMENTS, EXCITATION, ACROSS, SPEED,
 ON, SIGMA, SIGMA_STAR) = (0, 2, 4, 5, 6, 14, 18, 23, 24, 26, 27, 28, 29)
N_ROWS = 30
#: The motion whose mean squares a point that switches on starts from, over D [-]: small
#: against any VIV response (0.1 D and more), so that the real motion takes over within a
#: fraction of the RMS window.
SEED_AMPLITUDE = 0.01
#: Keeps 0 / 0 away in the normalisations (below the rounding of any non-zero value) [-].
TINY = 1e-300


#: The Taylor series' factors 1/12, 1/30, 1/6, 1/20, 1/42 (multiplied, not divided by).
C12, C30, C6, C20, C42 = 1.0 / 12.0, 1.0 / 30.0, 1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0


def rotation(theta: np.ndarray | float):
    """(cos theta, sin theta) [-] of angles theta [rad] by their Taylor series to theta^7
    (see the module docstring for its accuracy); arrays or floats."""
    t2 = theta * theta
    c = 1.0 - 0.5 * t2 * (1.0 - t2 * C12 * (1.0 - t2 * C30))
    s = theta * (1.0 - t2 * C6 * (1.0 - t2 * C20 * (1.0 - t2 * C42)))
    return c, s


class SynchronisationBank:
    """n synchronisation models stepped by a fixed dt (see the module docstring).

    Parameters: n [-]; diameter D [m]; coefficients (a :class:`SynchronisationCoefficients`);
    water_density rho_w [kg/m^3]; dt [s]; predict_fraction (1 - af of generalized-alpha) [-];
    rms_window T_w [s]; threshold_speed [m/s]; seed; track_amplitude: form the amplitude
    every step without a C_v table too (for a drag amplification).

    State (views of the rows of ``state`` (N_ROWS, n)): ``phase`` (2, n) (cos phi, sin phi), ``inline_phase`` (2, n), ``rate`` and
    ``inline_rate`` (n,) [rad/s] of the last step, ``turn`` (4, 2, n) the rotations by the
    last rates over half a step and over (1 - af) dt (cross-flow, then in-line), mean squares
    ``ms`` (4, n) of y_t [m^2/s^2], y_tt [m^2/s^4], x_t, x_tt, the amplitudes' running
    moments ``moments`` (5, n): weight [-], the weighted mean [m] and
    mean square [m^2] of the displacement along and across the ambient current;
    ``excitation`` C_v (n,) [-]; ``across`` (2, n), ``speed`` (n,) [m/s] and ``on`` (n,) (1
    where on) of the ambient current; ``sigma`` and ``sigma_star`` (n,) the cross-flow RMS over
    D at the step's end and extrapolated to the next load time [-] (with the amplitude
    tracked); ``active`` (n,) bool.
    """

    def __init__(self, n: int, diameter: float, coefficients: SynchronisationCoefficients,
                 water_density: float = 1000.0, dt: float = 1e-3,
                 predict_fraction: float = 0.5, rms_window: float = 2.0,
                 threshold_speed: float = 0.05, seed: int = 0,
                 track_amplitude: bool = False) -> None:
        if int(n) != n or n < 1:
            raise ValueError(f"number of points must be a positive integer, got {n!r}")
        for name, v in (("diameter", diameter), ("water_density", water_density), ("dt", dt),
                        ("rms_window", rms_window), ("threshold_speed", threshold_speed)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"synchronisation model {name} must be finite and > 0, "
                                 f"got {v!r}")
        if not 0.0 <= predict_fraction <= 1.0:
            raise ValueError(f"predict_fraction must be in [0, 1], got {predict_fraction!r}")
        self.n = n = int(n)
        self.diameter = float(diameter)
        self.coefficients = c = coefficients
        self.dt = float(dt)
        self.rms_window = float(rms_window)
        self.threshold_speed = float(threshold_speed)
        self.seed = int(seed)
        self.table_ad, self.table_cv = c.table_arrays()
        inline = c.inline_excitation > 0 or c.harmonic > 0
        self.amplitude_on = bool(track_amplitude or self.table_ad.size > 1)
        h = 0.5 * dt / rms_window
        #: (1/2 rho D, 2 pi / D, f_0, df, C_vx, alpha, C_hh, h = dt / (2 T_w), (1 - af) dt, dt,
        #: in-line phase on, 1 / (1 + h), amplitude tracked, 1 - af) [kg/m^2, 1/m, -, -, -, -,
        #: -, -, s, s, -, -, -, -]
        self.params = np.array([0.5 * water_density * diameter, TWO_PI / diameter,
                                c.centre_frequency, c.half_band, c.inline_excitation,
                                c.inline_alpha, c.harmonic, h, predict_fraction * dt, dt,
                                1.0 if inline else 0.0, 1.0 / (1.0 + h),
                                1.0 if self.amplitude_on else 0.0, predict_fraction])
        #: the whole state in one array (N_ROWS, n), the names below are views of its rows
        #: (one array for the compiled kernel to read)
        self.state = st = np.zeros((N_ROWS, n))
        self.phase = st[PHASE:PHASE + 2]
        self.inline_phase = st[INLINE_PHASE:INLINE_PHASE + 2]
        self.rate = st[RATE]
        self.inline_rate = st[INLINE_RATE]
        self.turn = st[TURN:TURN + 8].reshape(4, 2, n)
        self.ms = st[MS:MS + 4]
        self.moments = st[MOMENTS:MOMENTS + 5]
        self.excitation = st[EXCITATION]
        #: ambient cross-flow unit vectors (2, n) [-], speeds (n,) [m/s], 1 where on
        self.across = st[ACROSS:ACROSS + 2]
        self.speed = st[SPEED]
        self.on = st[ON]
        self.sigma, self.sigma_star = st[SIGMA], st[SIGMA_STAR]
        self.active = np.zeros(n, bool)
        self.reset()

    # -- configuration ---------------------------------------------------------------------
    def reset(self) -> None:
        """All points off, statistics cleared, the generator re-seeded; :meth:`set_ambient`
        switches the points in the current on."""
        self.state[...] = 0.0
        self.phase[0] = self.inline_phase[0] = 1.0
        self.turn[:, 0] = 1.0
        self.active[:] = False
        self.excitation[:] = self.table_cv[0]
        self.rng = np.random.default_rng(self.seed)

    def set_ambient(self, current: np.ndarray) -> None:
        """The ambient current at the points (2, n) [m/s]: points above the threshold speed are
        on (one switching on starts from a seeded phase), the others off and cleared."""
        c = np.asarray(current, float)
        if c.shape != (2, self.n):
            raise ValueError(f"current of shape {c.shape}: expected (2, {self.n})")
        if not math.isfinite(float(c.sum())):
            raise ValueError("the current at the points must be finite")
        speed = np.hypot(c[0], c[1])
        on = speed > self.threshold_speed
        new, gone = on & ~self.active, self.active & ~on
        for idx in (gone, new):
            if np.any(idx):
                for a in (self.rate, self.inline_rate, self.ms, self.moments, self.sigma,
                          self.sigma_star):
                    a[..., idx] = 0.0
                self.turn[:, 0, idx], self.turn[:, 1, idx] = 1.0, 0.0
        if np.any(new):
            phi = self.rng.uniform(0.0, TWO_PI, int(new.sum()))
            self.phase[0, new], self.phase[1, new] = np.cos(phi), np.sin(phi)
            self.inline_phase[0, new] = np.cos(2.0 * phi)
            self.inline_phase[1, new] = np.sin(2.0 * phi)
            omega = TWO_PI * self.coefficients.centre_frequency * speed[new] / self.diameter
            self.rate[new], self.inline_rate[new] = omega, 2.0 * omega
            # the mean squares of a harmonic motion of SEED_AMPLITUDE D at the nominal
            # frequencies: the motion's phase then starts smooth from rest (normalised by
            # zero mean squares it is singular there: its ratio sigma(y_tt) / sigma(y_t) of
            # the first samples, that grow from zero, is O(1) off the continuous one)
            y0 = SEED_AMPLITUDE * self.diameter
            for row, w in ((0, omega), (2, 2.0 * omega)):
                self.ms[row, new] = 0.5 * (y0 * w) ** 2
                self.ms[row + 1, new] = 0.5 * (y0 * w * w) ** 2
            self._set_turns(new, omega, 2.0 * omega)
            self.excitation[new] = self.table_cv[0]
        self.active[:] = on
        self.on[:] = on
        self.speed[:] = np.where(on, speed, 0.0)
        scale = np.where(on, speed, 1.0)
        self.across[0] = np.where(on, -c[1] / scale, 0.0)
        self.across[1] = np.where(on, c[0] / scale, 0.0)

    def _set_turns(self, idx, omega: np.ndarray, omega_x: np.ndarray) -> None:
        half, tau = 0.5 * self.dt, self.params[8]
        for row, w, h in ((0, omega, half), (1, omega, tau), (2, omega_x, half),
                          (3, omega_x, tau)):
            self.turn[row, 0, idx], self.turn[row, 1, idx] = rotation(w * h)

    @property
    def shedding_period_min(self) -> float:
        """The shortest nominal shedding period D / (f_0 U) over the points that are on [s]
        (inf when none is)."""
        top = float(self.speed.max(initial=0.0))
        return self.diameter / (self.coefficients.centre_frequency * top) if top > 0 \
            else math.inf

    # -- outputs -----------------------------------------------------------------------------
    def rms_over_d(self) -> np.ndarray:
        """Running RMS displacement over D (2, n) [-], rows in-line and cross-flow relative to
        the ambient current (0 where off)."""
        w = self.moments[0]
        safe = np.where(w > 0, w, 1.0)
        m1, m2 = self.moments[1::2] / safe, self.moments[2::2] / safe
        return np.where(w > 0, np.sqrt(np.maximum(m2 - m1 * m1, 0.0)), 0.0) / self.diameter

    def _track_amplitude(self) -> None:
        """sigma (the present cross-flow RMS over D), its extrapolation sigma* to the next
        load time and C_v(sqrt(2) sigma*) where on."""
        on = self.active
        new = self.rms_over_d()[1]
        star = np.maximum(new + self.params[13] * (new - self.sigma), 0.0)
        self.sigma_star[:] = np.where(on, star, 0.0)
        self.sigma[:] = np.where(on, new, 0.0)
        if self.table_ad.size > 1:
            cv = excitation_at(math.sqrt(2.0) * self.sigma_star, self.table_ad, self.table_cv)
            np.copyto(self.excitation, cv, where=on)

    # -- stepping ----------------------------------------------------------------------------
    def force(self, rel: np.ndarray, predict: bool = True, out: np.ndarray | None = None
              ) -> np.ndarray:
        """The force per unit length (2, n) [N/m] for the relative flow ``rel`` = c - r_t (2, n)
        [m/s]: at the phases predicted to the load time (``predict``), or at the present ones;
        0 where off. Written into ``out`` if given."""
        kv, cvx, chh = self.params[0], self.params[4], self.params[6]
        c, s = self.phase
        cx, sx = self.inline_phase
        if predict:
            (rc, rs), (rcx, rsx) = self.turn[1], self.turn[3]
            c, s = c * rc - s * rs, s * rc + c * rs
            cx, sx = cx * rcx - sx * rsx, sx * rcx + cx * rsx
        u = np.sqrt(rel[0] * rel[0] + rel[1] * rel[1]) * kv * self.active
        g_cf = u * (self.excitation * c + chh * (c * cx - s * sx))
        g_il = u * cvx * cx
        out = np.empty((2, self.n)) if out is None else out
        out[0] = g_il * rel[0] - g_cf * rel[1]
        out[1] = g_il * rel[1] + g_cf * rel[0]
        return out

    def advance(self, current: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                displacement: np.ndarray) -> None:
        """One step given, at the points, the current (2, n) [m/s], the step means of the
        velocity (r_n+1 - r_n) / dt (2, n) [m/s] and of the acceleration (r_t,n+1 - r_t,n) / dt
        (2, n) [m/s^2] and the displacement at t_n+1 (2, n) [m] (the structure solved).
        With the amplitude tracked, sigma, sigma* and C_v follow."""
        _, k, f0, df, _, alpha, _, h, _, dt, inline, g, _, _ = self.params
        on = self.active
        a1, a2 = (1.0 - h) * g, 2.0 * h * g        # m_n+1 = a1 m_n + a2 x^2
        rel = current - velocity
        un2 = rel[0] * rel[0] + rel[1] * rel[1]
        un = np.sqrt(un2)
        iu2 = 1.0 / (un2 + TINY)
        # U_n times the motion across the relative flow, e = (-v_y, v_x) / U_n (the common
        # factor U_n cancels in the phase; the mean squares take the true values)
        yd = velocity[1] * rel[0] - velocity[0] * rel[1]
        ydd = acceleration[1] * rel[0] - acceleration[0] * rel[1]
        ms = self.ms
        mv = self._mean_square(ms[0], yd * yd * iu2, a1, a2, on)
        ma = self._mean_square(ms[1], ydd * ydd * iu2, a1, a2, on)
        omega = k * un * (f0 + df * self._phase_lag(self.phase, self.turn[0], yd, ydd,
                                                     mv, ma)) * on
        if inline:   # along the relative flow, l = v / U_n
            xd = velocity[0] * rel[0] + velocity[1] * rel[1]
            xdd = acceleration[0] * rel[0] + acceleration[1] * rel[1]
            mv = self._mean_square(ms[2], xd * xd * iu2, a1, a2, on)
            ma = self._mean_square(ms[3], xdd * xdd * iu2, a1, a2, on)
            lag = self._phase_lag(self.inline_phase, self.turn[2], xd, xdd, mv, ma)
            omega_x = 2.0 * omega * (1.0 + alpha * lag)
        else:
            omega_x = 2.0 * omega
        turning = ((self.phase, 0, omega), (self.inline_phase, 2, omega_x))
        for phase, row, w in turning[:2 if inline else 1]:
            ch, sh = rotation(w * (0.5 * dt))
            rc, rs = ch * ch - sh * sh, 2.0 * ch * sh
            c, s = phase
            c1, s1 = c * rc - s * rs, s * rc + c * rs
            fix = 1.5 - 0.5 * (c1 * c1 + s1 * s1)
            phase[0], phase[1] = c1 * fix, s1 * fix
            self.turn[row, 0], self.turn[row, 1] = ch, sh
            self.turn[row + 1, 0], self.turn[row + 1, 1] = rotation(w * self.params[8])
        self.rate[:] = omega
        self.inline_rate[:] = omega_x
        # the amplitudes along and across the ambient current, of the midpoint displacement
        d0 = displacement[0] - (0.5 * dt) * velocity[0]
        d1 = displacement[1] - (0.5 * dt) * velocity[1]
        y = d0 * self.across[0] + d1 * self.across[1]
        x = d0 * self.across[1] - d1 * self.across[0]
        mo = self.moments
        self._mean_square(mo[0], 1.0, a1, a2, on)
        for row, z in ((1, x), (3, y)):
            self._mean_square(mo[row], z, a1, a2, on)
            self._mean_square(mo[row + 1], z * z, a1, a2, on)
        if self.amplitude_on:
            self._track_amplitude()

    @staticmethod
    def _mean_square(m: np.ndarray, sample, a1: float, a2: float, on: np.ndarray
                     ) -> np.ndarray:
        """m (n,) <- its implicit-midpoint step a1 m + a2 ``sample`` (the midpoint value)
        where ``on``; returns m_n + m_n+1 (twice the midpoint value)."""
        new = np.where(on, a1 * m + a2 * sample, m)
        mid = m + new
        m[:] = new
        return mid

    @staticmethod
    def _phase_lag(phase: np.ndarray, turn: np.ndarray, vel: np.ndarray, acc: np.ndarray,
                   ms_v: np.ndarray, ms_a: np.ndarray) -> np.ndarray:
        """sin(phi_m - phi_mid) (n,) [-]: phi_m = atan2(-acc / sigma_a, vel / sigma_v) the
        motion's phase from the velocity and acceleration (n,) (any common factor) and
        (multiples of) their mean squares (n,), phi_mid the phase turned by ``turn`` (2, n)
        (half a step at the last rate). Written as (-acc sigma_v cos phi_mid - vel sigma_a
        sin phi_mid) / sqrt(vel^2 sigma_a^2 + acc^2 sigma_v^2): 0 (no pull) where the point
        does not move; TINY keeps 0 / 0 away (below the rounding of any non-zero value)."""
        (c, s), (rc, rs) = phase, turn
        cm, sm = c * rc - s * rs, s * rc + c * rs
        return ((-acc * np.sqrt(ms_v) * cm - vel * np.sqrt(ms_a) * sm)
                / (np.sqrt(vel * vel * ms_a + acc * acc * ms_v) + TINY))


__all__ = ["SynchronisationBank", "rotation", "TWO_PI", "N_ROWS", "SEED_AMPLITUDE"]
