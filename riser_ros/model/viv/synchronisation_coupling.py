"""The synchronisation model on the riser (``viv.model: synchronisation``): a load hook
(:mod:`~riser_ros.model.loads.load_hook`) with one
:class:`~riser_ros.model.viv.synchronisation.SynchronisationBank` point per interior node, and
the drag amplification of ``viv.drag_amplification``.

In each step of the simulator:

1. before the solve, at every interior node in the current: the relative flow at the
   predicted velocity v* (the drag's predictor, ``sim.predicted_interior_velocity``), the
   bank's cross-flow, in-line and higher-harmonic force at the phases predicted to
   t_{n+1-af} and, with ``chaplin``, the in-line drag's amplification
   k (A_D - 1) |v| (v . l) l, l the ambient current's unit vector, A_D = 1 + 2.3 s + 1.7 s^2
   and s the running RMS cross-flow amplitude over D (Chaplin et al. 2005a, Eq. 4): nodal
   loads [N/m], linear between the nodes like every nodal load of the step;
2. the structural solve;
3. after it the bank's step with the step means of the nodal motion, r_t = (r_n+1 - r_n) / dt
   and r_tt = (r_t,n+1 - r_t,n) / dt; with a drag amplification it follows the bank's cross-flow
   RMS extrapolated to the next load time (second order).

``vandiver`` amplifies the whole drag the same way by 1 + 1.043 (2 s)^0.65 (the wake
oscillator's former option), ``none`` leaves the drag alone. The nodes' motion is that of
the transverse degrees of freedom (with a moving top, without its lifting shape).

The Hermite elements need no neighbour averaging of the kinematics: a nodal force linear
between the nodes carries no mesh-scale (zig-zag) load pattern the phases could pump (the
mesh-refinement test in test/test_viv_synchronisation.py checks it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..loads.hydrodynamics import inline_directions, vandiver_amplification
from .coefficients import chaplin_amplification
from .synchronisation import SynchronisationBank
from .time_step import guard_time_step

if TYPE_CHECKING:
    from ..solver.simulator import Simulator

#: Rows of SynchronisationCoupling.rows: the ambient current (2), its unit vector (2), the
#: amplification, the displacement (2) and velocity (2) at the step's start.
CURRENT, LINE, AMPLIFICATION, START_U, START_V = 0, 2, 4, 5, 7
COUPLING_ROWS = 9
#: ``viv.drag_amplification`` as the kernel's code: none 0, chaplin 1, vandiver 2.
AMPLIFICATION_CODES = {"none": 0, "chaplin": 1, "vandiver": 2}


class SynchronisationCoupling:
    """The synchronisation VIV of one simulator and its load hook (see the module docstring).

    Public: ``bank`` (the interior nodes' :class:`SynchronisationBank`), ``warnings`` (the
    time-step guard's messages, newest last), ``amplification`` (A_D - 1 per interior node,
    (n_nodes - 2,) [-]).
    """

    def __init__(self, sim: "Simulator") -> None:
        cfg, p = sim.config.viv, sim.riser.props
        self.cfg = cfg
        self.diameter = p.outer_diameter
        self.dt = sim.dt
        self.n_nodes = nn = sim.riser.n_nodes
        ni = nn - 2
        self.bank = SynchronisationBank(
            ni, p.outer_diameter, cfg.synchronisation_coefficients(), p.water_density, sim.dt,
            1.0 - sim.params.alpha_f, cfg.rms_window, cfg.threshold_speed, cfg.seed,
            track_amplitude=cfg.drag_amplification != "none")
        self.mode = AMPLIFICATION_CODES[cfg.drag_amplification]
        self.warnings: list[str] = []
        self._sim = sim
        self._u = sim.interior_displacement            # (2, ni) [m], views of the state
        self._v = sim.interior_velocity                # (2, ni) [m/s]
        #: the kernel's rows (COUPLING_ROWS, ni): the ambient current at the nodes [m/s], its
        #: unit vector [-], the amplification A_D - 1 [-], the motion at the step's start
        self.rows = np.zeros((COUPLING_ROWS, ni))
        self._c, self._l = self.rows[CURRENT:CURRENT + 2], self.rows[LINE:LINE + 2]
        self.amplification = self.rows[AMPLIFICATION]
        self._u0, self._v0 = self.rows[START_U:START_U + 2], self.rows[START_V:START_V + 2]
        self._rel = np.zeros((2, ni))
        self._f = np.zeros((2, ni))
        self._vel = np.zeros((2, ni))
        self._acc = np.zeros((2, ni))
        self.set_current(sim.current)

    # -- inputs ----------------------------------------------------------------------------
    def set_current(self, current: np.ndarray) -> None:
        """Follow a nodal current (n_nodes, 2) [m/s]; checks the time step."""
        c = np.ascontiguousarray(np.asarray(current, float)[1:-1].T)
        self._c[:] = c
        self._l[:] = inline_directions(current)[1:-1].T
        self.bank.set_ambient(c)
        self._check_time_step(self.bank.shedding_period_min)

    def _check_time_step(self, t_s: float) -> None:
        guard_time_step(self.dt, t_s, self.bank.coefficients.centre_frequency, self.diameter,
                        "nominal shedding period D_o/(f_0 U_max)", "VIV", self.warnings)

    def reset(self) -> None:
        """Phases back to their seeded start, statistics and amplification cleared."""
        self.bank.reset()
        self.amplification[:] = 0.0
        self.set_current(self._sim.current)

    def inputs_changed(self, sim: "Simulator", changed: frozenset[str]) -> None:
        """Hook: follow a new current, start again after a reset of the simulator."""
        if "reset" in changed:
            self.reset()
        elif "current" in changed:
            self.set_current(sim.current)

    # -- outputs ---------------------------------------------------------------------------
    @property
    def wake_variable(self) -> np.ndarray:
        """cos phi per node (n_nodes,) [-] (0 where off or at the pins)."""
        out = np.zeros(self.n_nodes)
        out[1:-1] = self.bank.phase[0] * self.bank.active
        return out

    @property
    def lift_force(self) -> np.ndarray:
        """The VIV force per unit length at the present phases and motion (n_nodes, 2) [N/m]
        in x, y (cross-flow, in-line and higher harmonic; the drag amplification excluded)."""
        out = np.zeros((self.n_nodes, 2))
        np.subtract(self._c, self._v, out=self._rel)
        out[1:-1] = self.bank.force(self._rel, predict=False).T
        return out

    @property
    def rms_a_over_d(self) -> np.ndarray:
        """Running RMS displacement over D_o (n_nodes, 2) [-], columns in-line and cross-flow
        relative to the ambient current (the cross-flow one is the amplitude the bank uses);
        0 at the pins and where off."""
        out = np.zeros((self.n_nodes, 2))
        out[1:-1] = self.bank.rms_over_d().T
        return out

    @property
    def drag_amplification(self) -> np.ndarray:
        """Drag coefficient factor per node (n_nodes,) [-]: C_D,amp / C_D of the in-line drag
        (chaplin) or of the whole drag (vandiver); 1 with none."""
        out = np.ones(self.n_nodes)
        out[1:-1] += self.amplification
        return out

    # -- stepping --------------------------------------------------------------------------
    def _refresh_amplitude(self) -> None:
        """The drag amplification at the bank's cross-flow RMS extrapolated to the next load
        time."""
        bank = self.bank
        s = bank.sigma_star
        amp = chaplin_amplification(s) if self.mode == 1 else vandiver_amplification(s)
        self.amplification[:] = (amp - 1.0) * bank.active

    def _load(self, velocity: np.ndarray, predict: bool, force: np.ndarray) -> None:
        rel, f = self._rel, self._f
        np.subtract(self._c, velocity, out=rel)
        self.bank.force(rel, predict, out=f)
        if self.mode:   # k (A_D - 1) |v| v: of its in-line part (chaplin), of all (vandiver)
            g = self._sim.drag_factor * self.amplification * np.sqrt(rel[0] * rel[0] + rel[1] * rel[1])
            if self.mode == 1:
                l = self._l
                g *= rel[0] * l[0] + rel[1] * l[1]
                f += g * l
            else:
                f += g * rel
        force[:, 1:-1] += f

    def kernel_terms(self) -> tuple:
        """What the compiled step (solver/compiled_step.py) reads and advances of this hook:
        the bank's state (N_ROWS, ni), this hook's rows (COUPLING_ROWS, ni), the bank's
        parameters (14,), ``svp`` = [amplification code, k [kg/m^2], D_o [m]] and the C_v
        table (A/D, C_v)."""
        b = self.bank
        svp = np.array([float(self.mode), self._sim.drag_factor, self.diameter])
        return b.state, self.rows, b.params, svp, b.table_ad, b.table_cv

    def present_load(self, sim: "Simulator", force: np.ndarray) -> None:
        """Hook: the load at t_n (present phases and velocity) into force (2, n_nodes) [N/m]."""
        self._load(self._v, False, force)

    def before_solve(self, sim: "Simulator", force: np.ndarray) -> None:
        """Hook: the load at t_{n+1-af} into force (2, n_nodes) [N/m]; keeps the motion at
        t_n for the step means."""
        np.copyto(self._u0, self._u)
        np.copyto(self._v0, self._v)
        self._load(sim.predicted_interior_velocity, True, force)

    def after_solve(self, sim: "Simulator") -> None:
        """Hook: the bank's step with the step means of the motion."""
        inv = 1.0 / self.dt
        np.subtract(self._u, self._u0, out=self._vel)
        self._vel *= inv
        np.subtract(self._v, self._v0, out=self._acc)
        self._acc *= inv
        self.bank.advance(self._c, self._vel, self._acc, self._u)
        if self.mode:
            self._refresh_amplitude()


__all__ = ["SynchronisationCoupling", "AMPLIFICATION_CODES"]
