"""Sampling checks, Welch segment lengths and spectrograms of recorded series.

Welch estimates of the analysis (transfer functions) use Hann windows, half-overlapping
segments of ``segment_length`` samples (the largest power of two not above a quarter of the
series, so at least seven segments average out the noise) and a constant detrend. The
spectral resolution (the bin width) is fs / nperseg [Hz]. Dominant frequencies come from
:func:`riser_ros.model.runs.response.dominant_frequency`, the one the run summary uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = ["SampleGrid", "Stretch", "longest_stretch", "sample_grid", "on_grid", "segment_length",
           "spectrogram"]

#: Relative spread of the sample intervals beyond which a series is resampled onto a grid.
JITTER_TOLERANCE = 0.01
#: A uniform grid may hold at most this many times the samples it is made from [-] (more: a
#: long gap or a damaged time stamp, which interpolation would only paper over).
MAX_GRID_FACTOR = 4
#: An interval longer than this many median intervals is a gap [-]: the node was paused or
#: stalled (a tick longer than its budget steps the owed steps and publishes once).
GAP_FACTOR = 4
MIN_SEGMENT = 16


@dataclass(frozen=True)
class SampleGrid:
    """The uniform grid of a series: sample interval dt [s], rate fs [Hz], times (n,) [s]
    and whether the recorded times were irregular (then values are interpolated onto it)."""

    dt: float
    fs: float
    time: np.ndarray
    resampled: bool


def sample_grid(time: np.ndarray) -> SampleGrid:
    """The grid of sample times (n >= 2,) [s]: the recorded times if their intervals agree
    with the median interval within JITTER_TOLERANCE, else a uniform grid at that median
    (ValueError if that grid would hold more than MAX_GRID_FACTOR times the samples)."""
    t = np.asarray(time, dtype=float)
    if t.size < 2:
        raise ValueError(f"{t.size} samples: at least two are needed for a sample rate")
    steps = np.diff(t)
    dt = float(np.median(steps))
    if not dt > 0:
        raise ValueError("sample times do not increase (median interval <= 0)")
    if np.max(np.abs(steps - dt)) <= JITTER_TOLERANCE * dt:
        return SampleGrid(dt, 1.0 / dt, t, False)
    span = float(t[-1] - t[0])
    if span > MAX_GRID_FACTOR * t.size * dt:
        raise ValueError(f"{t.size} samples {dt:.4g} s apart span {span:.6g} s: a gap or a "
                         "damaged time stamp; not resampled")
    n = int(math.floor(span / dt + 1e-9)) + 1
    return SampleGrid(dt, 1.0 / dt, t[0] + dt * np.arange(n), True)


@dataclass(frozen=True)
class Stretch:
    """The longest run of samples without a gap: the slice of the series it is, the number of
    gaps in the series and the longest gap [s] at ``gap_at`` [s] (0 and None: no gap)."""

    samples: slice
    gaps: int
    longest_gap_s: float
    gap_at: float | None


def longest_stretch(time: np.ndarray) -> Stretch:
    """The longest stretch of the sample times (n,) [s] whose intervals are at most
    GAP_FACTOR times the median interval (the whole series when there is no gap; the first
    of equally long stretches)."""
    t = np.asarray(time, dtype=float)
    if t.size < 3:
        return Stretch(slice(0, t.size), 0, 0.0, None)
    steps = np.diff(t)
    dt = float(np.median(steps))
    cuts = np.flatnonzero(steps > GAP_FACTOR * dt) if dt > 0 else np.empty(0, dtype=int)
    if cuts.size == 0:
        return Stretch(slice(0, t.size), 0, 0.0, None)
    bounds = np.r_[0, cuts + 1, t.size]
    k = int(np.argmax(np.diff(bounds)))
    worst = int(cuts[np.argmax(steps[cuts])])
    return Stretch(slice(int(bounds[k]), int(bounds[k + 1])), int(cuts.size),
                   float(steps[worst]), float(t[worst]))


def on_grid(grid: SampleGrid, time: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` (n, ...) sampled at ``time`` (n,) [s], linearly interpolated onto the grid
    (returned unchanged when the grid is the recorded times)."""
    if not grid.resampled:
        return values
    flat = values.reshape(values.shape[0], -1)
    out = np.empty((grid.time.size, flat.shape[1]))
    for k in range(flat.shape[1]):
        out[:, k] = np.interp(grid.time, time, flat[:, k])
    return out.reshape((grid.time.size,) + values.shape[1:])


def segment_length(n: int) -> int:
    """Welch segment length [samples]: the largest power of two <= n / 4 (at least
    MIN_SEGMENT, at most n)."""
    if n < 2:
        raise ValueError(f"{n} samples: too few for a spectrum")
    k = max(int(math.floor(math.log2(max(n / 4.0, 1.0)))), 0)
    return int(min(max(2**k, MIN_SEGMENT), n))


def spectrogram(x: np.ndarray, fs: float, n_windows: int = 60,
                resolution_hz: float | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frequency (n_f,) [Hz], time (n_t,) [s from the series start], PSD (n_f, n_t)
    [unit^2/Hz]) of a series (n,) at ``fs`` [Hz] with scipy.signal.spectrogram: Hann
    windows of a power-of-two length, half overlapping, giving about ``n_windows`` windows
    but at least long enough for a bin width of ``resolution_hz`` [Hz] as long as that
    leaves four windows (and at least MIN_SEGMENT samples)."""
    x = np.asarray(x, dtype=float)
    target = 2.0 * x.size / (n_windows + 1)
    if resolution_hz:
        target = max(target, min(fs / resolution_hz, x.size / 2.5))
    target = max(target, MIN_SEGMENT)
    nseg = int(min(2 ** int(math.ceil(math.log2(target))), x.size))
    f, t, s = signal.spectrogram(x, fs=fs, window="hann", nperseg=nseg, noverlap=nseg // 2,
                                 detrend="constant", scaling="density", mode="psd")
    return f, t, s
