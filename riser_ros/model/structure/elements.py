"""Element matrices by Gauss quadrature and their assembly (docs/physics.md §7).

Transverse: 2-node Hermite cubic Euler–Bernoulli elements, DOFs (u, u_z) per node.
Axial: 2-node linear bars, DOF w per node.

All element routines are vectorised over elements: inputs of shape ``(n_el,)`` or
``(n_el, n_gauss)`` give element matrices of shape ``(n_el, 4, 4)`` (beams) or ``(n_el, 2, 2)``
(bars). Gauss quadrature with 4 points integrates every product here exactly (degree <= 7).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

#: Gauss–Legendre points on [0, 1] and weights summing to 1.
_XG, _WG = np.polynomial.legendre.leggauss(4)
GAUSS_XI = 0.5 * (_XG + 1.0)
GAUSS_W = 0.5 * _WG


def hermite(xi: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hermite shape functions on an element of length h [m] at local coordinates xi in [0, 1].

    Returns N, dN/dz [1/m], d2N/dz2 [1/m^2], each of shape ``(n_el, n_xi, 4)`` for DOFs
    (u_1, u_z,1, u_2, u_z,2).
    """
    h = np.asarray(h, float)[:, None]
    x = np.asarray(xi, float)[None, :]
    x2, x3 = x * x, x * x * x
    one = np.ones_like(h * x)
    n = np.stack([one * (1 - 3 * x2 + 2 * x3), h * (x - 2 * x2 + x3), one * (3 * x2 - 2 * x3),
                  h * (x3 - x2)], axis=-1)
    d1 = np.stack([(-6 * x + 6 * x2) / h, one * (1 - 4 * x + 3 * x2), (6 * x - 6 * x2) / h,
                   one * (-2 * x + 3 * x2)], axis=-1)
    d2 = np.stack([(-6 + 12 * x) / h**2, (-4 + 6 * x) / h, (6 - 12 * x) / h**2,
                   (-2 + 6 * x) / h], axis=-1)
    return n, d1, d2


def _integrate(a: np.ndarray, b: np.ndarray, coef: np.ndarray, h: np.ndarray) -> np.ndarray:
    """int_0^h coef(z) a_i(z) b_j(z) dz by Gauss quadrature; a, b: (n_el, n_g, k); coef:
    (n_el, n_g) or (n_el,). Returns (n_el, k, k)."""
    coef = np.asarray(coef, float)
    if coef.ndim == 1:
        coef = coef[:, None] * np.ones((1, GAUSS_W.size))
    wc = coef * GAUSS_W[None, :] * np.asarray(h, float)[:, None]
    return np.einsum("eg,egi,egj->eij", wc, a, b)


def at_gauss(nodal: np.ndarray) -> np.ndarray:
    """Linear interpolation of nodal values ``(n_el + 1,)`` to Gauss points ``(n_el, n_g)``."""
    nodal = np.asarray(nodal, float)
    return nodal[:-1, None] * (1 - GAUSS_XI)[None, :] + nodal[1:, None] * GAUSS_XI[None, :]


def beam_bending(h: np.ndarray, ei: np.ndarray) -> np.ndarray:
    """Bending stiffness int EI N''^T N'' [N/m etc.], (n_el, 4, 4); h [m], EI [N m^2] per element."""
    _, _, d2 = hermite(GAUSS_XI, h)
    return _integrate(d2, d2, ei, h)


def beam_geometric(h: np.ndarray, tension_g: np.ndarray) -> np.ndarray:
    """Geometric stiffness int T N'^T N'; tension at the Gauss points [N], (n_el, n_g)."""
    _, d1, _ = hermite(GAUSS_XI, h)
    return _integrate(d1, d1, tension_g, h)


def beam_mass(h: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Consistent mass int m N^T N; m [kg/m] per element."""
    n, _, _ = hermite(GAUSS_XI, h)
    return _integrate(n, n, m, h)


def beam_gyroscopic(h: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Coriolis matrix int coef N^T N' (coef = 2 m_i U [kg/s]); multiplies the velocity."""
    n, d1, _ = hermite(GAUSS_XI, h)
    return _integrate(n, d1, coef, h)


def beam_linear_load(h: np.ndarray) -> np.ndarray:
    """Consistent load of a linearly varying distributed load: (n_el, 4, 2) such that the
    element load vector is ``L @ [f_1, f_2]`` for nodal load intensities f [N/m]."""
    n, _, _ = hermite(GAUSS_XI, h)
    lin = np.stack([1 - GAUSS_XI, GAUSS_XI], axis=-1)[None].repeat(len(h), axis=0)
    return _integrate(n, lin, np.ones(len(h)), h)


def bar_stiffness(h: np.ndarray, ea: np.ndarray) -> np.ndarray:
    """Axial bar stiffness EA/h [[1, -1], [-1, 1]] by quadrature, (n_el, 2, 2)."""
    d = np.stack([-1.0 / h, 1.0 / h], axis=-1)[:, None, :].repeat(GAUSS_W.size, axis=1)
    return _integrate(d, d, ea, h)


def bar_mass(h: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Consistent bar mass m h/6 [[2, 1], [1, 2]] by quadrature, (n_el, 2, 2)."""
    lin = np.stack([1 - GAUSS_XI, GAUSS_XI], axis=-1)[None].repeat(len(h), axis=0)
    return _integrate(lin, lin, m, h)


def assemble(elem: np.ndarray, dofs_per_node: int, n_nodes: int) -> sp.csr_matrix:
    """Assemble element matrices (n_el, k, k) of consecutive elements into a global sparse
    matrix over all ``dofs_per_node * n_nodes`` DOFs (node-major: node 0 DOFs first)."""
    n_el, k, _ = elem.shape
    start = np.arange(n_el) * dofs_per_node
    idx = start[:, None] + np.arange(k)[None, :]
    rows = np.repeat(idx, k, axis=1).ravel()
    cols = np.tile(idx, (1, k)).ravel()
    size = dofs_per_node * n_nodes
    return sp.csr_matrix((elem.ravel(), (rows, cols)), shape=(size, size))


def assemble_rect(elem: np.ndarray, row_dofs: int, col_dofs: int, n_nodes: int) -> sp.csr_matrix:
    """Assemble rectangular element blocks (n_el, k_r, k_c) (e.g. a load matrix mapping nodal
    intensities to DOFs) over consecutive elements."""
    n_el, kr, kc = elem.shape
    ri = np.arange(n_el)[:, None] * row_dofs + np.arange(kr)[None, :]
    ci = np.arange(n_el)[:, None] * col_dofs + np.arange(kc)[None, :]
    rows = np.repeat(ri, kc, axis=1).ravel()
    cols = np.tile(ci, (1, kr)).ravel()
    return sp.csr_matrix((elem.ravel(), (rows, cols)),
                         shape=(row_dofs * n_nodes, col_dofs * n_nodes))
