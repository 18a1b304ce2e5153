"""Envelopes over time, node by node, and where and when the extremes occurred.

Displacements split into in-line and cross-flow (relative to one current direction) with
:func:`riser_ros.model.runs.response.split_directions`, plus the x, y and axial components;
bending moments the same way plus the resultant |M|; the maximum fibre stress from
:func:`riser_ros.model.structure.outputs.fibre_stress`. RMS values are about the time mean (the
dynamic part), as in ``riser sim``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import Riser
from ..model.runs import split_directions
from ..model.structure import fibre_stress

__all__ = ["Envelope", "envelope", "peak", "component_summary", "displacement_components",
           "moment_components", "StressPeak", "stress_peak", "worst_node"]

_STRESS_CHUNK = 4096


@dataclass(frozen=True)
class Envelope:
    """Per-node statistics over time, each (n_nodes,) in the series' unit: maximum, minimum,
    mean and RMS about the mean."""

    maximum: np.ndarray
    minimum: np.ndarray
    mean: np.ndarray
    rms: np.ndarray

    def as_dict(self) -> dict[str, list[float]]:
        return {"max": self.maximum.tolist(), "min": self.minimum.tolist(),
                "mean": self.mean.tolist(), "rms": self.rms.tolist()}


def envelope(x: np.ndarray) -> Envelope:
    """The :class:`Envelope` of a series (n_s, n_nodes) (n_s >= 1)."""
    if x.ndim != 2 or x.shape[0] == 0:
        raise ValueError(f"series of shape {x.shape}: expected (n_samples >= 1, n_nodes)")
    return Envelope(x.max(axis=0), x.min(axis=0), x.mean(axis=0), x.std(axis=0))


def peak(x: np.ndarray, time: np.ndarray, elevation: np.ndarray) -> dict[str, float | int]:
    """The sample of largest |x| of a series (n_s, n_nodes): its signed ``value``, ``node``,
    ``elevation_m`` [m] and ``time_s`` [s]."""
    k = int(np.argmax(np.abs(x)))
    i, j = divmod(k, x.shape[1])
    return {"value": float(x[i, j]), "node": int(j), "elevation_m": float(elevation[j]),
            "time_s": float(time[i])}


def component_summary(x: np.ndarray, time: np.ndarray, elevation: np.ndarray,
                      unit: str) -> dict:
    """Extremes and envelope of one component (n_s, n_nodes) [unit]: ``max_abs_<unit>`` with
    the signed value, node, elevation [m] and time [s] where it occurred; ``max_rms_<unit>``
    with its node and elevation; ``envelope`` (per-node lists, see :class:`Envelope`)."""
    env = envelope(x)
    p = peak(x, time, elevation)
    j = int(np.argmax(env.rms))
    return {f"max_abs_{unit}": abs(p["value"]), f"value_{unit}": p["value"], "node": p["node"],
            "elevation_m": p["elevation_m"], "time_s": p["time_s"],
            f"max_rms_{unit}": float(env.rms[j]), "rms_node": j,
            "rms_elevation_m": float(elevation[j]), "envelope": env.as_dict()}


def displacement_components(disp: np.ndarray, direction_deg: float) -> dict[str, np.ndarray]:
    """``inline``, ``crossflow`` (relative to a current towards ``direction_deg`` [deg from
    x]), ``x``, ``y`` and ``axial`` series (n_s, n_nodes) [m] of displacements (n_s, n, 3)."""
    inline, cross = split_directions(disp[..., :2], float(direction_deg))
    return {"inline": inline, "crossflow": cross, "x": disp[..., 0], "y": disp[..., 1],
            "axial": disp[..., 2]}


def moment_components(moments: np.ndarray, direction_deg: float) -> dict[str, np.ndarray]:
    """``inline`` (M . e_inline: the moment bending the riser in the in-line plane),
    ``crossflow`` and ``resultant`` |M| series (n_s, n_nodes) [N m] of moments (n_s, n, 2)."""
    inline, cross = split_directions(moments, float(direction_deg))
    return {"inline": inline, "crossflow": cross,
            "resultant": np.hypot(moments[..., 0], moments[..., 1])}


@dataclass(frozen=True)
class StressPeak:
    """Maximum fibre stress per node (n_nodes,) [Pa] over time, and the overall maximum
    ``value`` [Pa] with its node, elevation [m] and time [s]."""

    per_node: np.ndarray
    value: float
    node: int
    elevation_m: float
    time_s: float

    def as_dict(self) -> dict:
        return {"max_Pa": self.value, "node": self.node, "elevation_m": self.elevation_m,
                "time_s": self.time_s, "per_node_max_Pa": self.per_node.tolist()}


def stress_peak(riser: Riser, moments: np.ndarray, wall_tension: np.ndarray,
                time: np.ndarray, elevation: np.ndarray) -> StressPeak:
    """Maximum fibre stress sigma = T_w / A_s + |M| D_o / (2 I) over samples of moments
    (n_s, n, 2) [N m] and wall tension (n_s, n) [N] at the same times (n_s,) [s], computed in
    chunks with :func:`riser_ros.model.structure.outputs.fibre_stress` for ``riser``."""
    n_s, n = moments.shape[:2]
    if wall_tension.shape != (n_s, n):
        raise ValueError(f"wall tension of shape {wall_tension.shape} for moments "
                         f"{moments.shape[:2]}")
    per_node = np.full(n, -np.inf)
    best = (-np.inf, 0, 0)
    for start in range(0, n_s, _STRESS_CHUNK):
        stop = min(start + _STRESS_CHUNK, n_s)
        m = moments[start:stop].reshape(-1, 2)
        s = fibre_stress(riser, wall_tension[start:stop].reshape(-1), m).reshape(stop - start, n)
        np.maximum(per_node, s.max(axis=0), out=per_node)
        k = int(np.argmax(s))
        if s.flat[k] > best[0]:
            i, j = divmod(k, n)
            best = (float(s.flat[k]), start + i, j)
    value, i, j = best
    return StressPeak(per_node, value, int(j), float(elevation[j]), float(time[i]))


def worst_node(components: dict[str, np.ndarray]) -> int:
    """The node of the largest dynamic motion: the largest sqrt(rms_inline^2 +
    rms_crossflow^2) [m]; if nothing moves, the largest static |(inline, crossflow)|."""
    rms = np.hypot(components["inline"].std(axis=0), components["crossflow"].std(axis=0))
    if np.any(rms > 0):
        return int(np.argmax(rms))
    return int(np.argmax(np.hypot(np.abs(components["inline"]).max(axis=0),
                                  np.abs(components["crossflow"]).max(axis=0))))
