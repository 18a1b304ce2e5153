"""VIV on the riser: wake oscillators at the nodes, lift across the local current, running RMS
amplitudes and Vandiver's drag amplification (docs/physics.md §10, §8).

A :class:`VivCoupling` is a load hook (:mod:`~riser_ros.model.loads.load_hook`) of one
:class:`~riser_ros.model.solver.simulator.Simulator` with ``viv.enabled``. In each step of the
simulator (the scheme and its second order are in :mod:`~riser_ros.model.viv.wake_oscillator`):

1. the simulator's Morison drag at the predicted velocity carries the per-node factor
   ``sim.drag_scale`` = A_j, Vandiver's amplification (1 without it), so that
   k_j = 1/2 rho_w C_D0 A_j D_o; the implicit part C_t in the matrix keeps its base value, the
   explicit remainder takes the difference, so amplification never refactors;
2. before the solve the lift f_L = 1/4 rho_w U^2 D_o C_L0 q* e_perp is added at every node
   whose normal current speed U exceeds ``viv.threshold_speed``, e_perp = (-c_y, c_x) / |c|,
   q* the oscillator predicted to t_{n+1-af};
3. the structural solve;
4. after it the oscillators' step with the increment of the nodal velocity along e_perp;
5. every ``stride`` steps (at least RMS_SAMPLES_PER_PERIOD samples per shedding period, at
   most MAX_RMS_STRIDE steps apart), exponentially weighted moments of the nodal displacement
   in-line and cross-flow (time constant ``viv.rms_window``, bias-corrected at the start) for
   the running RMS A/D; every AMPLIFICATION_EVERY samples the drag amplification
   A_j = 1 + 1.043 (2 A_rms,j / D_o)^0.65 from the cross-flow RMS (it moves on the scale of
   the RMS window, so refreshing it every few tens of steps loses nothing).

Directions: at a node in still water the in-line direction is that of the speed-weighted mean
current (x when there is no current at all). A current that turns turns e_perp, the lift and
the projection of the velocity that drives the oscillators.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..loads.hydrodynamics import inline_directions, vandiver_amplification
from .time_step import guard_time_step
from .wake_oscillator import WakeOscillators

if TYPE_CHECKING:
    from ..solver.simulator import Simulator

#: Running-RMS samples per shedding period (the sampling stride follows from it) [-].
RMS_SAMPLES_PER_PERIOD = 25
#: Largest sampling stride of the running RMS [steps].
MAX_RMS_STRIDE = 8
#: The drag amplification is refreshed every this many running-RMS samples [-].
AMPLIFICATION_EVERY = 8

_mul, _add, _sub = np.multiply, np.add, np.subtract   # the hooks run every step


class VivCoupling:
    """The VIV state of one simulator and its load hook (see the module docstring).

    Public: ``oscillators`` (:class:`WakeOscillators`, one per node); ``warnings`` (list of
    str, the time-step guard's messages, newest last); ``stride`` [steps] of the running RMS.
    The simulator adds it as a hook when ``viv.enabled``.
    """

    def __init__(self, sim: Simulator) -> None:
        cfg, p = sim.config.viv, sim.riser.props
        self.cfg = cfg
        #: Vandiver's drag amplification (viv.drag_amplification: vandiver)
        self.vandiver = cfg.drag_amplification == "vandiver"
        self.diameter = p.outer_diameter
        self.water_density = p.water_density
        self.dt = sim.dt
        nn = sim.riser.n_nodes
        self.n_nodes = nn
        ni = nn - 2
        self.oscillators = WakeOscillators(
            nn, p.outer_diameter, cfg.strouhal_number, cfg.eps, cfg.coupling,
            cfg.threshold_speed, sim.dt, 1.0 - sim.params.alpha_f, cfg.seed,
            cfg.initial_amplitude)
        self._predict = self.oscillators.predict_lift_variable   # bound, for the hooks
        self._advance = self.oscillators.advance_forced
        self.warnings: list[str] = []
        self._e = np.zeros((2, nn))            # in-line unit vectors, plane-major
        self._ep_int = np.zeros((2, ni))       # (A / D) x cross-flow unit vectors, interior
        self._eswap = np.zeros((2, ni))        # (e_y, -e_y) for the projection
        self._lift_dir = np.zeros((2, nn))     # 1/4 rho U^2 D C_L0 e_perp [N/m]
        self._lift = np.zeros((2, nn))
        self._ones = np.ones(nn)
        self._qs = np.zeros(nn)
        self._dy = np.zeros(nn)                # (A / D) dY_t, 0 at the pinned ends [1/s]
        self._dy_int = self._dy[1:-1]
        self._y_old = np.zeros(ni)             # (A / D) Y_t at the interior nodes [1/s]
        self._y_new = np.zeros(ni)
        self._w2 = np.zeros((2, ni))
        self._w2_rows = (self._w2[0], self._w2[1])
        self._w2b = np.zeros((2, ni))
        self._m1 = np.zeros((2, ni))           # weighted mean of (in-line, cross-flow) [m]
        self._m2 = np.zeros((2, ni))           # weighted mean square [m^2]
        self._weight = 0.0                     # total weight, for the bias correction
        self._count = 0
        self._amp_count = 0
        self.stride = MAX_RMS_STRIDE
        self._alpha = 0.0
        self._amp = np.ones(ni)                # drag amplification C_D / C_D0 [-]
        self._sim = sim
        self._v_int = sim.interior_velocity     # (2, ni) [m/s], views of the state
        self._u_int = sim.interior_displacement  # (2, ni) [m]
        self.set_current(sim.current)

    # -- inputs ----------------------------------------------------------------------------
    def set_current(self, current: np.ndarray) -> None:
        """Directions, oscillator speeds and lift factors for a nodal current (n_nodes, 2)
        [m/s]; checks the time step against the shedding period."""
        mul = np.multiply
        speed = np.hypot(current[:, 0], current[:, 1])
        osc = self.oscillators
        osc.set_speed(speed)
        e, ep, lift = self._e, self._ep_int, self._lift_dir
        e[:] = inline_directions(current).T
        kappa = osc.kappa[1:-1]
        mul(e[1, 1:-1], -1.0, out=ep[0])
        mul(ep[0], kappa, out=ep[0])                    # (A / D) e_perp, 0 where off
        mul(e[0, 1:-1], kappa, out=ep[1])
        self._eswap[0] = e[1, 1:-1]
        mul(e[1, 1:-1], -1.0, out=self._eswap[1])
        magnitude = osc.lift_per_unit_length(self.water_density, self.cfg.lift_coefficient,
                                             self._ones)   # 1/4 rho U^2 D C_L0, 0 where off
        mul(e[1], magnitude, out=lift[0])
        mul(lift[0], -1.0, out=lift[0])
        mul(e[0], magnitude, out=lift[1])
        # the velocity that drives the oscillators, along the new directions (scaled by A / D)
        mul(self._v_int, ep, out=self._w2)
        np.add(self._w2[0], self._w2[1], out=self._y_old)
        t_s = osc.shedding_period_min
        stride = int(t_s / (RMS_SAMPLES_PER_PERIOD * self.dt)) if math.isfinite(t_s) else 0
        self.stride = min(max(stride, 1), MAX_RMS_STRIDE)
        self._alpha = min(self.stride * self.dt / self.cfg.rms_window, 1.0)
        self._check_time_step(t_s)

    def _check_time_step(self, t_s: float) -> None:
        guard_time_step(self.dt, t_s, self.cfg.strouhal_number, self.diameter,
                        "shedding period D_o/(St U_max)", "the wake oscillators",
                        self.warnings)

    def reset(self) -> None:
        """Oscillators back to their seeded start, statistics and amplification cleared."""
        self.oscillators.reset()
        self._m1[:] = 0.0
        self._m2[:] = 0.0
        self._weight = 0.0
        self._count = 0
        self._amp_count = 0
        self._amp[:] = 1.0
        self._sim.set_drag_scale(self._amp)
        self.set_current(self._sim.current)

    def inputs_changed(self, sim: Simulator, changed: frozenset[str]) -> None:
        """Hook: follow a new current, start again after a reset of the simulator."""
        if "reset" in changed:
            self.reset()
        elif "current" in changed:
            self.set_current(sim.current)

    # -- outputs ---------------------------------------------------------------------------
    @property
    def wake_variable(self) -> np.ndarray:
        """q per node (n_nodes,) [-], 0 where the oscillator is off (a copy)."""
        return self.oscillators.q.copy()

    @property
    def lift_force(self) -> np.ndarray:
        """Lift per unit length at the present q (n_nodes, 2) [N/m] in x, y."""
        return (self._lift_dir * self.oscillators.q).T.copy()

    @property
    def rms_a_over_d(self) -> np.ndarray:
        """Running RMS amplitude over D_o (n_nodes, 2) [-]: column 0 in-line, column 1
        cross-flow, relative to the local current at the time of each sample; 0 at the
        pinned ends."""
        out = np.zeros((self.n_nodes, 2))
        if self._weight > 0:
            mean = self._m1 / self._weight
            var = np.maximum(self._m2 / self._weight - mean * mean, 0.0)
            out[1:-1] = np.sqrt(var).T / self.diameter
        return out

    @property
    def drag_amplification(self) -> np.ndarray:
        """Drag coefficient factor C_D / C_D0 per node (n_nodes,) [-] (1 without
        ``viv.drag_amplification: vandiver``)."""
        out = np.ones(self.n_nodes)
        out[1:-1] = self._amp
        return out

    # -- stepping --------------------------------------------------------------------------
    def _sample(self, u_int: np.ndarray) -> None:
        """One sample of the running moments from the interior displacements (2, ni) [m]."""
        mul, add, sub = np.multiply, np.add, np.subtract
        w2, w2b, e = self._w2, self._w2b, self._e[:, 1:-1]
        mul(u_int, e[0], out=w2)                  # (e_x u_x, e_x u_y)
        mul(u_int[::-1], self._eswap, out=w2b)    # (e_y u_y, -e_y u_x)
        add(w2, w2b, out=w2)                      # (in-line, cross-flow)
        a = self._alpha
        self._weight = self._weight * (1.0 - a) + a
        sub(w2, self._m1, out=w2b)
        mul(w2b, a, out=w2b)
        add(self._m1, w2b, out=self._m1)
        mul(w2, w2, out=w2)
        sub(w2, self._m2, out=w2)
        mul(w2, a, out=w2)
        add(self._m2, w2, out=self._m2)
        if self.vandiver:
            self._amp_count += 1
            if self._amp_count >= AMPLIFICATION_EVERY:
                self._amp_count = 0
                self._update_amplification()

    def _update_amplification(self) -> None:
        """Vandiver's factor from the running cross-flow RMS, as the simulator's drag scale."""
        if self._weight > 0:
            mean = self._m1[1] / self._weight
            var = np.maximum(self._m2[1] / self._weight - mean * mean, 0.0)
            self._amp[:] = vandiver_amplification(np.sqrt(var) / self.diameter)
            self._sim.set_drag_scale(self._amp)

    def kernel_terms(self, drag_scale: np.ndarray, drag_factor: float) -> tuple:
        """What the compiled step (solver/compiled_step.py) reads and advances of this hook: the
        lift directions, the oscillators' arrays, the running-RMS and amplification arrays with
        the simulator's ``drag_scale`` (n_nodes,) [-], the counters (3,) (written back with
        :meth:`set_kernel_counters`) and the parameters (6,) with ``drag_factor`` [-]."""
        arrays = (self._ep_int, self._y_old, self._e, self._eswap, self._m1, self._m2, self._amp,
                  drag_scale)
        counters = np.array([self._weight, float(self._count), float(self._amp_count)])
        params = np.array([float(self.stride), self._alpha,
                           1.0 if self.vandiver else 0.0,
                           float(AMPLIFICATION_EVERY), self.diameter, drag_factor])
        return self._lift_dir, self.oscillators.kernel_arrays(), arrays, counters, params

    def set_kernel_counters(self, counters: np.ndarray) -> None:
        """Take back the counters (3,) the compiled step advanced (see :meth:`kernel_terms`)."""
        self._weight, self._count, self._amp_count = (float(counters[0]), int(counters[1]),
                                                      int(counters[2]))

    def present_load(self, sim: Simulator, force: np.ndarray) -> None:
        """Hook: add the lift at the present q into force (2, n_nodes) [N/m]."""
        force += self._lift_dir * self.oscillators.q

    def before_solve(self, sim: Simulator, force: np.ndarray) -> None:
        """Hook: add the lift at q* (predicted to t_{n+1-af}) into force (2, n_nodes) [N/m]."""
        lift = self._lift
        _mul(self._lift_dir, self._predict(self._qs), out=lift)
        _add(force, lift, out=force)

    def after_solve(self, sim: Simulator) -> None:
        """Hook: the oscillators' step, driven by the increment over the step of the velocity
        across the current; every ``stride`` steps a sample of the running moments."""
        y_old, y_new = self._y_old, self._y_new
        _mul(self._v_int, self._ep_int, out=self._w2)
        _add(*self._w2_rows, out=y_new)
        _sub(y_new, y_old, out=self._dy_int)
        self._y_old, self._y_new = y_new, y_old
        self._advance(self._dy)
        count = self._count + 1
        if count >= self.stride:
            count = 0
            self._sample(self._u_int)
        self._count = count
