"""Admission of inputs by their static state: an input the riser cannot stand still under is
refused (no ROS).

A current, flow rate, top tension or drag coefficient can each be valid on its own and still
leave a static state the elastic model cannot represent: fibre stress beyond yield, or a
displacement beyond the riser's length (:mod:`.plausibility`). A run started there is reset
to that same static state at the first output, forever (a reset loop with no outputs). Such an
input is therefore refused as an input, reason ``implausible_static_state``, before it touches
the state; the node keeps its last good input, and ``riser static`` / ``riser sim`` refuse such
a configuration. The limits follow from the riser: :func:`band_current_limit` gives the
largest uniform current over the configured band that is admitted with the present top
tension and flow (the static response is linear in the drag load, k |c| c, so the stress
grows as the square of the speed).

The static state is the one of :func:`~riser_ros.model.structure.statics.solve_static` (current
at rest, no top offset: an offset is bounded by ``top.max_offset`` on its own). The stiffness
factorisation and the axial state are kept per (riser, top tension, flow speed), the quadrature
per set of field edges, so a stream of current messages costs one load vector and one
back-substitution each. With a top spring (``riser.top_spring``) the tension rises with the bow,
so the check takes the fixed point of :func:`~riser_ros.model.structure.statics.solve_static`
itself (a few factorisations), and :func:`band_current_limit` stays the estimate at the
still-water tension, which the spring's stiffening can only make conservative.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse.linalg as spla

from ..loads import hydrodynamics as hyd
from ..loads.current_field import CurrentField, CurrentQuadrature
from ..structure.outputs import bending_moments, nodal_displacements
from ..structure.statics import solve_static
from .inputs import InputError
from .plausibility import implausibility

if TYPE_CHECKING:
    from ..structure.riser import Riser

__all__ = ["ImplausibleInputError", "StaticAdmission", "REASON"]

#: The rejection reason of an input whose static state is implausible.
REASON = "implausible_static_state"


class ImplausibleInputError(InputError):
    """An input under which the riser's static state is itself implausible."""

    def __init__(self, text: str) -> None:
        super().__init__(text, REASON)


class StaticAdmission:
    """Checks the static state of candidate inputs; holds the factorisations it reuses."""

    def __init__(self) -> None:
        self._key: tuple | None = None
        self._solve = None
        self._axial: np.ndarray | None = None
        self._wall: np.ndarray | None = None
        self._quad: CurrentQuadrature | None = None

    def _prepare(self, riser: "Riser", top_tension: float, flow_speed: float) -> None:
        key = (id(riser), float(top_tension), float(flow_speed))
        if key == self._key:
            return
        t_eff = riser.effective_tension(top_tension)
        self._solve = spla.splu(riser.stiffness(t_eff, flow_speed).tocsc()).solve
        self._axial = np.atleast_1d(spla.spsolve(riser.axial_stiffness.tocsc(),
                                                 riser.axial_load(top_tension)))
        self._wall = riser.wall_tension(t_eff)
        self._key = key
        self._riser = riser     # the id above stays valid while this reference lives

    def _quadrature(self, riser: "Riser", field: CurrentField) -> CurrentQuadrature:
        q = self._quad
        if q is None or not q.fits(field.breaks) or q.interp.shape[1] != riser.n_t:
            q = self._quad = CurrentQuadrature(riser.z, field.breaks)
        return q

    def state(self, riser: "Riser", field: CurrentField, top_tension: float,
              flow_speed: float, drag_factor: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Static (displacement (n, 3) [m], wall tension (n,) [N], moments (n, 2) [N m])
        under ``field``, the wall top tension [N], the internal flow speed [m/s] and the drag
        factor k = 1/2 rho C_D D [kg/m^2]."""
        if riser.config.riser.top_spring > 0:   # the tension follows the bow: the fixed point
            st = solve_static(riser, field, top_tension, flow_speed, drag_factor)
            return st.displacement, st.wall_tension, st.bending_moment
        self._prepare(riser, top_tension, flow_speed)
        quad = self._quadrature(riser, field)
        load = quad.load @ hyd.drag_force(drag_factor, field.values(quad.z))
        u = self._solve(load)
        return nodal_displacements(riser, u, self._axial), self._wall, bending_moments(riser, u)

    def check(self, riser: "Riser", field: CurrentField, top_tension: float,
              flow_speed: float, drag_factor: float, what: str) -> None:
        """:class:`ImplausibleInputError` naming ``what`` (the input) and the cause when the
        static state under these inputs (see :meth:`state`) is implausible."""
        disp, wall, moments = self.state(riser, field, top_tension, flow_speed, drag_factor)
        why = implausibility(riser.props, disp, wall, moments)
        if why is not None:
            raise ImplausibleInputError(
                f"{what}: refused, the static state would be implausible "
                f"({why.removeprefix('implausible state: ')})")

    def band_current_limit(self, riser: "Riser", z_min: float, z_max: float,
                           top_tension: float, flow_speed: float, drag_factor: float) -> float:
        """The largest speed [m/s] of a uniform current over the band [z_min, z_max] [m] whose
        static state is plausible (at most
        :data:`~riser_ros.model.loads.hydrodynamics.MAX_CURRENT_SPEED`): with the static state
        s_1 at 1 m/s, the stress at node i is a_i + b_i c^2 (a_i of the wall tension, b_i of the
        moments) and the transverse displacement c^2 d_i, so c_max = min(min_i sqrt((sigma_y -
        a_i) / b_i), sqrt(L / max_i d_i))."""
        p = riser.props
        field = CurrentField.band(float(riser.z[-1]), 1.0, 0.0, z_min, z_max)
        disp, wall, moments = self.state(riser, field, top_tension, flow_speed, drag_factor)
        a = np.abs(wall) / p.wall_area
        b = np.hypot(moments[:, 0], moments[:, 1]) * (0.5 * p.structural_diameter
                                                     / p.second_moment)
        limits = [hyd.MAX_CURRENT_SPEED]
        room = p.yield_stress - a
        if np.any(room <= 0) or float(np.max(np.abs(disp[:, 2]))) > p.length:
            return 0.0     # implausible in still water already (tension, axial stretch)
        bending = b > 0
        if np.any(bending):
            limits.append(float(np.sqrt(np.min(room[bending] / b[bending]))))
        d = float(np.max(np.abs(disp[:, :2])))
        if d > 0:
            limits.append(math.sqrt(p.length / d))
        return min(limits)
