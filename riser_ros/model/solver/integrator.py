"""Generalized-alpha time integration (Chung & Hulbert 1993) with one factorisation.

Equilibrium is enforced at the intermediate point::

    M a_{n+1-am} + C v_{n+1-af} + K u_{n+1-af} = F(t_{n+1-af}, v_{n+1-af})

with x_{n+1-a} = (1 - a) x_{n+1} + a x_n and the Newmark updates
u_{n+1} = u_n + dt v_n + dt^2 [(1/2 - beta) a_n + beta a_{n+1}],
v_{n+1} = v_n + dt [(1 - gamma) a_n + gamma a_{n+1}].
Solving for a_{n+1} gives ``S a_{n+1} = F + B [u; v; a]`` with the constant effective matrix
S = (1 - am) M + (1 - af) gamma dt C + (1 - af) beta dt^2 K, factored once (banded LU).

The nonlinear drag is split: a linear part ``-C_t v`` sits in C (implicit), the remainder is
evaluated at the predicted velocity v* = v_n + (1 - af) dt a_{n-am}, a_{n-am} = (1 - am) a_n +
am a_{n-1}, a second-order estimate of v_{n+1-af}; the scheme keeps second order in dt and the
stability of the implicit part. (With a_n alone the explicit drag drives the scheme's parasitic
(-1)^n acceleration mode, undamped at rho_inf = 1: see Simulator.step.)

State layout: one plane-major array ``buf`` of shape (2, 4 n + n_f): per plane the blocks
[u | v | a | a_new | f], n the number of DOFs, f the nodal load intensities (n_f,) [N/m]; row 0
is the x plane (and the axial DOFs), row 1 the y plane (its axial block stays zero). Plane-major
rows keep each plane contiguous for the sparse products and make (2, n) the Fortran layout
LAPACK solves in place.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .banded import BandedLU

try:  # the single-vector kernel behind csr @ vector, without its per-call checks
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover - a future scipy may move it
    _csr_matvec = None


def csr_matvec_add(a: sp.csr_matrix):
    """A function ``f(x, y)`` doing y += A x for contiguous float vectors (no allocation)."""
    a = sp.csr_matrix(a)
    a.sort_indices()
    m, n = a.shape
    ip, ix, data = a.indptr, a.indices, a.data
    if _csr_matvec is None:  # pragma: no cover
        def fallback(x, y):
            y += a @ x
        return fallback

    def matvec(x, y):
        _csr_matvec(m, n, ip, ix, data, x, y)
    return matvec


def csr_triple(a: sp.spmatrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indptr, indices, data) of a CSR matrix with sorted indices: indptr int64, indices
    uint32 (unsigned, so that compiled code indexes without a negative-index check)."""
    a = sp.csr_matrix(a, copy=True)
    a.sum_duplicates()
    a.sort_indices()
    return (a.indptr.astype(np.int64), a.indices.astype(np.uint32),
            np.ascontiguousarray(a.data, dtype=float))


@dataclass(frozen=True)
class AlphaParameters:
    """Generalized-alpha parameters for a spectral radius rho_inf in [0, 1] [-]."""

    alpha_m: float
    alpha_f: float
    beta: float
    gamma: float

    @classmethod
    def from_rho(cls, rho_inf: float) -> "AlphaParameters":
        am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
        af = rho_inf / (rho_inf + 1.0)
        gamma = 0.5 - am + af
        beta = 0.25 * (1.0 - am + af) ** 2
        return cls(am, af, beta, gamma)


