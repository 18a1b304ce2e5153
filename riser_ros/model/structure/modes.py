"""Natural frequencies and mode shapes (docs/physics.md §9).

Without flow: K phi = omega^2 M phi (symmetric, banded). With internal flow the Coriolis term
makes it quadratic, (lambda^2 M + lambda G + K) phi = 0, solved in state space
[[0, I], [-K, -G]] x = lambda [[I, 0], [0, M]] x; G is skew, so lambda = i omega.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

if TYPE_CHECKING:
    from .riser import Riser

#: Below this many DOFs dense eigensolvers are used; above, shift-invert Lanczos/Arnoldi.
DENSE_EIG_LIMIT = 700


@dataclass(frozen=True)
class Modes:
    """frequencies_hz (n_modes,) ascending [Hz]; shapes (n_modes, n_nodes) transverse
    displacement of one plane, each scaled to a maximum of 1 [-]; elevation (n_nodes,) [m]."""

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    elevation: np.ndarray


def _nodal(riser: Riser, vecs: np.ndarray) -> np.ndarray:
    shapes = np.zeros((vecs.shape[1], riser.n_nodes))
    shapes[:, 1:-1] = vecs[riser.u_index].T
    peak = np.abs(shapes).max(axis=1, keepdims=True)
    peak[peak == 0] = 1.0
    idx = np.argmax(np.abs(shapes), axis=1)
    sign = np.sign(shapes[np.arange(len(idx)), idx])
    return shapes / peak * sign[:, None]


def compute_modes(riser: Riser, n_modes: int = 10, top_tension: float | None = None,
                  flow_speed: float = 0.0) -> Modes:
    """The lowest ``n_modes`` transverse modes for a wall top tension [N] and flow speed [m/s]."""
    n_modes = int(min(n_modes, riser.n_t - 2))
    k = riser.stiffness(riser.effective_tension(top_tension), flow_speed)
    m = riser.mass
    if flow_speed == 0.0 or riser.props.contents_mass == 0.0:
        if riser.n_t <= DENSE_EIG_LIMIT:
            lam, vec = sla.eigh(k.toarray(), m.toarray(), subset_by_index=[0, n_modes - 1])
        else:
            lam, vec = spla.eigsh(k.tocsc(), k=n_modes, M=m.tocsc(), sigma=0.0, which="LM")
            order = np.argsort(lam)
            lam, vec = lam[order], vec[:, order]
        freqs = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi)
        return Modes(freqs, _nodal(riser, vec), riser.z.copy())
    g = riser.gyroscopic(flow_speed)
    n = riser.n_t
    eye = sp.identity(n, format="csr")
    a = sp.bmat([[None, eye], [-k, -g]], format="csc")
    b = sp.bmat([[eye, None], [None, m]], format="csc")
    if 2 * n <= DENSE_EIG_LIMIT:
        lam, vec = sla.eig(a.toarray(), b.toarray())
    else:
        lam, vec = spla.eigs(a, k=2 * n_modes + 2, M=b, sigma=0.0, which="LM")
    keep = lam.imag > 1e-9
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(lam.imag)[:n_modes]
    lam, vec = lam[order], vec[:n, order]
    # complex shapes: take the real shape of largest norm (a standing wave for small U)
    phase = np.exp(-1j * np.angle(vec[np.argmax(np.abs(vec), axis=0), np.arange(vec.shape[1])]))
    shapes = _nodal(riser, np.real(vec * phase[None, :]))
    return Modes(lam.imag / (2 * np.pi), shapes, riser.z.copy())
