"""The current as the user gave it and its quadrature on the mesh (docs/physics.md §6).

A :class:`CurrentField` is c(z) (2 components) [m/s] piecewise linear on pieces
[edges[i], edges[i+1]] covering the riser [0, L], with jumps allowed at the edges: a band
(constant inside, still water outside), a profile table interpolated linearly (or held per
bin), nodal values (linear between nodes). A :class:`CurrentQuadrature` splits every element
at every edge of the field and puts Gauss points on each piece, so that the loads
int N_i f(c(z), v(z)) dz are integrated with the current as given, not as sampled at nodes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..structure.elements import hermite
from .hydrodynamics import CurrentError, check_current_speed

#: How a K x 3 profile table is read between its points.
INTERPOLATIONS = ("linear", "bins")
#: Gauss–Legendre points per piece of an element: 3 integrate int N_i f exactly for a load f
#: up to quadratic on the piece (N cubic: degree <= 5), i.e. k |c| c of a band, of bins and of a
#: linear profile of fixed direction; for a turning profile or a moving riser the error is
#: O(h^6) per piece. (2 points would integrate a linear load against N with an O(h^2) error.)
GAUSS_POINTS = 3
_XG, _WG = np.polynomial.legendre.leggauss(GAUSS_POINTS)
_XI, _W = 0.5 * (_XG + 1.0), 0.5 * _WG
#: Edges closer than this fraction of the length to a node (or each other) are merged with it.
EDGE_SNAP = 1e-9


def _finite(arr: np.ndarray, what: str) -> None:
    if not np.all(np.isfinite(arr)):
        raise CurrentError(f"{what} holds NaN or infinite values", "non_finite")


@dataclass(frozen=True, eq=False)
class CurrentField:
    """c(z) [m/s] linear from ``start[i]`` to ``end[i]`` on each piece [edges[i], edges[i+1]].

    edges (P + 1,) [m] increasing from 0 to L; start, end (P, 2) [m/s] (c_x, c_y)."""

    edges: np.ndarray
    start: np.ndarray
    end: np.ndarray

    # -- construction ----------------------------------------------------------------------
    @classmethod
    def band(cls, length: float, cx: float, cy: float, z_min: float = 0.0,
             z_max: float = -1.0) -> "CurrentField":
        """(cx, cy) [m/s] on z_min <= z <= z_max [m] (z_max < 0: up to ``length``), still
        water elsewhere."""
        for name, v in (("c_x", cx), ("c_y", cy), ("z_min", z_min), ("z_max", z_max)):
            if not math.isfinite(v):
                raise CurrentError(f"current {name} is not finite: {v!r}", "non_finite")
        check_current_speed(math.hypot(cx, cy))
        top = length if z_max < 0 else min(z_max, length)
        low = max(z_min, 0.0)
        if not low < top:   # an empty band: still water
            return cls.still(length)
        edges = np.unique([0.0, low, top, length])
        mid = 0.5 * (edges[:-1] + edges[1:])
        val = np.zeros((mid.size, 2))
        val[(mid > low) & (mid < top)] = cx, cy
        return cls(edges, val, val.copy())

    @classmethod
    def still(cls, length: float) -> "CurrentField":
        """No current over [0, length] [m]."""
        return cls(np.array([0.0, length]), np.zeros((1, 2)), np.zeros((1, 2)))

    @classmethod
    def profile(cls, length: float, table, interpolation: str = "linear") -> "CurrentField":
        """A K x 3 table of (z [m], c_x, c_y [m/s]) rows, z strictly increasing. ``linear``:
        linear between the points, held constant beyond the ends; ``bins``: row k holds from
        the midpoint with row k - 1 to the midpoint with row k + 1 (an ADCP bin about its
        centre), the first and last bins reaching the ends of the riser."""
        tab = np.asarray(table, float)
        if tab.ndim == 1:
            if tab.size % 3:
                raise CurrentError(f"current profile of {tab.size} values is not K x 3")
            tab = tab.reshape(-1, 3)
        if tab.ndim != 2 or tab.shape[1] != 3 or tab.shape[0] < 1:
            raise CurrentError(f"current profile must be K x 3 (z, c_x, c_y), got shape "
                               f"{tab.shape}")
        _finite(tab, "current profile")
        zt = tab[:, 0]
        if tab.shape[0] > 1 and not np.all(np.diff(zt) > 0):
            raise CurrentError("current profile elevations must strictly increase")
        check_current_speed(float(np.hypot(tab[:, 1], tab[:, 2]).max()), "current profile")
        if interpolation not in INTERPOLATIONS:
            raise CurrentError(f"profile interpolation {interpolation!r}: expected one of "
                               f"{', '.join(INTERPOLATIONS)}")
        if interpolation == "bins":
            cuts = 0.5 * (zt[:-1] + zt[1:])
            edges = np.unique(np.concatenate([[0.0, length], cuts[(cuts > 0) & (cuts < length)]]))
            mid = 0.5 * (edges[:-1] + edges[1:])
            val = tab[np.searchsorted(cuts, mid), 1:]
            return cls(edges, val, val.copy())
        edges = np.unique(np.concatenate([[0.0, length], zt[(zt > 0) & (zt < length)]]))

        def at(z):
            return np.column_stack([np.interp(z, zt, tab[:, 1]), np.interp(z, zt, tab[:, 2])])
        return cls(edges, at(edges[:-1]), at(edges[1:]))

    @classmethod
    def nodal(cls, z: np.ndarray, values) -> "CurrentField":
        """Nodal values (n, 2) [m/s] at the nodes z (n,) [m], linear between them."""
        arr = np.asarray(values, float)
        _finite(arr, "nodal current")
        check_current_speed(float(np.hypot(arr[:, 0], arr[:, 1]).max()), "nodal current")
        return cls(np.asarray(z, float).copy(), arr[:-1].copy(), arr[1:].copy())

    @classmethod
    def from_input(cls, z: np.ndarray, current, z_min: float = 0.0, z_max: float = -1.0,
                   interpolation: str = "linear") -> "CurrentField":
        """A field from any current input on the mesh z (n,) [m]: a CurrentField (kept), a
        vector (c_x, c_y) [m/s] over the band [z_min, z_max] [m], a K x 3 profile table read
        by ``interpolation``, or nodal values (n, 2) [m/s]; :class:`CurrentError` otherwise."""
        if isinstance(current, CurrentField):
            return current
        arr = np.asarray(current, dtype=float)
        length = float(z[-1])
        if arr.shape == (2,):
            return cls.band(length, float(arr[0]), float(arr[1]), z_min, z_max)
        if arr.ndim == 2 and arr.shape[1] == 3:
            return cls.profile(length, arr, interpolation)
        if arr.shape == (np.size(z), 2):
            return cls.nodal(z, arr)
        raise CurrentError(f"current of shape {arr.shape}: expected (2,) vector, (K, 3) "
                           f"profile or ({np.size(z)}, 2) nodal values")

    # -- evaluation ------------------------------------------------------------------------
    @property
    def breaks(self) -> np.ndarray:
        """The interior edges (P - 1,) [m], where the field may jump or kink."""
        return self.edges[1:-1]

    def _on(self, piece: np.ndarray, z: np.ndarray) -> np.ndarray:
        e = self.edges
        t = ((z - e[piece]) / (e[piece + 1] - e[piece]))[:, None]
        return self.start[piece] + t * (self.end[piece] - self.start[piece])

    def values(self, z: np.ndarray) -> np.ndarray:
        """c at elevations z (n,) [m] inside a piece, (n, 2) [m/s]; on an edge where the field
        jumps, the side of larger speed (a node on a band edge is in the band)."""
        z = np.asarray(z, float)
        last = self.start.shape[0] - 1
        left = np.clip(np.searchsorted(self.edges, z, "left") - 1, 0, last)
        right = np.clip(np.searchsorted(self.edges, z, "right") - 1, 0, last)
        a, b = self._on(left, z), self._on(right, z)
        pick = np.hypot(b[:, 0], b[:, 1]) > np.hypot(a[:, 0], a[:, 1])
        return np.where(pick[:, None], b, a)

    def blend(self, other: "CurrentField", s: float) -> "CurrentField":
        """(1 - s) self + s other [m/s], exact on the union of both fields' edges."""
        edges = _merge(self.edges, other.edges, self.edges[-1])
        lo, hi = edges[:-1], edges[1:]
        mid = 0.5 * (lo + hi)

        def ends(f):
            piece = np.clip(np.searchsorted(f.edges, mid, "right") - 1, 0, f.start.shape[0] - 1)
            return f._on(piece, lo), f._on(piece, hi)
        (a0, a1), (b0, b1) = ends(self), ends(other)
        return CurrentField(edges, (1 - s) * a0 + s * b0, (1 - s) * a1 + s * b1)


