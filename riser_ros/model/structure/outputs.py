"""Output recovery from DOF vectors (docs/physics.md §11): nodal displacements, bending moments,
tension and maximum fibre stress."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # riser.py imports the analyses that import this module
    from .riser import Riser


def nodal_displacements(riser: Riser, transverse: np.ndarray, axial: np.ndarray) -> np.ndarray:
    """(n_nodes, 3) [m] (u, v, w) from transverse DOFs (n_t, 2) [m, rad] and axial DOFs (n_a,) [m]."""
    out = np.zeros((riser.n_nodes, 3))
    out[1:-1, :2] = transverse[riser.u_index]
    out[1:, 2] = axial
    return out


def bending_moments(riser: Riser, transverse: np.ndarray) -> np.ndarray:
    """(n_nodes, 2) [N m]: M_x = EI u_zz (x–z plane) and M_y = EI v_zz, from the element
    curvatures, zero at the pinned ends."""
    return riser.props.bending_stiffness * (riser.curvature @ transverse)


def fibre_stress(riser: Riser, wall_tension: np.ndarray, moments: np.ndarray) -> np.ndarray:
    """Maximum fibre stress sigma = T_w / A_s + |M| D_s / (2 I) at the outer fibre of the
    structural wall (D_s: ``LineProperties.structural_diameter``) (n_nodes,) [Pa]."""
    p = riser.props
    m = np.hypot(moments[:, 0], moments[:, 1])
    return wall_tension / p.wall_area + m * p.structural_diameter / (2.0 * p.second_moment)
