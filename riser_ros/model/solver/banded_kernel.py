"""Compiled banded linear algebra of the step (Numba, ``@njit(cache=True)``, no Python objects).

A banded matrix A (n, n) of half-bandwidth b is held by diagonals, ``d[k, i] = A[i, i + k -
b]`` (k = 0 .. 2 b; zero outside the matrix), for the matrix-vector products of the right-hand
side.
The effective matrix S of the generalized-alpha step is solved with its factorisation's
structure: a banded Cholesky factor L (LAPACK ``dpbtrf`` lower storage, ``chol[i - j, j] =
L[i, j]``) where S is symmetric positive definite (the transverse planes and the bar without
internal flow), else the banded LU of LAPACK ``dgbtrf`` (its storage and 0-based pivots as
scipy returns them). The factorisation is done once by LAPACK (:func:`factor`); these kernels
are the many solves.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numba import njit

from . import kernel_cache  # noqa: F401 - the kernels' cache: place and stamp (before @njit)
from .banded import bandwidths

#: Relative asymmetry |S - S^T| / |S| below which S counts as symmetric (assembly rounding).
SYMMETRY_TOLERANCE = 1e-13


def band_diagonals(blocks, b: int) -> np.ndarray:
    """Diagonal storage (3, 2 b + 1, n) of three square sparse matrices of half-bandwidth
    <= b: d[c, k, i] = A_c[i, i + k - b] (zero outside the matrix)."""
    n = blocks[0].shape[0]
    d = np.zeros((len(blocks), 2 * b + 1, n))
    for c, a in enumerate(blocks):
        coo = sp.coo_matrix(a)
        np.add.at(d[c], (coo.col - coo.row + b, coo.row), coo.data)
    return d


def factor(s: sp.spmatrix) -> tuple[int, np.ndarray, np.ndarray, int, int]:
    """Factor the effective matrix S once: (kind, factors, extra, kl, ku) with kind 0 a
    banded Cholesky (factors (kl + 1, n), extra the inverses of its diagonal (n,)) and kind 1
    a banded LU (factors (2 kl + ku + 1, n), extra its 0-based pivots (n,) as floats)."""
    s = sp.csr_matrix(s)
    kl, ku = bandwidths(s)
    scale = float(abs(s).max()) or 1.0
    if kl == ku and float(abs(s - s.T).max()) <= SYMMETRY_TOLERANCE * scale:
        coo = sp.tril(s).tocoo()
        ab = np.zeros((kl + 1, s.shape[0]))
        ab[coo.row - coo.col, coo.col] = coo.data
        try:
            chol = np.ascontiguousarray(sla.cholesky_banded(ab, lower=True,
                                                            check_finite=False))
            return 0, chol, 1.0 / chol[0], kl, ku
        except np.linalg.LinAlgError:
            pass   # symmetric but not positive definite: LU below
    from scipy.linalg import lapack

    from .banded import to_lapack_band
    lu, piv, info = lapack.dgbtrf(to_lapack_band(s, kl, ku), kl, ku, overwrite_ab=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"banded LU failed: singular pivot {info}")
    return 1, np.ascontiguousarray(lu), np.ascontiguousarray(piv, np.float64), kl, ku


@njit(cache=True)
def band3_matvec_add(diags, x, y, n, m):
    """y[:m] += B_u x[0:n] + B_v x[n:2n] + B_a x[2n:3n] for the three blocks of B held by
    diagonals, diags (3, 2 b + 1, n) (:func:`band_diagonals`). Diagonal by diagonal over
    contiguous slices, so that the inner loop has no index checks and vectorises."""
    w = diags.shape[1]
    b = (w - 1) // 2
    for k in range(w):
        off = k - b
        lo = max(0, -off)
        hi = min(m, n - off)
        if hi <= lo:
            continue
        yk = y[lo:hi]
        du, dv, da = diags[0, k, lo:hi], diags[1, k, lo:hi], diags[2, k, lo:hi]
        xu = x[lo + off:hi + off]
        xv = x[n + lo + off:n + hi + off]
        xa = x[2 * n + lo + off:2 * n + hi + off]
        for t in range(hi - lo):
            yk[t] += du[t] * xu[t] + dv[t] * xv[t] + da[t] * xa[t]


@njit(cache=True)
def csr_matvec_add2(indptr, indices, data, x0, x1, y0, y1, n_rows, m_rows):
    """y0[:n_rows] += A x0 and y1[:m_rows] += A x1 in one pass over a CSR matrix."""
    for i in range(n_rows):
        s0 = y0[i]
        if i < m_rows:
            s1 = y1[i]
            for jj in range(indptr[i], indptr[i + 1]):
                c = data[jj]
                k = indices[jj]
                s0 += c * x0[k]
                s1 += c * x1[k]
            y1[i] = s1
        else:
            for jj in range(indptr[i], indptr[i + 1]):
                s0 += data[jj] * x0[indices[jj]]
        y0[i] = s0


@njit(cache=True)
def csr_matvec_add(indptr, indices, data, x, y, n_rows):
    """y[:n_rows] += A x for a CSR matrix (the order of scipy's csr_matvec)."""
    for i in range(n_rows):
        s = y[i]
        for jj in range(indptr[i], indptr[i + 1]):
            s += data[jj] * x[indices[jj]]
        y[i] = s


@njit(cache=True)
def cholesky_solve2(chol, inv, y0, y1, n, m):
    """Solve L L^T x = y in place for y0 (n,) and for the first m unknowns of y1 (the
    matrix's leading block: exact as S is block diagonal there), L in dpbtrf lower storage
    chol (b + 1, n), inv (n,) the inverses of its diagonal."""
    b = chol.shape[0] - 1
    for j in range(n):
        top = min(b, n - 1 - j)
        x0 = y0[j] * inv[j]
        y0[j] = x0
        for k in range(1, top + 1):
            y0[j + k] -= chol[k, j] * x0
        if j < m:
            x1 = y1[j] * inv[j]
            y1[j] = x1
            for k in range(1, min(b, m - 1 - j) + 1):
                y1[j + k] -= chol[k, j] * x1
    for j in range(n - 1, -1, -1):
        top = min(b, n - 1 - j)
        s0 = y0[j]
        for k in range(1, top + 1):
            s0 -= chol[k, j] * y0[j + k]
        y0[j] = s0 * inv[j]
        if j < m:
            s1 = y1[j]
            for k in range(1, min(b, m - 1 - j) + 1):
                s1 -= chol[k, j] * y1[j + k]
            y1[j] = s1 * inv[j]


@njit(cache=True)
def cholesky_solve_b3(chol, inv, y0, y1, n, m):
    """:func:`cholesky_solve2` for half-bandwidth 3 (the Hermite beam's), the pending values
    held in registers so that a row costs one multiply-add chain, and the two right-hand
    sides' chains interleaved over their common rows (independent: they overlap in the
    pipeline) (n >= m >= 4)."""
    l1, l2, l3 = chol[1], chol[2], chol[3]
    # forward: L z = y, both over the first m rows, then y0 alone
    a1, a2, a3 = y0[0], y0[1], y0[2]
    b1, b2, b3 = y1[0], y1[1], y1[2]
    for j in range(m):
        x0 = a1 * inv[j]
        x1 = b1 * inv[j]
        y0[j] = x0
        y1[j] = x1
        nxt0 = y0[j + 3] if j + 3 < n else 0.0
        nxt1 = y1[j + 3] if j + 3 < m else 0.0
        a1 = a2 - l1[j] * x0
        b1 = b2 - l1[j] * x1
        a2 = a3 - l2[j] * x0
        b2 = b3 - l2[j] * x1
        a3 = nxt0 - l3[j] * x0
        b3 = nxt1 - l3[j] * x1
    for j in range(m, n):
        x0 = a1 * inv[j]
        y0[j] = x0
        nxt0 = y0[j + 3] if j + 3 < n else 0.0
        a1 = a2 - l1[j] * x0
        a2 = a3 - l2[j] * x0
        a3 = nxt0 - l3[j] * x0
    # back: L^T x = z, y0 alone over its last n - m rows, then both
    p1 = 0.0
    p2 = 0.0
    p3 = 0.0
    for j in range(n - 1, m - 1, -1):
        s0 = y0[j] - l3[j] * p3 - l2[j] * p2
        x0 = (s0 - l1[j] * p1) * inv[j]
        y0[j] = x0
        p3 = p2
        p2 = p1
        p1 = x0
    q1 = 0.0
    q2 = 0.0
    q3 = 0.0
    for j in range(m - 1, -1, -1):
        s0 = y0[j] - l3[j] * p3 - l2[j] * p2
        s1 = y1[j] - l3[j] * q3 - l2[j] * q2
        x0 = (s0 - l1[j] * p1) * inv[j]
        x1 = (s1 - l1[j] * q1) * inv[j]
        y0[j] = x0
        y1[j] = x1
        p3 = p2
        p2 = p1
        p1 = x0
        q3 = q2
        q2 = q1
        q1 = x1


@njit(cache=True)
def lu_solve(lu, piv, kl, ku, y, n):
    """Solve S x = y in place (LAPACK dgbtrs, no transpose) with the dgbtrf factors lu
    (2 kl + ku + 1, n) and 0-based pivots piv (n,)."""
    kd = kl + ku
    if kl > 0:
        for j in range(n - 1):
            lm = min(kl, n - 1 - j)
            p = int(piv[j])
            if p != j:
                t = y[p]
                y[p] = y[j]
                y[j] = t
            yj = y[j]
            for k in range(1, lm + 1):
                y[j + k] -= lu[kd + k, j] * yj
    for j in range(n - 1, -1, -1):
        yj = y[j] / lu[kd, j]
        y[j] = yj
        lo = max(0, j - kd)
        for i in range(lo, j):
            y[i] -= lu[kd + i - j, j] * yj
