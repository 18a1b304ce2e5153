"""The Simulator's outputs (a part of :class:`~.simulator.Simulator`): views of its state.

The outputs of docs/physics.md §11 at the present state: nodal displacements (n_nodes, 3) [m]
and velocities, bending moments (n_nodes, 2) [N m], effective and wall tension (n_nodes,) [N],
the fibre stress (n_nodes,) [Pa] that the plausibility check bounds, the static state under
the present inputs and the largest band current admitted now, the VIV views (wake variable,
lift, running RMS A/D, time-step warnings) and the energy; and what the load hooks read of
the state (interior velocities and their predictor, the drag scale and points, the tensions
the matrices were built at). Each reads the state the simulator holds (its ``_u``, ``_v``,
``_t_eff``, ``_viv``, ... see :mod:`.simulator`) and changes nothing.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..loads import hydrodynamics as hyd
from ..structure.outputs import bending_moments, fibre_stress, nodal_displacements
from ..structure.statics import StaticState, solve_static

if TYPE_CHECKING:
    from ..viv.synchronisation_coupling import SynchronisationCoupling
    from ..viv.wake_coupling import VivCoupling


class SimulatorOutputs:
    """The outputs and state views of :class:`~.simulator.Simulator` (a base class of it)."""

    # -- the outputs -------------------------------------------------------------------
    def static_state(self) -> StaticState:
        """Static state under the present current, top tension, flow and top displacement."""
        u = self.riser.props.flow_speed(self._flow_rate)
        st = solve_static(self.riser, self._present_field(), self._top_tension, u, self._kd)
        return st if self._top is None else self._top.static_state(self.riser, st, self.time, u)

    @property
    def current(self) -> np.ndarray:
        """Nodal current (n_nodes, 2) [m/s] (a copy)."""
        return self._current.copy()

    @property
    def flow_rate(self) -> float:
        """Internal flow rate [m^3/s]."""
        return self._flow_rate

    @property
    def top_tension(self) -> float:
        """Applied wall top tension [N]."""
        return self._top_tension

    @property
    def transverse_dofs(self) -> np.ndarray:
        """Transverse DOFs (n_t, 2) [m, rad] of the x and y planes (a view)."""
        return self._u[:self.riser.n_t]

    @property
    def transverse_velocity(self) -> np.ndarray:
        """Transverse DOF velocities (n_t, 2) [m/s, rad/s] (a view)."""
        return self._v[:self.riser.n_t]

    @property
    def displacements(self) -> np.ndarray:
        """Nodal displacements (n_nodes, 3) [m]: u, v, w."""
        r = self.riser
        d = nodal_displacements(r, self._u[:r.n_t], self._u[r.n_t:, 0])
        return d if self._top is None else self._top.add_to_displacements(self.time, d)

    @property
    def velocities(self) -> np.ndarray:
        """Nodal velocities (n_nodes, 3) [m/s]."""
        r = self.riser
        v = nodal_displacements(r, self._v[:r.n_t], self._v[r.n_t:, 0])
        return v if self._top is None else self._top.add_to_displacements(self.time, v, True)

    @property
    def bending_moments(self) -> np.ndarray:
        """Bending moments (n_nodes, 2) [N m]: M_x = EI u_zz, M_y = EI v_zz."""
        m = bending_moments(self.riser, self._u[:self.riser.n_t])
        return m if self._top is None else self._top.add_to_moments(self.time, self.riser, m)

    @property
    def effective_tension(self) -> np.ndarray:
        """Effective tension T_e (n_nodes,) [N] (static profile plus the unsteady-flow term, the
        top tension's variation and, with riser.axial_tension_feedback, the axial strain)."""
        t = self._t_eff.copy()
        if self._tension is not None:
            t += self._tension.tension_change(self)
        return t

    @property
    def wall_tension(self) -> np.ndarray:
        """Wall tension T_w (n_nodes,) [N] (with the variation, as effective_tension)."""
        t = self._t_wall.copy()
        if self._tension is not None:
            t += self._tension.tension_change(self)
        return t

    @property
    def stress(self) -> np.ndarray:
        """Maximum fibre stress (n_nodes,) [Pa]."""
        return fibre_stress(self.riser, self.wall_tension, self.bending_moments)

    @property
    def viv(self) -> VivCoupling | SynchronisationCoupling | None:
        """The VIV state (the synchronisation bank or the wake oscillators, running statistics,
        warnings), None without VIV."""
        return self._viv

    @property
    def wake_variable(self) -> np.ndarray:
        """Wake variable per node (n_nodes,) [-]: q of the wake oscillator, cos phi of the
        synchronisation model; 0 where off or without VIV."""
        return self._viv.wake_variable if self._viv else np.zeros(self.riser.n_nodes)

    @property
    def lift_force(self) -> np.ndarray:
        """VIV force per unit length at the present state (n_nodes, 2) [N/m] in x, y."""
        return self._viv.lift_force if self._viv else np.zeros((self.riser.n_nodes, 2))

    @property
    def rms_a_over_d(self) -> np.ndarray:
        """Running RMS amplitude / D_o (n_nodes, 2) [-], columns in-line and cross-flow
        relative to the local current (zeros without VIV; see viv/wake_coupling.py)."""
        return self._viv.rms_a_over_d if self._viv else np.zeros((self.riser.n_nodes, 2))

    @property
    def viv_warnings(self) -> list[str]:
        """Messages of the VIV time-step guard (dt > T_s / 200), oldest first."""
        return list(self._viv.warnings) if self._viv else []

    def energy(self) -> float:
        """Mechanical energy 1/2 v^T M v + 1/2 u^T K u of both planes and the axial bar [J]
        (about the undeformed state)."""
        u, v = self._u, self._v
        return 0.5 * float(np.sum(v * (self._m @ v)) + np.sum(u * (self._k @ u)))

    @property
    def top_displacement(self) -> np.ndarray:
        """Prescribed displacement of the top pin X(t) (2,) [m] in x, y (zeros at rest)."""
        return np.zeros(2) if self._top is None else self._top.state(self.time)[0].copy()

    @property
    def built_top_tension(self) -> float:
        """The wall top tension [N] the present matrices hold (the applied one unless a
        varying tension refactored them at another)."""
        return self._top_tension + self._tension_offset

    @property
    def built_effective_tension(self) -> np.ndarray:
        """T_e (n_nodes,) [N] the present matrices hold (a copy)."""
        return self._t_eff.copy()

    @property
    def rayleigh_a1(self) -> float:
        """The stiffness-proportional Rayleigh coefficient a1 [s] of the transverse block."""
        return self._rayleigh_a1

    @property
    def present_top_tension(self) -> float:
        """The wall top tension T_top(t) [N] at the present time: the applied one plus its
        variation (riser.tension_amplitude)."""
        if self._tension is None:
            return self._top_tension
        return self._tension.top_tension(self, self.time)

    def band_current_limit(self, z_min: float | None = None, z_max: float | None = None
                           ) -> float:
        """The largest uniform current [m/s] over the band z_min..z_max [m] (default
        current.z_min..z_max) admitted now at the still-water top tension: exact without a top
        spring, a lower bound with one (its tension rise stiffens the riser)
        (:meth:`~.static_admission.StaticAdmission.band_current_limit`)."""
        c, p = self.config.current, self.riser.props
        ramp = self._ramps.get("flow")
        q = self._flow_rate if ramp is None else float(ramp.end)
        return self._admission.band_current_limit(
            self.riser, c.z_min if z_min is None else z_min, c.z_max if z_max is None else z_max,
            self._top_tension, p.flow_speed(q), self._kd)

    # -- what the load hooks read --------------------------------------------------------
    @property
    def drag_factor(self) -> float:
        """k = 1/2 rho_w C_D D_o [kg/m^2] with the current coefficients."""
        p = self.riser.props
        return hyd.drag_factor(p.water_density, self.config.hydro.drag_coefficient,
                               p.outer_diameter)

    @property
    def interior_velocity(self) -> np.ndarray:
        """Transverse velocities of the interior nodes 1..n_nodes-2, plane-major (2, n_nodes - 2)
        [m/s] (row 0 x, row 1 y): a read-only view of the state, valid for the simulator's
        life."""
        return self._readonly(self._v_int)

    @property
    def predicted_interior_velocity(self) -> np.ndarray:
        """The drag predictor v* = v_n + (1 - af) dt a_{n-am} at the interior nodes,
        plane-major (2, n_nodes - 2) [m/s]: the velocity the step's loads are evaluated at,
        valid in a hook's before_solve (a read-only view)."""
        return self._readonly(self._vs[:, 1:self.riser.n_t - 1:2])

    @property
    def interior_displacement(self) -> np.ndarray:
        """Transverse displacements of the interior nodes, plane-major (2, n_nodes - 2) [m]: a
        read-only view of the state, valid for the simulator's life."""
        return self._readonly(self.buf[:, 1:self.riser.n_t - 1:2])

    @property
    def drag_scale(self) -> np.ndarray:
        """Factor on the drag factor k at the interior nodes (n_nodes - 2,) [-]: the step's
        drag is k s(z) |c - v*| (c - v*) with s linear between the nodes and 1 at the pinned
        ends (1 unless a hook sets it, e.g. VIV drag amplification); read-only view."""
        return self._readonly(self._drag_scale)

    @property
    def drag_points(self) -> np.ndarray:
        """Elevations (n_g,) [m] of the Gauss points where the step evaluates the current
        loads (``op.point_force`` (2, n_g) [N/m] holds them in a step); read-only view, valid
        until the current's edges change."""
        return self._readonly(self._quad.z)

    @staticmethod
    def _readonly(a: np.ndarray) -> np.ndarray:
        view = a.view()
        view.flags.writeable = False
        return view
