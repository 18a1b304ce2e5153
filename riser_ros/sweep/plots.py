"""PNG plots of a sweep (matplotlib's Agg canvas, no display): the mode-selection chart,
the largest RMS amplitude against current speed, and the fatigue life against elevation.

Cases are drawn against their largest current speed [m/s]; cases that differ in other varied
overrides (a top tension, a direction) form separate series, each labelled by those values.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ..analysis.plots import new_figure, save_figure

__all__ = ["mode_selection_plot", "rms_plot", "life_plot", "series_by"]


def series_by(rows: Sequence[dict], columns: Sequence[str]) -> dict[str, list[dict]]:
    """The successful rows grouped by their values of ``columns`` other than the current
    speed (label -> rows sorted by ``speed_ms``)."""
    others = [c for c in columns if c not in ("current.speed", "current.profile")]
    groups: dict[str, list[dict]] = {}
    for r in rows:
        if r["status"] != "ok" or r["speed_ms"] is None:
            continue
        label = ", ".join(f"{c}={r[c]:g}" if isinstance(r[c], float) else f"{c}={r[c]}"
                          for c in others) or "all cases"
        groups.setdefault(label, []).append(r)
    return {k: sorted(v, key=lambda r: r["speed_ms"]) for k, v in groups.items()}


def _against_speed(rows, columns, keys: dict[str, str], ylabel: str, title: str,
                   path: Path, integer: bool) -> Path:
    fig = new_figure(9.0, 4.0)
    axes = fig.subplots(1, len(keys), sharey=True)
    groups = series_by(rows, columns)
    for ax, (key, name) in zip(np.atleast_1d(axes), keys.items()):
        for label, rs in groups.items():
            x = [r["speed_ms"] for r in rs]
            y = [np.nan if r[key] is None else r[key] for r in rs]
            ax.plot(x, y, marker="o", lw=1.0, drawstyle="steps-mid" if integer else "default",
                    label=label)
        ax.set_title(name)
        ax.set_xlabel("current speed [m/s]")
        ax.grid(True, alpha=0.3)
        if integer:
            ax.yaxis.get_major_locator().set_params(integer=True)
    np.atleast_1d(axes)[0].set_ylabel(ylabel)
    np.atleast_1d(axes)[0].legend(fontsize="small", loc="best")
    fig.suptitle(title)
    return save_figure(fig, path)


def mode_selection_plot(rows: Sequence[dict], columns: Sequence[str], path: Path) -> Path:
    """The dominant cross-flow and in-line mode number [-] against current speed."""
    return _against_speed(rows, columns, {"dominant_mode_crossflow": "cross-flow",
                                          "dominant_mode_inline": "in-line"},
                          "dominant mode [-]", "mode selection", path, integer=True)


def rms_plot(rows: Sequence[dict], columns: Sequence[str], path: Path) -> Path:
    """The largest nodal RMS amplitude A/D [-] against current speed, both directions."""
    return _against_speed(rows, columns, {"max_rms_a_over_d_crossflow": "cross-flow",
                                          "max_rms_a_over_d_inline": "in-line"},
                          "max RMS A/D [-]", "largest RMS amplitude over D_o", path,
                          integer=False)


def life_plot(rows: Sequence[dict], long_term: dict | None, elevation: np.ndarray | None,
              path: Path) -> Path:
    """Fatigue life [year] against elevation [m] (log scale): each case thin, the long-term
    life of the scatter diagram bold."""
    fig = new_figure(5.0, 6.0)
    ax = fig.subplots()
    drawn = False
    for r in rows:
        if r["status"] == "ok" and r.get("life_years") is not None and elevation is not None \
                and len(r["life_years"]) == len(elevation):
            life = np.asarray(r["life_years"], float)
            ax.plot(np.where(np.isfinite(life), life, np.nan), elevation, color="grey",
                    lw=0.6, alpha=0.6, label=None if drawn else "each case")
            drawn = True
    if long_term is not None:
        life = np.asarray([np.inf if v is None else v for v in long_term["life_years"]], float)
        ax.plot(np.where(np.isfinite(life), life, np.nan), long_term["elevation_m"],
                color="tab:red", lw=2.0, label="long term (scatter diagram)")
        drawn = True
    if drawn:
        ax.set_xscale("log")
        ax.legend(fontsize="small", loc="best")
    ax.set_xlabel("fatigue life [year]")
    ax.set_ylabel("elevation z above the bottom pin [m]")
    ax.set_title("fatigue life against elevation")
    ax.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)
