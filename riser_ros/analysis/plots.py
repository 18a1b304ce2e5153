"""PNG plots of an analysis (matplotlib's Agg canvas, no pyplot state, no display needed).

Elevation is drawn vertically (the riser stands up), displacements in mm when they are small.
Every figure has a title, axis labels with units and a legend.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .envelopes import Envelope
from .transfer import INPUT_POWER_FLOOR, TransferFunction

__all__ = ["displacement_envelopes", "moment_envelopes", "time_history", "spectrogram_plot",
           "transfer_plot", "envelope_overlay", "fatigue_plot", "new_figure", "save_figure"]

_DPI = 110


def new_figure(width: float, height: float) -> Figure:
    """An Agg-backed figure of width x height [inch], constrained layout (no display)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG to ``path`` (its directory made); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    return path


def _length_scale(values: Sequence[np.ndarray]) -> tuple[float, str]:
    """(factor, unit) to draw lengths [m] in mm when all are below 0.1 m."""
    big = max((float(np.nanmax(np.abs(v))) for v in values if np.size(v)), default=0.0)
    return (1e3, "mm") if big < 0.1 else (1.0, "m")


def _envelope_axes(ax, z: np.ndarray, env: Envelope, scale: float, title: str,
                   unit: str) -> None:
    ax.fill_betweenx(z, env.minimum * scale, env.maximum * scale, color="tab:blue",
                     alpha=0.18, label="min..max")
    ax.plot(env.maximum * scale, z, color="tab:blue", lw=1.2, label="max")
    ax.plot(env.minimum * scale, z, color="tab:blue", lw=1.2, ls="--", label="min")
    ax.plot(env.mean * scale, z, color="black", lw=1.0, label="mean")
    ax.plot(env.rms * scale, z, color="tab:red", lw=1.2, label="RMS about the mean")
    ax.axvline(0.0, color="grey", lw=0.6)
    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.set_title(title)
    ax.set_xlabel(f"{title} [{unit}]")
    ax.set_ylabel("elevation z above the bottom pin [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="best")


def displacement_envelopes(z: np.ndarray, envelopes: Mapping[str, Envelope], path: Path,
                           title: str) -> Path:
    """Max/min/mean/RMS of the displacement components (``inline``, ``crossflow``, ...) [m]
    against elevation z (n,) [m], one panel per component."""
    names = list(envelopes)
    scale, unit = _length_scale([np.concatenate([e.maximum, e.minimum])
                                 for e in envelopes.values()])
    fig = new_figure(4.2 * len(names), 6.0)
    axes = fig.subplots(1, len(names), sharey=True, squeeze=False)[0]
    for ax, name in zip(axes, names):
        _envelope_axes(ax, z, envelopes[name], scale, f"{name} displacement", unit)
    fig.suptitle(title)
    return save_figure(fig, path)


def moment_envelopes(z: np.ndarray, envelopes: Mapping[str, Envelope], path: Path,
                     title: str, stress_max: np.ndarray | None = None) -> Path:
    """Max/min/mean/RMS of bending-moment components [N m] against elevation (n,) [m], plus
    the per-node maximum fibre stress [MPa] in a last panel when given."""
    names = list(envelopes)
    panels = len(names) + (stress_max is not None)
    fig = new_figure(4.2 * panels, 6.0)
    axes = fig.subplots(1, panels, sharey=True, squeeze=False)[0]
    for ax, name in zip(axes, names):
        _envelope_axes(ax, z, envelopes[name], 1.0, f"{name} bending moment", "N m")
    if stress_max is not None:
        ax = axes[-1]
        ax.plot(stress_max / 1e6, z, color="tab:purple", lw=1.4, label="max over time")
        ax.set_title("maximum fibre stress")
        ax.set_xlabel("maximum fibre stress [MPa]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    axes[0].set_ylabel("elevation z above the bottom pin [m]")
    fig.suptitle(title)
    return save_figure(fig, path)


def time_history(time: np.ndarray, series: Mapping[str, np.ndarray], path: Path, title: str,
                 inputs: Mapping[str, tuple[np.ndarray, str]] = {},
                 transient: float | None = None, zoom_s: float | None = None) -> Path:
    """Displacement components [m] against time (n,) [s], one row each, then one row per
    input ``{label: (values (n,), unit)}``; a dotted line marks the end of the transient.
    With ``zoom_s`` [s] a narrow right-hand column repeats the last zoom_s seconds."""
    names = list(series)
    scale, unit = _length_scale(list(series.values()))
    rows = [(f"{n} [{unit}]", series[n] * scale, "tab:blue", "default") for n in names]
    rows += [(f"{label} [{u}]", v, "tab:green", "steps-post") for label, (v, u) in inputs.items()]
    zoom = zoom_s is not None and 0 < zoom_s < float(time[-1] - time[0])
    fig = new_figure(12.0 if zoom else 10.0, 2.3 * len(rows) + 0.7)
    grid = fig.subplots(len(rows), 2 if zoom else 1, sharex="col", squeeze=False,
                        width_ratios=[3, 1] if zoom else None)
    recent = time >= time[-1] - zoom_s if zoom else None
    for k, (label, values, colour, style) in enumerate(rows):
        ax = grid[k, 0]
        ax.plot(time, values, lw=0.7, color=colour, drawstyle=style)
        ax.set_ylabel(label)
        if transient:
            ax.axvline(transient, color="grey", ls=":", lw=1.0)
        if zoom:
            grid[k, 1].plot(time[recent], values[recent], lw=1.0, color=colour,
                            drawstyle=style)
            grid[k, 1].xaxis.set_major_locator(MaxNLocator(4))
        for a in grid[k]:
            a.grid(True, alpha=0.3)
    grid[-1, 0].set_xlabel("time from the start of the recording [s]")
    if zoom:
        grid[0, 1].set_title(f"last {zoom_s:.3g} s", fontsize="medium")
        grid[-1, 1].set_xlabel("time [s]")
    fig.suptitle(title + ("  (dotted: end of the skipped transient)" if transient else ""))
    return save_figure(fig, path)


def spectrogram_plot(panels: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
                     path: Path, title: str, t_offset: float = 0.0,
                     natural_hz: Sequence[float] = (), f_max: float | None = None,
                     t_range: tuple[float, float] | None = None) -> Path:
    """Spectrograms ``{name: (frequency [Hz], window-centre time [s], PSD [m^2/Hz])}`` as
    log-power images (60 dB range), one panel each; dashed lines at natural frequencies [Hz];
    frequencies up to f_max; the time axis over ``t_range`` [s] (the record)."""
    fig = new_figure(10.0, 3.2 * len(panels) + 0.6)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (name, (f, t, s)) in zip(axes, panels.items()):
        keep = f <= (f_max if f_max else f[-1])
        ax.set_ylabel(f"{name}\nfrequency [Hz]")
        if not np.any(s[keep] > 0):
            ax.text(0.5, 0.5, f"no {name} motion", transform=ax.transAxes, ha="center",
                    va="center")
            ax.set_xlim(t_offset + t[0], t_offset + t[-1])
            ax.set_ylim(0.0, f[keep][-1])
            continue
        power = 10.0 * np.log10(np.maximum(s[keep], np.max(s[keep]) * 1e-12))
        mesh = ax.pcolormesh(t + t_offset, f[keep], power, shading="nearest", cmap="viridis",
                             vmin=power.max() - 60.0, vmax=power.max())
        fig.colorbar(mesh, ax=ax, label="PSD [dB re 1 m^2/Hz]")
        for k, fn in enumerate(natural_hz):
            if f_max is None or fn <= f_max:
                ax.axhline(fn, color="white", ls="--", lw=0.7,
                           label="natural frequencies" if k == 0 else None)
        if len(natural_hz):
            ax.legend(fontsize="small", loc="upper right")
    if t_range is not None:
        axes[-1].set_xlim(*t_range)
    axes[-1].set_xlabel("time from the start of the recording [s] (window centres)")
    fig.suptitle(title)
    return save_figure(fig, path)


def transfer_plot(tf: TransferFunction, path: Path, title: str, gain_unit: str,
                  input_label: str, input_unit: str, natural_hz: Sequence[float] = (),
                  f_max: float | None = None) -> Path:
    """Three panels against frequency [Hz]: the input PSD [input_unit^2/Hz], |H(f)|
    [gain_unit] and the coherence [-] (both where the input has power, ``tf.valid``), with
    the input's spectral peak and the natural frequencies marked."""
    f = tf.frequency
    band = (f > 0) & (f <= (f_max if f_max else f[-1]))
    fig = new_figure(9.0, 8.0)
    ax_p, ax_g, ax_c = fig.subplots(3, 1, sharex=True)
    ax_p.semilogy(f[band], np.maximum(tf.input_psd[band], 1e-300), color="tab:green", lw=1.2,
                  label=f"{input_label} PSD")
    gain = np.where(tf.valid, tf.gain, np.nan)        # NaN breaks the line at the gaps
    coherence = np.where(tf.valid, tf.coherence, np.nan)
    ax_g.semilogy(f[band], gain[band], "o-", ms=3, color="tab:blue", lw=1.2,
                  label="|H| = |P_xy| / P_xx")
    ax_c.plot(f[band], coherence[band], "o-", ms=3, color="tab:orange", lw=1.2,
              label="coherence")
    for ax in (ax_p, ax_g, ax_c):
        if tf.input_peak_hz > 0:
            ax.axvline(tf.input_peak_hz, color="tab:red", ls=":", lw=1.2,
                       label=f"input peak {tf.input_peak_hz:.4g} Hz")
        for k, fn in enumerate(natural_hz):
            if f_max is None or fn <= f_max:
                ax.axvline(fn, color="grey", ls="--", lw=0.7,
                           label="natural frequencies" if k == 0 else None)
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize="small", loc="best")
    ax_p.set_ylabel(f"input PSD [({input_unit})^2/Hz]")
    ax_g.set_ylabel(f"gain |H(f)| [{gain_unit}]")
    floor_db = -10.0 * np.log10(INPUT_POWER_FLOOR)
    ax_g.set_title(f"gain and coherence where the input PSD is within {floor_db:.0f} dB of "
                   "its peak", fontsize="medium")
    ax_c.set_ylabel("coherence gamma^2 [-]")
    ax_c.set_ylim(0.0, 1.05)
    ax_c.set_xlabel(f"frequency [Hz]  (Welch, {tf.nperseg} samples per segment, "
                    f"bin {tf.resolution:.3g} Hz)")
    fig.suptitle(title)
    return save_figure(fig, path)


def envelope_overlay(runs: Mapping[str, tuple[np.ndarray, Mapping[str, Envelope]]],
                     path: Path, title: str, unit: str = "m") -> Path:
    """Envelopes of two (or more) runs ``{label: (z (n,) [m], {component: Envelope})}``
    overlaid, one panel per component shared by all runs: max and min solid/dashed, RMS
    dotted; lengths [m] drawn in mm when small."""
    labels = list(runs)
    names = [c for c in runs[labels[0]][1] if all(c in runs[k][1] for k in labels)]
    scale, shown = (_length_scale([e.maximum for _, envs in runs.values()
                                   for e in envs.values()]) if unit == "m" else (1.0, unit))
    fig = new_figure(4.2 * len(names), 6.0)
    axes = fig.subplots(1, len(names), sharey=True, squeeze=False)[0]
    colours = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for ax, name in zip(axes, names):
        for k, label in enumerate(labels):
            z, envs = runs[label]
            e, c = envs[name], colours[k % len(colours)]
            ax.plot(e.maximum * scale, z, color=c, lw=1.2, label=f"{label}: max")
            ax.plot(e.minimum * scale, z, color=c, lw=1.0, ls="--", label=f"{label}: min")
            ax.plot(e.rms * scale, z, color=c, lw=1.0, ls=":", label=f"{label}: RMS")
        quantity = "displacement" if unit == "m" else "bending moment"
        ax.set_title(f"{name} {quantity}")
        ax.set_xlabel(f"{name} {quantity} [{shown}]")
        ax.xaxis.set_major_locator(MaxNLocator(5))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", loc="best")
    axes[0].set_ylabel("elevation z above the bottom pin [m]")
    fig.suptitle(title)
    return save_figure(fig, path)


def fatigue_plot(z: np.ndarray, life: np.ndarray, ranges: np.ndarray, counts: np.ndarray,
                 path: Path, title: str, worst: int) -> Path:
    """Fatigue life [year] at each node's worst hot spot against elevation (n,) [m] on a log
    scale (nodes without damage left out), and the rainflow histogram of the worst hot spot:
    cycles [-] (half cycles count 0.5) against stress range [MPa] of ranges (k,) [Pa]."""
    fig = new_figure(10.0, 5.5)
    ax_life, ax_hist = fig.subplots(1, 2)
    finite = np.isfinite(life) & (life > 0)
    ax_life.semilogx(life[finite], z[finite], "o-", ms=2.5, lw=1.2, color="tab:red")
    if finite[worst]:
        ax_life.semilogx([life[worst]], [z[worst]], "k*", ms=10, label=f"worst, node {worst}")
        ax_life.legend(fontsize="small")
    ax_life.set_xlabel("fatigue life [year]")
    ax_life.set_ylabel("elevation z above the bottom pin [m]")
    ax_life.set_title("fatigue life at the worst hot spot")
    ax_life.grid(True, which="both", alpha=0.3)
    if ranges.size:
        ax_hist.hist(ranges / 1e6, bins=min(50, max(5, ranges.size // 4)), weights=counts,
                     color="tab:blue")
    ax_hist.set_yscale("log" if ranges.size else "linear")
    ax_hist.set_xlabel("stress range [MPa]")
    ax_hist.set_ylabel("cycles [-]")
    ax_hist.set_title(f"rainflow histogram, node {worst}")
    ax_hist.grid(True, alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)