def _merge(a: np.ndarray, b: np.ndarray, length: float) -> np.ndarray:
    """Sorted union of edge sets a, b [m], points closer than EDGE_SNAP L merged."""
    pts = np.unique(np.concatenate([a, b]))
    keep = np.concatenate([[True], np.diff(pts) > EDGE_SNAP * length])
    return pts[keep]


def configured_field(config, length: float) -> CurrentField:
    """The :class:`CurrentField` of a config's ``current`` section (its profile if given,
    read by ``current.profile_interpolation``) on a riser of ``length`` [m]."""
    c = config.current
    if c.profile:
        return CurrentField.profile(length, np.asarray(c.profile).reshape(-1, 3),
                                    c.profile_interpolation)
    th = math.radians(c.direction)
    return CurrentField.band(length, c.speed * math.cos(th), c.speed * math.sin(th), c.z_min,
                             c.z_max)


class CurrentQuadrature:
    """Gauss points on the pieces of the elements of a mesh between the edges ``breaks``.

    For node elevations z (n_nodes,) [m] and interior edges (m,) [m], every element is split
    at the edges inside it and each piece gets :data:`GAUSS_POINTS` points, n_g in all.
    Attributes: ``z`` (n_g,) [m] the points; ``weight`` (n_g,) [m]; ``interp`` (n_g, n_t)
    [-, m] Hermite interpolation of the transverse free DOFs (one plane, pinned ends removed)
    to the points, v(z_g) = interp @ v; ``load`` (n_t, n_g) [m] = interp^T diag(weight), the
    consistent DOF loads [N] of point intensities [N/m]; ``hat`` (n_g, n_nodes) [-] linear
    interpolation of nodal values."""

    def __init__(self, z_nodes: np.ndarray, breaks: np.ndarray) -> None:
        z_nodes = np.asarray(z_nodes, float)
        n_nodes = z_nodes.size
        length = z_nodes[-1] - z_nodes[0]
        self.breaks = np.asarray(breaks, float).copy()
        near = np.clip(np.searchsorted(z_nodes, self.breaks), 1, n_nodes - 1)
        gap = np.minimum(np.abs(self.breaks - z_nodes[near - 1]),
                         np.abs(self.breaks - z_nodes[near]))
        inner = self.breaks[gap > EDGE_SNAP * length]    # an edge on a node adds no piece
        cuts = np.unique(np.concatenate([z_nodes, inner]))
        lo, span = cuts[:-1], np.diff(cuts)
        elem = np.clip(np.searchsorted(z_nodes, lo + 0.5 * span, "right") - 1, 0, n_nodes - 2)
        zg = (lo[:, None] + span[:, None] * _XI[None, :]).ravel()
        eg = np.repeat(elem, _XI.size)
        h = np.diff(z_nodes)[eg]
        xi = (zg - z_nodes[eg]) / h
        self.z = zg
        self.weight = (span[:, None] * _W[None, :]).ravel()
        self.element = eg
        shape = hermite(xi, np.ones(1))[0][0]           # (n_g, 4) on a unit element
        shape[:, 1] *= h
        shape[:, 3] *= h
        full = 2 * n_nodes
        free = np.full(full, -1)
        free[np.setdiff1d(np.arange(full), [0, full - 2])] = np.arange(full - 2)
        cols = free[2 * eg[:, None] + np.arange(4)[None, :]]
        rows = np.repeat(np.arange(zg.size), 4).reshape(-1, 4)
        ok = cols >= 0
        n_t = full - 2
        self.interp = sp.csr_matrix((shape[ok], (rows[ok], cols[ok])), shape=(zg.size, n_t))
        self.load = sp.csr_matrix(self.interp.T @ sp.diags(self.weight))
        self.hat = sp.csr_matrix((np.column_stack([1 - xi, xi]).ravel(),
                                  (np.repeat(np.arange(zg.size), 2),
                                   (eg[:, None] + np.arange(2)[None, :]).ravel())),
                                 shape=(zg.size, n_nodes))

    @property
    def size(self) -> int:
        """n_g, the number of points."""
        return self.z.size

    def fits(self, breaks: np.ndarray) -> bool:
        """Whether the points were made for exactly these interior edges (m,) [m]."""
        return self.breaks.shape == np.shape(breaks) and bool(np.all(self.breaks == breaks))

    def current(self, field: CurrentField) -> np.ndarray:
        """The field at the points, plane-major (2, n_g) [m/s] (no point lies on an edge)."""
        return np.ascontiguousarray(field.values(self.z).T)


def union_breaks(*fields: CurrentField) -> np.ndarray:
    """The interior edges (m,) [m] of all the fields together (close ones merged)."""
    length = float(fields[0].edges[-1])
    edges = fields[0].edges
    for f in fields[1:]:
        edges = _merge(edges, f.edges, length)
    return edges[1:-1]