class StepOperator:
    """The constant linear algebra of one step for matrices M, C, K (n x n, sparse) and a
    load matrix P (n x n_f) mapping nodal intensities to DOF loads.

    ``step(buf)`` forms the right-hand side B [u; v; a] + P f + F_const (+ P_p f_p for the
    loads ``point_force`` f_p at points, when a ``point_load`` matrix P_p is given; + the DOF
    loads ``dof_force`` when set), solves
    S a_new = it and applies the Newmark updates to buf in place.
    """

    def __init__(self, m: sp.spmatrix, c: sp.spmatrix, k: sp.spmatrix, p: sp.spmatrix,
                 f_const: np.ndarray, dt: float, params: AlphaParameters,
                 point_load: sp.spmatrix | None = None) -> None:
        am, af, b, g = params.alpha_m, params.alpha_f, params.beta, params.gamma
        n = m.shape[0]
        self.n = n
        self.dt = dt
        self.params = params
        s = (1 - am) * m + (1 - af) * g * dt * c + (1 - af) * b * dt**2 * k
        self.lu = BandedLU(sp.csr_matrix(s))
        blocks = [-k, -(c + (1 - af) * dt * k),
                  -((1 - af) * dt * (1 - g) * c + (1 - af) * dt**2 * (0.5 - b) * k + am * m),
                  sp.csr_matrix((n, n)), p]
        self._blocks = blocks[:3]        # for the compiled kernel (kernel_terms)
        self._s = s
        self._point_load = point_load
        self._kernel_terms = None
        self.big = sp.csr_matrix(sp.hstack(blocks, format="csr"))
        self.big.sum_duplicates()
        self.big.eliminate_zeros()
        #: constant loads, plane-major (2, n) [N]
        self.f_const = np.ascontiguousarray(np.asarray(f_const, float).T)
        self._rhs = np.zeros((2, n))
        self._tmp = np.zeros((2, 3, n))
        self._matvec = csr_matvec_add(self.big)
        #: loads at points (2, n_p) [N/m] and point_load (n, n_p) [m] mapping them to DOF loads
        #: [N], both planes in one product (the element-integrated current loads)
        n_p = 0 if point_load is None else point_load.shape[1]
        self.point_force = np.zeros((2, n_p))
        self._point_matvec = None if point_load is None else csr_matvec_add(
            sp.block_diag([point_load, point_load], format="csr"))
        self._flat = (self.point_force.reshape(-1), self._rhs.reshape(-1))
        #: DOF loads of the load hooks (2, n) [N, N m] added to the right-hand side, or None
        self.dof_force: np.ndarray | None = None
        self.update_matrix = np.array([[1.0, dt, dt**2 * (0.5 - b), dt**2 * b],
                                       [0.0, 1.0, dt * (1 - g), dt * g],
                                       [0.0, 0.0, 0.0, 1.0]])
        #: v* = v_n + predict * a_{n-am} estimates v_{n+1-af} to second order [s]
        self.predict = (1 - af) * dt

    def kernel_terms(self) -> tuple:
        """The operator for the compiled step (:mod:`.step_kernel`), made once: the blocks of
        B for u, v, a by diagonals (3, 2 b + 1, n), P as a CSR triple (:func:`csr_triple`), the
        factors of S (:func:`.banded_kernel.factor`). (The point loads are applied from the
        current's quadrature, see compiled_step.point_stencil.)"""
        if self._kernel_terms is None:
            from .banded import bandwidths
            from .banded_kernel import band_diagonals, factor
            b = max(max(bandwidths(blk)) for blk in self._blocks)
            bands = band_diagonals(self._blocks, b)
            n_f = self.big.shape[1] - 4 * self.n
            p = self.big[:, 4 * self.n:] if n_f else sp.csr_matrix((self.n, 1))
            kind, fac, piv, kl, ku = factor(self._s)
            self._kernel_terms = (bands, csr_triple(p), (kind, fac, piv, kl, ku))
        return self._kernel_terms

    def step(self, buf: np.ndarray) -> None:
        """Advance the plane-major buf (2, 4 n + n_f) = [u | v | a | a_new | f] per plane, the
        loads f already evaluated, by one dt."""
        n, y = self.n, self._rhs
        np.copyto(y, self.f_const)
        if self.dof_force is not None:
            np.add(y, self.dof_force, out=y)
        self._matvec(buf[0], y[0])
        self._matvec(buf[1], y[1])
        if self._point_matvec is not None:
            self._point_matvec(*self._flat)
        self.lu.solve_inplace(y)
        buf[:, 3 * n:4 * n] = y
        w = buf[:, :4 * n].reshape(2, 4, n)
        np.matmul(self.update_matrix, w, out=self._tmp)
        w[:, :3] = self._tmp

