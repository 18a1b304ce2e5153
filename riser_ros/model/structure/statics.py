"""Static state under a steady current and flow (docs/physics.md §9): K u = int N^T f_D(c) dz.

This is the t = 0 state of a run, as in the seed's Fig. 2. The structure is at rest, so the
relative velocity is the current itself; the drag k |c| c is integrated over each element with
the current as given (:class:`~riser_ros.model.loads.current_field.CurrentQuadrature`).

With a top tensioner spring (``riser.top_spring`` k [N/m]) the top tension is the still-water
tension T_0 plus k_s dL, dL = 1/2 int (u_z^2 + v_z^2) dz the geometric shortening of the bowed
riser [m] and k_s = (1/k + L/EA)^-1 the spring in series with the riser's axial compliance
(:func:`series_stiffness`): the static state is the fixed point T = T_0 + k_s dL(u(T)), found
by the secant method on T.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse.linalg as spla

from ..loads import hydrodynamics as hyd
from ..loads.current_field import CurrentField, CurrentQuadrature
from .outputs import bending_moments, fibre_stress, nodal_displacements

if TYPE_CHECKING:
    from .riser import Riser


@dataclass(frozen=True)
class StaticState:
    """A static solution. elevation (n,) [m]; transverse DOFs (n_t, 2) [m, rad]; axial DOFs
    (n_a,) [m]; displacement (n, 3) [m]; bending_moment (n, 2) [N m]; effective_tension and
    wall_tension (n,) [N]; stress (n,) [Pa]; top_tension, the wall top tension of the state
    (with a top spring: T_0 + k_s dL) [N]."""

    elevation: np.ndarray
    transverse: np.ndarray
    axial: np.ndarray
    displacement: np.ndarray
    bending_moment: np.ndarray
    effective_tension: np.ndarray
    wall_tension: np.ndarray
    stress: np.ndarray
    top_tension: float


#: Relative tolerance of the top-spring fixed point T = T_0 + k_s dL [-].
SPRING_TOLERANCE = 1e-12


def series_stiffness(riser: Riser) -> float:
    """k_s = (1/k + L/EA)^-1 [N/m] of ``riser.top_spring`` k in series with the riser's axial
    compliance (0 without a spring)."""
    k = riser.config.riser.top_spring
    p = riser.props
    return 0.0 if k <= 0 else 1.0 / (1.0 / k + p.length / p.axial_stiffness)


def geometric_shortening(riser: Riser, transverse: np.ndarray) -> float:
    """dL = 1/2 int (u_z^2 + v_z^2) dz [m] of transverse DOFs (n_t, 2) [m, rad]: the distance
    the top comes down as the riser bows, 1/2 sum_p u_p^T K_g(1) u_p."""
    u = np.asarray(transverse, float)
    return 0.5 * float(np.sum(u * (riser.geometric_unit @ u)))


def solve_static(riser: Riser, current, top_tension: float | None = None,
                 flow_speed: float = 0.0, drag_factor: np.ndarray | float | None = None
                 ) -> StaticState:
    """Static state for a current (a :class:`CurrentField`, or nodal values (n_nodes, 2)
    [m/s], linear between the nodes), wall top tension [N] (with ``riser.top_spring``: in
    still water, T_0), internal flow speed [m/s] and drag factor k = 1/2 rho C_D D [kg/m^2]
    (scalar, or per node (n_nodes,), linear between them)."""
    p = riser.props
    t0 = p.top_tension if top_tension is None else float(top_tension)
    if drag_factor is None:
        drag_factor = hyd.drag_factor(p.water_density, riser.config.hydro.drag_coefficient,
                                      p.outer_diameter)
    field = current if isinstance(current, CurrentField) else CurrentField.nodal(riser.z, current)
    quad = CurrentQuadrature(riser.z, field.breaks)
    c = field.values(quad.z)                                         # (n_g, 2) [m/s]
    k_g = drag_factor if np.ndim(drag_factor) == 0 else quad.hat @ np.asarray(drag_factor, float)
    load = quad.load @ hyd.drag_force(k_g, c)                        # (n_t, 2) [N]

    def transverse(tension: float) -> np.ndarray:
        k = riser.stiffness(riser.effective_tension(tension), flow_speed).tocsc()
        return spla.splu(k).solve(load)

    top, u = t0, transverse(t0)
    k_s = series_stiffness(riser)
    if k_s > 0 and np.any(load):
        top, u = _spring_fixed_point(riser, t0, k_s, transverse, u)
    t_eff = riser.effective_tension(top)
    w = spla.spsolve(riser.axial_stiffness.tocsc(), riser.axial_load(top))
    moments = bending_moments(riser, u)
    t_wall = riser.wall_tension(t_eff)
    return StaticState(riser.z.copy(), u, np.atleast_1d(w), nodal_displacements(riser, u, w),
                       moments, t_eff, t_wall, fibre_stress(riser, t_wall, moments), top)


def _spring_fixed_point(riser: Riser, t0: float, k_s: float, transverse, u0: np.ndarray
                        ) -> tuple[float, np.ndarray]:
    """(T [N], u (n_t, 2)) with T = t0 + k_s dL(u(T)): the root of g(T) = T - t0 - k_s dL(T),
    which increases with T (dL falls as the tension rises) and is bracketed by [t0,
    t0 + k_s dL(t0)] (g <= 0 at t0, >= 0 there); the secant kept inside the bracket
    (regula falsi with the Illinois halving), so it converges whatever the load."""
    def g(t: float, u: np.ndarray) -> float:
        return t - t0 - k_s * geometric_shortening(riser, u)

    lo, g_lo, u_lo = t0, g(t0, u0), u0
    hi = t0 - g_lo
    u_hi = transverse(hi)
    g_hi = g(hi, u_hi)
    if g_lo == 0.0:
        return lo, u_lo
    side = 0
    r_lo, r_hi = g_lo, g_hi          # the true residuals (g_lo, g_hi get the Illinois halving)
    for _ in range(200):
        if abs(r_hi) <= SPRING_TOLERANCE * t0:
            return hi, u_hi
        if abs(r_lo) <= SPRING_TOLERANCE * t0:
            return lo, u_lo
        if hi - lo <= 4.0 * np.spacing(hi):
            # the bracket is a few ulps wide: g is at its rounding floor (the shortening of a
            # solve), which can lie above the tolerance; the better end is the root
            return (hi, u_hi) if abs(r_hi) <= abs(r_lo) else (lo, u_lo)
        t = hi - g_hi * (hi - lo) / (g_hi - g_lo)
        u = transverse(t)
        gt = g(t, u)
        if gt > 0:
            hi, g_hi, r_hi, u_hi = t, gt, gt, u
            if side == 1:
                g_lo *= 0.5
            side = 1
        else:
            lo, g_lo, r_lo, u_lo = t, gt, gt, u
            if side == -1:
                g_hi *= 0.5
            side = -1
    raise ArithmeticError(f"the top spring's static tension did not converge (between "
                          f"{lo:.6g} and {hi:.6g} N)")
