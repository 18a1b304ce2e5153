"""The assembled dynamic system M a + C v + K u = F for given inputs, and its limits.

Transverse (both planes share it) and axial blocks are stacked block-diagonally:
M = diag(M_t, M_a), K = diag(K_b + K_g(T_e - m_i U^2), K_a),
C = diag(a0 M_t + a1 K_t + G(U) + C_t, b0 M_a + b1 K_a), with Rayleigh damping, the Coriolis
matrix G and the implicit part of the drag C_t = int N^T DRAG_SPLIT k |c| N dz, integrated by
the current's quadrature (Q^T diag(w_g DRAG_SPLIT k |c_g|) Q, Q the Hermite interpolation of the
DOFs to the Gauss points, w_g their weights), so that the explicit remainder
k |V_r| V_r + C_t v* at the same points cancels it exactly at convergence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..loads.current_field import CurrentQuadrature
from .effective_tension import check_positive
from .riser import DivergenceError, Riser

#: Implicit drag damping C_t = DRAG_SPLIT k |c| per point (the cross-flow tangent of k |V| V).
DRAG_SPLIT = 1.0
#: Refactor when the current speed at any point moves by more than this fraction of its maximum.
DRAG_REFRESH = 0.25
#: During a flow ramp, rebuild the matrices when U has moved this fraction of the ramp's change.
FLOW_REBUILD = 0.05
#: Flow must stay below this fraction of the divergence speed.
DIVERGENCE_MARGIN = 1.0 - 1e-9


@dataclass(frozen=True)
class SystemMatrices:
    """m, c, k (n, n) sparse [kg, kg/s, N/m]; load (n, n_nodes) maps nodal intensities [N/m]
    to DOF loads [N]; point_load (n, n_g) [m] maps intensities at the current's Gauss points
    [N/m] to DOF loads [N]; f_const (n, 2) constant loads [N] (axial weight and top tension in
    column 0); drag_damping (n_g,) the implicit drag coefficients C_t at the points
    [kg/(m s)]; rayleigh_a1 [s] the stiffness-proportional Rayleigh coefficient of the
    transverse block."""

    m: sp.csr_matrix
    c: sp.csr_matrix
    k: sp.csr_matrix
    load: sp.csr_matrix
    point_load: sp.csr_matrix
    f_const: np.ndarray
    drag_damping: np.ndarray
    rayleigh_a1: float


def assemble_system(riser: Riser, top_tension: float, flow_rate: float, flow_accel: float,
                    quadrature: CurrentQuadrature, drag_speed: np.ndarray,
                    drag_factor: float, rayleigh_tension: float | None = None
                    ) -> SystemMatrices:
    """The system for a wall top tension [N], flow rate [m^3/s], dU/dt [m/s^2], the current's
    quadrature, the current speeds at its points used for the implicit drag (n_g,) [m/s] and
    k = 1/2 rho C_D D [kg/m^2]; the Rayleigh coefficients are fitted with the tension of
    ``rayleigh_tension`` [N] (default ``top_tension``: a varying tension refactors at other
    tensions and keeps them)."""
    r, p, q = riser, riser.props, quadrature
    u = p.flow_speed(flow_rate)
    t_eff = r.effective_tension(top_tension, flow_accel)
    kt = r.stiffness(t_eff, u)
    a0, a1 = r.rayleigh(t_eff if rayleigh_tension is None
                        else r.effective_tension(rayleigh_tension, flow_accel))
    ct_points = DRAG_SPLIT * drag_factor * np.asarray(drag_speed, float)
    drag_damp = q.load @ sp.diags(ct_points) @ q.interp
    ct = a0 * r.mass + a1 * kt + r.gyroscopic(u) + drag_damp
    b0, b1 = r.axial_rayleigh()
    ca = b0 * r.axial_mass + b1 * r.axial_stiffness
    f_const = np.zeros((r.n_t + r.n_a, 2))
    f_const[r.n_t:, 0] = r.axial_load(top_tension)
    return SystemMatrices(
        m=sp.block_diag([r.mass, r.axial_mass], format="csr"),
        c=sp.block_diag([ct, ca], format="csr"),
        k=sp.block_diag([kt, r.axial_stiffness], format="csr"),
        load=sp.vstack([r.load, sp.csr_matrix((r.n_a, r.n_nodes))], format="csr"),
        point_load=sp.vstack([q.load, sp.csr_matrix((r.n_a, q.size))], format="csr"),
        f_const=f_const, drag_damping=ct_points, rayleigh_a1=a1)


def flow_change_force(riser: Riser, flow_speed: float, built_flow_speed: float,
                      rayleigh_a1: float, u_star: np.ndarray, v_star: np.ndarray) -> np.ndarray:
    """Transverse force (n_t, 2) [N] standing for the change of the flow terms since the
    matrices were built at U_b: dK = -m_i (U^2 - U_b^2) K_g(1) (with its Rayleigh share
    a1 dK) and dG = 2 m_i (U - U_b) G(1), as -dK u* - (a1 dK + dG) v* for a predicted state
    u* (n_t, 2) [m, rad], v* (n_t, 2) [m/s, rad/s]."""
    m_i = riser.props.contents_mass
    ck = -m_i * (flow_speed**2 - built_flow_speed**2)
    cg = 2.0 * m_i * (flow_speed - built_flow_speed)
    return -(ck * (riser.geometric_unit @ (u_star + rayleigh_a1 * v_star))
             + cg * (riser.gyroscopic_unit @ v_star))


def check_tension_and_flow(riser: Riser, top_tension: float, flow_rate: float,
                           flow_accel: float = 0.0) -> None:
    """Raise :class:`~riser_ros.model.structure.effective_tension.TensionError` if T_e [N] is not
    positive everywhere, :class:`DivergenceError` if the flow speed is at or beyond U_cd."""
    t_eff = riser.effective_tension(top_tension, flow_accel)
    check_positive(t_eff, riser.z)
    u = riser.props.flow_speed(flow_rate)
    if u != 0.0:
        ucd = riser.critical_flow_speed(t_eff)
        if abs(u) >= DIVERGENCE_MARGIN * ucd:
            raise DivergenceError(
                f"flow rate {flow_rate:.6g} m^3/s gives U = {u:.6g} m/s, at or beyond the "
                f"divergence speed U_cd = {ucd:.6g} m/s "
                f"({ucd * riser.props.inner_area:.6g} m^3/s)")
