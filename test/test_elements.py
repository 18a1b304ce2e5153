"""Element matrices by Gauss quadrature against their closed forms (docs/physics.md §7).

Hermite cubic DOFs per element: (u_1, u_z,1, u_2, u_z,2); bar DOFs (w_1, w_2). Each closed form
below is written out in the test (derived by hand and checked by exact rational integration of
the shape-function polynomials); the tolerance is round-off: 1e-13 relative to the largest
entry.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from riser_ros.model.structure import elements as el

#: (h [m], coefficient) pairs: element lengths from a field riser to a lab riser.
CASES = [(0.1312, 29.88), (1.0, 1.0), (7.5, 2.85e7), (0.013, 3.3)]
RTOL = 1e-13


def _close(actual: np.ndarray, expected: np.ndarray) -> None:
    """Entry-wise equality up to round-off relative to the largest entry."""
    assert_allclose(actual, expected, rtol=0, atol=RTOL * np.abs(expected).max())


def bending_closed(h: float, ei: float) -> np.ndarray:
    """K_b = EI/h^3 [[12, 6h, -12, 6h], [6h, 4h^2, -6h, 2h^2], [-12, -6h, 12, -6h],
    [6h, 2h^2, -6h, 4h^2]] [N/m, N, N m]."""
    return ei / h**3 * np.array([[12, 6 * h, -12, 6 * h],
                                 [6 * h, 4 * h**2, -6 * h, 2 * h**2],
                                 [-12, -6 * h, 12, -6 * h],
                                 [6 * h, 2 * h**2, -6 * h, 4 * h**2]])


def mass_closed(h: float, m: float) -> np.ndarray:
    """Consistent mass m h/420 [[156, 22h, 54, -13h], [22h, 4h^2, 13h, -3h^2],
    [54, 13h, 156, -22h], [-13h, -3h^2, -22h, 4h^2]] [kg, kg m, kg m^2]."""
    return m * h / 420 * np.array([[156, 22 * h, 54, -13 * h],
                                   [22 * h, 4 * h**2, 13 * h, -3 * h**2],
                                   [54, 13 * h, 156, -22 * h],
                                   [-13 * h, -3 * h**2, -22 * h, 4 * h**2]])


def geometric_closed(h: float, t1: float, t2: float) -> np.ndarray:
    """int T N'^T N' for T varying linearly from t1 to t2 [N] along the element:
    1/(60h) [[36 S, 6h t2, -36 S, 6h t1], [6h t2, h^2 (6 t1 + 2 t2), -6h t2, -h^2 S],
    [-36 S, -6h t2, 36 S, -6h t1], [6h t1, -h^2 S, -6h t1, h^2 (2 t1 + 6 t2)]], S = t1 + t2.
    For t1 = t2 = T it is T/(30h) [[36, 3h, -36, 3h], [3h, 4h^2, -3h, -h^2], ...]."""
    s = t1 + t2
    return 1.0 / (60 * h) * np.array([
        [36 * s, 6 * h * t2, -36 * s, 6 * h * t1],
        [6 * h * t2, h**2 * (6 * t1 + 2 * t2), -6 * h * t2, -h**2 * s],
        [-36 * s, -6 * h * t2, 36 * s, -6 * h * t1],
        [6 * h * t1, -h**2 * s, -6 * h * t1, h**2 * (2 * t1 + 6 * t2)]])


def geometric_uniform_closed(h: float, t: float) -> np.ndarray:
    """K_g for constant T [N]: T/(30h) [[36, 3h, -36, 3h], [3h, 4h^2, -3h, -h^2],
    [-36, -3h, 36, -3h], [3h, -h^2, -3h, 4h^2]]."""
    return t / (30 * h) * np.array([[36, 3 * h, -36, 3 * h],
                                    [3 * h, 4 * h**2, -3 * h, -h**2],
                                    [-36, -3 * h, 36, -3 * h],
                                    [3 * h, -h**2, -3 * h, 4 * h**2]])


def gyroscopic_closed(h: float) -> np.ndarray:
    """int_0^h N^T N' dz (row i: N_i, column j: N_j') [-, m, m^2] =
    1/60 [[-30, 6h, 30, -6h], [-6h, 0, 6h, -h^2], [-30, -6h, 30, 6h], [6h, h^2, -6h, 0]].
    Integration by parts: G + G^T = [N^T N]_0^h = diag(-1, 0, 1, 0)."""
    return np.array([[-30, 6 * h, 30, -6 * h],
                     [-6 * h, 0, 6 * h, -h**2],
                     [-30, -6 * h, 30, 6 * h],
                     [6 * h, h**2, -6 * h, 0]]) / 60.0


def gyroscopic_skew_closed(h: float) -> np.ndarray:
    """Skew part (G - G^T)/2 = 1/60 [[0, 6h, 30, -6h], [-6h, 0, 6h, -h^2],
    [-30, -6h, 0, 6h], [6h, h^2, -6h, 0]]."""
    return np.array([[0, 6 * h, 30, -6 * h],
                     [-6 * h, 0, 6 * h, -h**2],
                     [-30, -6 * h, 0, 6 * h],
                     [6 * h, h**2, -6 * h, 0]]) / 60.0


def linear_load_closed(h: float) -> np.ndarray:
    """Consistent load of a load varying linearly from f_1 to f_2 [N/m]: h/60
    [[21, 9], [3h, 2h], [9, 21], [-2h, -3h]] @ [f_1, f_2] [N, N m]."""
    return h / 60 * np.array([[21, 9], [3 * h, 2 * h], [9, 21], [-2 * h, -3 * h]])


@pytest.mark.parametrize("h, ei", CASES)
def test_bending_stiffness(h: float, ei: float) -> None:
    _close(el.beam_bending(np.array([h]), np.array([ei]))[0], bending_closed(h, ei))


@pytest.mark.parametrize("h, m", CASES)
def test_consistent_mass(h: float, m: float) -> None:
    _close(el.beam_mass(np.array([h]), np.array([m]))[0], mass_closed(h, m))


@pytest.mark.parametrize("h, t", CASES)
def test_geometric_stiffness_constant_tension(h: float, t: float) -> None:
    tg = np.full((1, el.GAUSS_XI.size), t)
    _close(el.beam_geometric(np.array([h]), tg)[0], geometric_uniform_closed(h, t))
    _close(geometric_closed(h, t, t), geometric_uniform_closed(h, t))  # the two forms agree


@pytest.mark.parametrize("h, t1, t2", [(0.1312, 842.0, 843.6), (2.0, 1.0, 3.0),
                                       (7.5, 4.8e5, 5.6e5), (1.0, -10.0, 20.0)])
def test_geometric_stiffness_linear_tension(h: float, t1: float, t2: float) -> None:
    """T_e varies linearly along an element (hanging weight): the 4-point rule is exact."""
    tg = el.at_gauss(np.array([t1, t2]))
    assert_allclose(tg[0], t1 + (t2 - t1) * el.GAUSS_XI, rtol=1e-14)
    _close(el.beam_geometric(np.array([h]), tg)[0], geometric_closed(h, t1, t2))


@pytest.mark.parametrize("h, coef", CASES)
def test_gyroscopic(h: float, coef: float) -> None:
    g = el.beam_gyroscopic(np.array([h]), np.array([coef]))[0]
    _close(g, coef * gyroscopic_closed(h))
    _close(0.5 * (g - g.T), coef * gyroscopic_skew_closed(h))
    _close(g + g.T, coef * np.diag([-1.0, 0.0, 1.0, 0.0]))


@pytest.mark.parametrize("h, _", CASES)
def test_linear_load(h: float, _: float) -> None:
    _close(el.beam_linear_load(np.array([h]))[0], linear_load_closed(h))


@pytest.mark.parametrize("h, ea", CASES)
def test_bar_stiffness(h: float, ea: float) -> None:
    _close(el.bar_stiffness(np.array([h]), np.array([ea]))[0],
           ea / h * np.array([[1.0, -1.0], [-1.0, 1.0]]))


@pytest.mark.parametrize("h, m", CASES)
def test_bar_mass(h: float, m: float) -> None:
    _close(el.bar_mass(np.array([h]), np.array([m]))[0],
           m * h / 6 * np.array([[2.0, 1.0], [1.0, 2.0]]))


def test_vectorised_over_elements() -> None:
    """Several elements at once give each element's own closed form."""
    h = np.array([0.5, 1.0, 2.0])
    ei = np.array([3.0, 5.0, 7.0])
    kb = el.beam_bending(h, ei)
    for e in range(3):
        _close(kb[e], bending_closed(h[e], ei[e]))


def test_assembled_gyroscopic_is_skew_on_free_dofs(delta_flume) -> None:
    """With u = 0 at both pins the boundary term of G + G^T acts only on removed DOFs, so the
    assembled Coriolis matrix is exactly skew (it does no work)."""
    from riser_ros.model import Riser
    g = Riser(delta_flume.replace(**{"solver.n_elements": 12})).gyroscopic(3.0).toarray()
    assert np.abs(g).max() > 0.1
    assert_allclose(g + g.T, 0.0, atol=1e-14 * np.abs(g).max())


def test_assembly_adds_shared_node() -> None:
    """Two unit elements: the shared node's translational stiffness is 12 + 12 (EI/h^3)."""
    kb = el.beam_bending(np.array([1.0, 1.0]), np.array([1.0, 1.0]))
    k = el.assemble(kb, 2, 3).toarray()
    assert k.shape == (6, 6)
    assert_allclose(k[2, 2], 24.0, rtol=1e-14)
    assert_allclose(k[3, 3], 8.0, rtol=1e-14)
    assert_allclose(k[2, 3], 0.0, atol=1e-14)  # +6h - 6h
    assert_allclose(k, k.T, atol=1e-14)
