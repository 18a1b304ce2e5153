"""Banded matrices: LAPACK band storage, one LU factorisation, many solves."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack


def bandwidths(a: sp.spmatrix) -> tuple[int, int]:
    """Lower and upper bandwidths (kl, ku) of a sparse matrix."""
    coo = sp.coo_matrix(a)
    if coo.nnz == 0:
        return 0, 0
    d = coo.row - coo.col
    return int(max(d.max(), 0)), int(max(-d.min(), 0))


def to_lapack_band(a: sp.spmatrix, kl: int, ku: int) -> np.ndarray:
    """General band storage for LAPACK ?gbtrf: shape (2 kl + ku + 1, n), A[i, j] at
    ab[kl + ku + i - j, j]."""
    coo = sp.coo_matrix(a)
    n = coo.shape[0]
    ab = np.zeros((2 * kl + ku + 1, n), order="F")
    np.add.at(ab, (kl + ku + coo.row - coo.col, coo.col), coo.data)
    return ab


class BandedLU:
    """LU factorisation of a square banded matrix (non-symmetric allowed), solved many times.

    ``solve(b)`` takes b of shape (n,) or (n, k) and returns x with A x = b.
    """

    def __init__(self, a: sp.spmatrix) -> None:
        self.n = a.shape[0]
        self.kl, self.ku = bandwidths(a)
        ab = to_lapack_band(a, self.kl, self.ku)
        lu, piv, info = lapack.dgbtrf(ab, self.kl, self.ku, overwrite_ab=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"banded LU failed: singular pivot {info}")
        self._lu, self._piv = lu, piv
        self._dgbtrs = lapack.dgbtrs

    def solve(self, b: np.ndarray) -> np.ndarray:
        """x [same units as A^-1 b] with A x = b; b: (n,) or (n, k)."""
        x, info = self._dgbtrs(self._lu, self.kl, self.ku, b, self._piv)
        if info != 0:  # pragma: no cover - only on a LAPACK argument error
            raise np.linalg.LinAlgError(f"banded solve failed: info {info}")
        return x


    def solve_inplace(self, bt: np.ndarray) -> None:
        """Solve in place for a C-contiguous right-hand side stored transposed, bt (k, n)
        (its transpose is the Fortran (n, k) array LAPACK overwrites)."""
        _, info = self._dgbtrs(self._lu, self.kl, self.ku, bt.T, self._piv, overwrite_b=1)
        if info != 0:  # pragma: no cover
            raise np.linalg.LinAlgError(f"banded solve failed: info {info}")

