"""Fatigue of a recorded run: hot-spot stress histories, rainflow damage, life per node.

From a loaded recording's bending moments (n_s, n_nodes, 2) [N m] and wall tension
(n_s, n_nodes) [N] (held onto the moment samples; the static wall tension when no tension was
recorded), :func:`fatigue_of` forms the stress at ``fatigue.circumferential_points`` hot spots
round the outer fibre of the structural wall (:class:`riser_ros.model.fatigue.monitor.HotSpots`:
wall area A_s = EA/E, second moment I = EI/E, diameter D_s = ``riser.structural_outer_diameter``
or, when that is negative, ``riser.outer_diameter``), counts each hot spot's cycles by rainflow
and sums Miner's damage on the configured S-N curve, over the samples after the statistics'
transient (:func:`riser_ros.model.runs.response.statistics_window`). Damage rate [1/year] = damage /
window duration; life [year] = 1 / (DFF x damage rate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.config import Config
from ..model.fatigue import SECONDS_PER_YEAR, HotSpots, curve_of, life_years, rainflow_cycles
from ..model.runs import statistics_window
from .dataset import Dataset

__all__ = ["FatigueResult", "fatigue_of", "fatigue_of_arrays"]


@dataclass
class FatigueResult:
    """Fatigue over the analysed window. elevation (n,) [m]; angles (n_p,) [rad] of the hot
    spots from x; damage (n, n_p) [-] over the window of duration_s [s]; rate_per_year (n, n_p)
    [1/year]; life_years (n,) [year] at each node's worst hot spot (with the DFF; inf for no
    damage); worst_spot (n,) index of each node's worst hot spot; worst_node; the rainflow
    ranges [Pa] and counts [-] of the worst node's worst hot spot; settings for the JSON."""

    elevation: np.ndarray
    angles: np.ndarray
    damage: np.ndarray
    duration_s: float
    rate_per_year: np.ndarray
    life_years: np.ndarray
    worst_spot: np.ndarray
    worst_node: int
    worst_ranges: np.ndarray
    worst_counts: np.ndarray
    settings: dict

    def as_dict(self) -> dict:
        """The JSON form: per node (lists over nodes) and the worst node overall."""
        n = self.worst_node
        rows = np.arange(self.damage.shape[0])
        spot = self.worst_spot
        return {
            **self.settings, "duration_s": self.duration_s,
            "per_node": {
                "elevation_m": self.elevation,
                "damage": self.damage[rows, spot],
                "damage_rate_per_year": self.rate_per_year[rows, spot],
                "life_years": self.life_years,
                "hot_spot_angle_deg": np.degrees(self.angles[spot])},
            "worst": {"node": n, "elevation_m": float(self.elevation[n]),
                      "hot_spot_angle_deg": float(np.degrees(self.angles[spot[n]])),
                      "damage": float(self.damage[n, spot[n]]),
                      "damage_rate_per_year": float(self.rate_per_year[n, spot[n]]),
                      "life_years": float(self.life_years[n]),
                      "cycles_counted": float(self.worst_counts.sum())}}


def _wall_tension(ds: Dataset, m_time: np.ndarray, n: int) -> np.ndarray:
    """Wall tension (n_s, n) [N] held onto the moment times, or the static one broadcast."""
    ten = ds.output("tension")
    if ten is not None and ten.time.size:
        idx = np.clip(np.searchsorted(ten.time, m_time, side="right") - 1, 0, None)
        return ten.values[idx, :, 1]
    from .summary import riser_for
    riser = riser_for(ds)
    static = riser.wall_tension(riser.effective_tension())
    return np.broadcast_to(static, (m_time.size, n))


def fatigue_of(ds: Dataset, cfg: Config | None = None,
               transient: float | None = None) -> FatigueResult | None:
    """The fatigue of recording ``ds`` with the fatigue settings of ``cfg`` (default the
    recorded config); line properties always from the recorded config. Skips ``transient``
    [s] (default analysis.transient) by statistics_window. None without moments or with fewer
    than two samples in the window."""
    mom = ds.output("bending_moments")
    if mom is None or mom.time.size < 2:
        return None
    wall = _wall_tension(ds, mom.time, mom.values.shape[1])
    return fatigue_of_arrays(ds.config, ds.elevation, mom.time, mom.values, wall, cfg,
                             transient)


def fatigue_of_arrays(rec: Config, elevation: np.ndarray, time: np.ndarray,
                      moments: np.ndarray, wall: np.ndarray, cfg: Config | None = None,
                      transient: float | None = None) -> FatigueResult | None:
    """:func:`fatigue_of` on arrays (a run held in memory, e.g. a sweep's case): elevation
    (n,) [m]; time (n_s,) [s]; moments (n_s, n, 2) [N m]; wall tension (n_s, n) [N] at those
    times; line properties from ``rec``, fatigue settings from ``cfg`` (default ``rec``)."""
    cfg = rec if cfg is None else cfg
    if time.size < 2:
        return None
    skip = float(rec.analysis.transient if transient is None else transient)
    w = statistics_window(time, skip)
    t, moments, wall = time[w.start:], moments[w.start:], wall[w.start:]
    if t.size < 2:
        return None
    n = moments.shape[1]
    # line properties from the recorded config, fatigue settings from cfg
    spots = HotSpots.from_config(rec.replace(**{f"fatigue.{k}": getattr(cfg.fatigue, k)
                                                for k in ("circumferential_points", "scf",
                                                          "thickness_ref", "thickness_exponent",
                                                          "stress_resolution")}))
    f = cfg.fatigue
    curve = curve_of(cfg)
    n_p = spots.n_points
    duration = float(t[-1] - t[0])
    damage = np.zeros((n, n_p))
    for j in range(n):
        stress = spots.stress(wall[:, j], moments[:, j])
        for k in range(n_p):
            damage[j, k] = curve.damage(*rainflow_cycles(stress[:, k]))
    rate_s = damage / duration if duration > 0 else np.full_like(damage, math.nan)
    spot = np.argmax(damage, axis=1)
    worst = int(np.argmax(damage[np.arange(n), spot]))
    stress = spots.stress(wall[:, worst], moments[:, worst])
    ranges, counts = rainflow_cycles(stress[:, spot[worst]])
    settings = {"sn_curve": curve.name, "environment": f.environment,
                "sn_user": list(f.sn_user), "scf": f.scf, "dff": f.dff,
                "thickness_factor": spots.factor / f.scf,
                "circumferential_points": n_p, "structural_outer_diameter_m": spots.diameter,
                "wall_area_m2": spots.area, "second_moment_m4": spots.inertia,
                "transient_s": w.transient_s, "window_s": [float(t[0]), float(t[-1])]}
    return FatigueResult(np.asarray(elevation), spots.angles, damage, duration,
                         rate_s * SECONDS_PER_YEAR,
                         np.asarray(life_years(rate_s[np.arange(n), spot], f.dff)),
                         spot, worst, ranges, counts, settings)
