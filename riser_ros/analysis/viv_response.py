"""VIV response metrics of a run: what the riser tests measured (no ROS).

From nodal displacement and bending-moment series, in-line and cross-flow relative to the mean
current (:func:`~riser_ros.model.runs.response.split_directions`), after a start-up transient
(:func:`~riser_ros.model.runs.response.statistics_window`):

- the dominant cross-flow and in-line frequency [Hz]: the peak of the curvature's power
  spectrum summed over the nodes, inside f D / U in [0.05, 0.30] cross-flow and [0.10, 0.60]
  in-line (the windows of the NDP comparisons), refined by a parabola through the log power of
  the three bins at the peak; also as f D / U [-];
- sigma/D [-]: the spatial mean over the interior nodes of the temporal standard deviation of
  the displacement, band-passed (FFT bins zeroed outside) to 0.5 - 1.5 times the dominant
  frequency of its own direction, and unfiltered (``raw``: slow swings of the whole line
  included);
- the fundamental cross-flow strain [-]: the curvature across the flow times D/2, band-passed
  to 0.5 - 1.5 times the dominant cross-flow frequency, its RMS over time at each node, the
  largest over the nodes (Trim et al. 2005, Thorsen et al. 2016 Fig. 8a);
- the Delta Flume trial's metrics (Chaplin et al. 2005b): the dominant cross-flow (and
  in-line) mode, the pinned-pinned sine sin(n pi z / L) with the largest RMS projection of the
  displacement (mean removed, the projection (2/L) int y sin dz by the trapezoid rule), with
  its frequency (the peak of that modal coordinate's spectrum); the largest half
  peak-to-peak cross-flow displacement over D; the largest time-mean in-line displacement over
  D; the largest dynamic in-line amplitude over D (half peak-to-peak of the in-line
  displacement band-passed around the dominant in-line frequency, so that a slow swing of the
  whole line does not count as VIV); the standard deviation of curvature times D, in-line and
  cross-flow, as the RMS over the nodes of each node's standard deviation; the mean and
  standard deviation of the top tension [N].

Curvature is M / EI [1/m] of the bending moments (the element curvatures the node recovers).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..model.runs import split_directions, statistics_window

#: f D / U windows [-] of the dominant frequencies, cross-flow and in-line.
CROSSFLOW_BAND = (0.05, 0.30)
INLINE_BAND = (0.10, 0.60)
#: The band-pass around a dominant frequency f: (0.5 f, 1.5 f).
BAND_PASS = (0.5, 1.5)
#: Sines the dominant mode is chosen among [-].
N_SINES = 30


@dataclass(frozen=True)
class VivResponse:
    """The metrics of the module docstring: frequencies [Hz] and their f D / U [-]; sigma/D
    [-] band-passed and raw; strain [-]; modes [-] (1-based) and their frequencies [Hz];
    displacements over D [-]; curvature standard deviations times D [-]; tension [N]; the
    samples and transient [s] used. None where the record has too few samples or no motion."""

    crossflow_frequency_hz: float | None
    inline_frequency_hz: float | None
    crossflow_strouhal: float | None
    inline_strouhal: float | None
    crossflow_sigma_over_d: float | None
    inline_sigma_over_d: float | None
    crossflow_sigma_over_d_raw: float | None
    inline_sigma_over_d_raw: float | None
    crossflow_fundamental_strain: float | None
    crossflow_mode: int | None
    crossflow_mode_frequency_hz: float | None
    inline_mode: int | None
    inline_mode_frequency_hz: float | None
    crossflow_half_peak_to_peak_over_d: float | None
    inline_mean_over_d: float | None
    inline_dynamic_amplitude_over_d: float | None
    inline_curvature_std_times_d: float | None
    crossflow_curvature_std_times_d: float | None
    top_tension_mean_n: float | None
    top_tension_std_n: float | None
    samples: int
    transient_s: float

    def as_dict(self) -> dict:
        """Plain floats and ints, for JSON."""
        return asdict(self)


def _peak(freq: np.ndarray, power: np.ndarray, lo: float, hi: float) -> float | None:
    """The peak frequency [Hz] of ``power`` (n_f,) inside [lo, hi] [Hz], refined by a parabola
    through the log power of the three bins at the peak; None if the band is empty or flat."""
    inside = np.nonzero((freq >= lo) & (freq <= hi))[0]
    if inside.size == 0 or not np.any(power[inside] > 0):
        return None
    k = int(inside[np.argmax(power[inside])])
    if 0 < k < freq.size - 1 and np.all(power[k - 1:k + 2] > 0):
        a, b, c = np.log(power[k - 1:k + 2])
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
        return float(freq[k] + max(min(shift, 0.5), -0.5) * (freq[1] - freq[0]))
    return float(freq[k])


def band_pass(x: np.ndarray, dt: float, lo: float, hi: float) -> np.ndarray:
    """``x`` (n_t, ...) with its mean removed and every FFT bin outside [lo, hi] [Hz] zeroed
    (along axis 0; dt [s] the sampling interval)."""
    x = x - x.mean(axis=0)
    spec = np.fft.rfft(x, axis=0)
    f = np.fft.rfftfreq(x.shape[0], dt)
    spec[(f < lo) | (f > hi)] = 0.0
    return np.fft.irfft(spec, n=x.shape[0], axis=0)


def _spectrum(x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies (n_f,) [Hz], power summed over the nodes (n_f,)) of x (n_t, n) about its
    mean."""
    spec = np.fft.rfft(x - x.mean(axis=0), axis=0)
    return np.fft.rfftfreq(x.shape[0], dt), np.sum(np.abs(spec) ** 2, axis=1)


def sine_projection(y: np.ndarray, elevation: np.ndarray, n_modes: int = N_SINES
                    ) -> np.ndarray:
    """Modal coordinates a_n(t) = (2/L) int_0^L y sin(n pi z / L) dz (n_t, n_modes) [m] of y
    (n_t, n_nodes) [m] at elevations (n_nodes,) [m], by the trapezoid rule."""
    z = np.asarray(elevation, float)
    length = z[-1] - z[0]
    n = np.arange(1, n_modes + 1)
    shapes = np.sin(np.outer(z - z[0], n) * math.pi / length)        # (n_nodes, n_modes)
    w = np.zeros(z.size)
    dz = np.diff(z)
    w[:-1] += 0.5 * dz
    w[1:] += 0.5 * dz
    return (2.0 / length) * (y @ (w[:, None] * shapes))


def _dominant_sine(y: np.ndarray, elevation: np.ndarray, dt: float
                   ) -> tuple[int | None, float | None]:
    """The sine (1-based) of the largest RMS projection of y (n_t, n_nodes) about its mean,
    and the peak frequency of its coordinate [Hz]."""
    n_modes = max(1, min(N_SINES, (elevation.size - 1) // 2))
    a = sine_projection(y - y.mean(axis=0), elevation, n_modes)
    rms = np.sqrt(np.mean(a * a, axis=0))
    if not np.any(rms > 0):
        return None, None
    k = int(np.argmax(rms))
    f, p = _spectrum(a[:, k:k + 1], dt)
    return k + 1, _peak(f, p, f[1] if f.size > 1 else 0.0, f[-1])


def viv_response(time: np.ndarray, elevation: np.ndarray, displacement: np.ndarray,
                 bending_moment: np.ndarray, top_tension: np.ndarray, current, diameter: float,
                 bending_stiffness: float, speed: float, transient: float) -> VivResponse:
    """The metrics of the module docstring for samples at ``time`` (n_t,) [s] (evenly spaced)
    of a riser at ``elevation`` (n,) [m]: displacement (n_t, n, >= 2) [m], bending_moment
    (n_t, n, 2) [N m], top_tension (n_t,) [N]; ``current`` the in-line direction (an angle
    [deg] or a vector (2,)); D [m]; EI [N m^2]; the reference speed U [m/s] of f D / U; the
    transient [s] skipped."""
    t = np.asarray(time, float)
    win = statistics_window(t, transient)
    s = slice(win.start, None)
    n_s = t.size - win.start
    nones = dict.fromkeys(VivResponse.__dataclass_fields__)
    nones.update(samples=n_s, transient_s=win.transient_s)
    tension = np.asarray(top_tension, float)[s]
    if tension.size:
        nones.update(top_tension_mean_n=float(tension.mean()),
                     top_tension_std_n=float(tension.std()))
    if n_s < 16:
        return VivResponse(**nones)
    dt = float(np.mean(np.diff(t[s])))
    z = np.asarray(elevation, float)
    inl, crs = split_directions(np.asarray(displacement, float)[s, :, :2], current)
    k_inl, k_crs = split_directions(np.asarray(bending_moment, float)[s] / bending_stiffness,
                                    current)
    out = dict(nones)
    out["inline_mean_over_d"] = float(np.max(inl.mean(axis=0)) / diameter)
    out["crossflow_half_peak_to_peak_over_d"] = float(
        np.max(0.5 * (crs.max(axis=0) - crs.min(axis=0))) / diameter)
    out["inline_curvature_std_times_d"] = float(
        np.sqrt(np.mean(k_inl.std(axis=0) ** 2)) * diameter)
    out["crossflow_curvature_std_times_d"] = float(
        np.sqrt(np.mean(k_crs.std(axis=0) ** 2)) * diameter)
    out["inline_sigma_over_d_raw"] = float(inl[:, 1:-1].std(axis=0).mean() / diameter)
    out["crossflow_sigma_over_d_raw"] = float(crs[:, 1:-1].std(axis=0).mean() / diameter)
    out["crossflow_mode"], out["crossflow_mode_frequency_hz"] = _dominant_sine(crs, z, dt)
    out["inline_mode"], out["inline_mode_frequency_hz"] = _dominant_sine(inl, z, dt)
    scale = speed / diameter
    for name, kappa, disp, band in (("crossflow", k_crs, crs, CROSSFLOW_BAND),
                                    ("inline", k_inl, inl, INLINE_BAND)):
        f, p = _spectrum(kappa, dt)
        peak = _peak(f, p, band[0] * scale, band[1] * scale) if speed > 0 else None
        out[f"{name}_frequency_hz"] = peak
        if peak is None:
            continue
        out[f"{name}_strouhal"] = peak / scale
        lo, hi = BAND_PASS[0] * peak, BAND_PASS[1] * peak
        filtered = band_pass(disp[:, 1:-1], dt, lo, hi)
        out[f"{name}_sigma_over_d"] = float(filtered.std(axis=0).mean() / diameter)
        if name == "crossflow":
            strain = band_pass(kappa, dt, lo, hi) * (0.5 * diameter)
            out["crossflow_fundamental_strain"] = float(
                np.sqrt(np.mean(strain ** 2, axis=0)).max())
        else:
            dyn = band_pass(disp, dt, lo, hi)
            out["inline_dynamic_amplitude_over_d"] = float(
                np.max(0.5 * (dyn.max(axis=0) - dyn.min(axis=0))) / diameter)
    return VivResponse(**out)


def viv_response_of_run(config, result) -> VivResponse:
    """:func:`viv_response` of a :class:`~riser_ros.model.runs.run.RunResult` of a config: the
    mean current's direction and largest speed, D_o, EI and ``analysis.transient``; the top
    tension is the wall tension at the top node."""
    cur = np.asarray(result.current, float)                   # (n_s, n, 2)
    mean = cur.mean(axis=(0, 1))
    speed = float(np.hypot(cur[..., 0], cur[..., 1]).max(initial=0.0))
    direction = mean if np.any(mean) else config.current.direction
    r = config.riser
    return viv_response(result.time, result.elevation, result.displacement,
                        result.bending_moment, result.tension[:, -1, 1], direction,
                        r.outer_diameter, r.bending_stiffness, speed,
                        config.analysis.transient)


__all__ = ["VivResponse", "viv_response", "viv_response_of_run", "band_pass",
           "sine_projection", "CROSSFLOW_BAND", "INLINE_BAND", "BAND_PASS"]
