"""Response statistics of a run, in-line and cross-flow relative to the current (no ROS).

Given nodal displacement time series (n_t, n_nodes, 2) [m] in x and y, sampled every dt [s],
the current direction(s) and the riser's natural modes, :func:`summarise_response` returns,
for the ``inline`` and ``crossflow`` directions, after skipping a start-up transient:

- ``max_displacement_m``: the largest |displacement| over nodes and time [m] (the static
  offset included);
- ``max_rms_a_over_d``: the largest nodal RMS of the fluctuation about the mean over D_o [-];
- ``dominant_frequency_hz``: the peak of the Welch power spectrum of the fluctuation summed
  over the nodes, refined by a parabola through the three bins at the peak [Hz];
- ``dominant_mode``: the natural mode (1-based) with the largest mean modal strain energy
  1/2 m_k omega_k^2 <eta_k^2>, eta the modal coordinates of the fluctuation by weighted least
  squares on the mode shapes (weights: nodal tributary lengths times the mass per length).

RMS, frequency and mode are None when fewer than MIN_SAMPLES samples remain; frequency and
mode are None when the RMS is below STILL_RMS_OVER_D (no motion, only round-off).

Which samples count is one rule, :func:`statistics_window`, used by ``riser sim``
(:func:`riser_ros.model.runs.run.summarise`) and ``riser analyze`` alike, as is the choice of
modes, :func:`response_modes`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..loads.hydrodynamics import inline_directions
from ..structure.modes import Modes, compute_modes

#: The fewest samples a statistic is computed from after the transient [-].
MIN_SAMPLES = 16
#: Largest nodal RMS amplitude over D_o [-] below which a direction does not move: its
#: dominant frequency and mode are None. A riser at rest under a steady current keeps its
#: static offset (1.8 D_o on config/riser.yaml) to round-off: the RMS then measured is
#: 4e-14 D_o (`riser sim config/riser.yaml --duration 10`). Any response of engineering
#: interest is far larger: VIV reaches 0.1 to 1 D_o, and 1e-4 D_o is already 3 micrometres
#: on that laboratory riser. 1e-6 D_o sits over seven decades above the round-off and two
#: below the smallest response worth a frequency.
STILL_RMS_OVER_D = 1e-6
#: Natural modes the dominant mode is chosen among [-] (fewer on coarse meshes, so that the
#: projection on the interior nodes stays well posed).
N_MODES = 20


@dataclass(frozen=True)
class Window:
    """The samples statistics use: from index ``start`` on, after ``transient_s`` [s] (the
    transient applied), and the ``warnings`` (tuple of str) saying how the rule bent."""

    start: int
    transient_s: float
    warnings: tuple[str, ...] = ()


def statistics_window(time: np.ndarray, transient: float) -> Window:
    """The one rule for the samples statistics skip: the first ``transient`` [s] after the
    first sample of ``time`` (n_s,) [s], but never more than half the record (a short run
    keeps its second half; a warning says so). When fewer than MIN_SAMPLES samples remain,
    a warning says the RMS, dominant frequency and mode are None. Times within 1 ns of the
    window start count in it (recordings store nanoseconds)."""
    t = np.asarray(time, dtype=float)
    if not (math.isfinite(transient) and transient >= 0):
        raise ValueError(f"transient must be finite and >= 0 [s], got {transient!r}")
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"sample times of shape {t.shape}: expected (n_s >= 1,)")
    span = float(t[-1] - t[0])
    applied = float(transient)
    warnings: list[str] = []
    if applied > 0.5 * span + 1e-9:
        applied = 0.5 * span
        warnings.append(f"the record ({span:.6g} s) is shorter than twice the {transient:g} s "
                        f"transient: statistics skip only its first half ({applied:.6g} s)")
    start = int(np.searchsorted(t, t[0] + applied - 1e-9, side="left"))
    if t.size - start < MIN_SAMPLES:
        warnings.append(f"{t.size - start} samples after the {applied:.6g} s transient, fewer "
                        f"than {MIN_SAMPLES}: RMS, dominant frequency and mode are null")
    return Window(start, applied, tuple(warnings))


def response_modes(riser, top_tension: float | None = None, flow_rate: float = 0.0) -> Modes:
    """The modes the dominant mode is chosen among: the lowest N_MODES (at most (n_nodes - 2) //
    2) of ``riser`` (:class:`~riser_ros.model.structure.riser.Riser`) at a wall top tension [N]
    and flow rate [m^3/s], or at the configured ones if those are not admissible."""
    n_modes = max(1, min(N_MODES, (riser.n_nodes - 2) // 2))
    try:
        return compute_modes(riser, n_modes, top_tension, riser.props.flow_speed(flow_rate))
    except ValueError:
        return compute_modes(riser, n_modes)


@dataclass(frozen=True)
class DirectionSummary:
    """Statistics of one direction: max_displacement_m [m], max_rms_a_over_d [-] (None with
    fewer than MIN_SAMPLES samples) and the node where it is, max_rms_node [-] (0-based, None
    with it), dominant_frequency_hz [Hz] and dominant_mode [-] (1-based; both None with too
    few samples or an RMS below STILL_RMS_OVER_D)."""

    max_displacement_m: float
    max_rms_a_over_d: float | None
    dominant_frequency_hz: float | None
    dominant_mode: int | None
    max_rms_node: int | None = None

    def as_dict(self) -> dict:
        """The four statistics of ``riser sim --json`` as plain floats and ints (the node
        index, which the live mode monitor reports as an elevation, left out)."""
        out = asdict(self)
        del out["max_rms_node"]
        return out


def _directions(current, n_nodes: int) -> np.ndarray:
    """Unit in-line vectors (n_nodes, 2) from an angle [deg], a vector (2,) or a nodal
    current (n_nodes, 2) [m/s]."""
    c = np.asarray(current, dtype=float)
    if c.ndim == 0:
        th = math.radians(float(c))
        return np.tile([math.cos(th), math.sin(th)], (n_nodes, 1))
    if c.shape == (2,):
        if not np.all(np.isfinite(c)) or not np.any(c):
            raise ValueError(f"current vector {c.tolist()} must be finite and not zero")
        return np.tile(c / math.hypot(c[0], c[1]), (n_nodes, 1))
    if c.shape == (n_nodes, 2):
        if not np.all(np.isfinite(c)):
            raise ValueError("nodal current holds NaN or infinite values")
        return inline_directions(c)
    raise ValueError(f"current of shape {c.shape}: expected an angle, (2,) or ({n_nodes}, 2)")


def split_directions(displacements: np.ndarray, current) -> tuple[np.ndarray, np.ndarray]:
    """(in-line, cross-flow) displacement series, each (n_t, n_nodes) [m], from x-y series
    (n_t, n_nodes, 2) [m]; cross-flow is along (-e_y, e_x)."""
    d = np.asarray(displacements, dtype=float)
    if d.ndim != 3 or d.shape[2] != 2:
        raise ValueError(f"displacements of shape {d.shape}: expected (n_t, n_nodes, 2)")
    e = _directions(current, d.shape[1])
    inline = d[..., 0] * e[:, 0] + d[..., 1] * e[:, 1]
    cross = d[..., 1] * e[:, 0] - d[..., 0] * e[:, 1]
    return inline, cross


def welch_psd(x: np.ndarray, dt: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """Welch's one-sided power spectral density of ``x`` (n_t, ...) [unit] sampled every
    ``dt`` [s], as ``scipy.signal.welch(x, 1 / dt, "hann", nperseg, axis=0, detrend=False)``:
    periodic Hann segments of ``nperseg`` samples overlapping by ``nperseg // 2``, their
    periodograms averaged; frequency (nperseg // 2 + 1,) [Hz] and PSD (nperseg // 2 + 1, ...)
    [unit^2/Hz]. In numpy because it runs in the node's ticks (the live VIV monitor), and
    importing scipy.signal takes 0.9 s (its scipy.special parses docstrings), which a first
    monitor update inside a 20 ms tick cannot wait for."""
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    if not 1 <= nperseg <= n:
        raise ValueError(f"nperseg {nperseg} outside 1..{n}")
    step = nperseg - nperseg // 2
    window = 0.5 - 0.5 * np.cos(2.0 * math.pi * np.arange(nperseg) / nperseg)
    w = window.reshape((nperseg,) + (1,) * (x.ndim - 1))
    starts = range(0, n - nperseg + 1, step)
    power = sum(np.abs(np.fft.rfft(w * x[i:i + nperseg], axis=0)) ** 2 for i in starts)
    psd = power / (len(starts) * np.sum(window**2) / dt)
    psd[1:nperseg // 2 + (nperseg % 2)] *= 2.0     # one-sided: all but DC (and Nyquist)
    return np.fft.rfftfreq(nperseg, dt), psd


def dominant_frequency(signal: np.ndarray, dt: float) -> float:
    """Peak frequency [Hz] of the Welch spectrum (Hann, segments of half the series, half
    overlapping) of the fluctuation about the mean of ``signal`` (n_t,) or (n_t, n_nodes)
    [any unit], summed over nodes, refined by a parabola through the three bins at the peak
    (bin width 1 / (dt max(n_t // 2, 8)) [Hz]); 0 if the spectrum is flat."""
    x = np.asarray(signal, dtype=float)
    if x.shape[0] < 2:
        raise ValueError(f"{x.shape[0]} samples: too few for a spectrum")
    x = x - x.mean(axis=0)
    n = x.shape[0]
    freq, psd = welch_psd(x, dt, min(max(n // 2, 8), n))
    total = psd.reshape(psd.shape[0], -1).sum(axis=1)
    total[0] = 0.0
    if not np.any(total > 0):
        return 0.0
    k = int(np.argmax(total))
    if 0 < k < total.size - 1:
        a, b, c = total[k - 1], total[k], total[k + 1]
        den = a - 2.0 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
        return float(freq[k] + shift * (freq[1] - freq[0]))
    return float(freq[k])


def modal_energies(signal: np.ndarray, modes: Modes,
                   mass_per_length: float | np.ndarray = 1.0) -> np.ndarray:
    """Mean modal strain energy 1/2 m_k omega_k^2 <eta_k^2> (n_modes,) [J per unit of the
    mass scale] of the fluctuation of ``signal`` (n_t, n_nodes) [m], by weighted least squares
    on ``modes.shapes`` (n_modes, n_nodes); mass_per_length [kg/m] scalar or (n_nodes,)."""
    x = np.asarray(signal, dtype=float)
    x = x - x.mean(axis=0)
    phi = np.asarray(modes.shapes, dtype=float)
    z = np.asarray(modes.elevation, dtype=float)
    if phi.shape[1] != x.shape[1] or z.size != x.shape[1]:
        raise ValueError(f"modes of {phi.shape[1]} nodes for a response of {x.shape[1]} nodes")
    if phi.shape[0] > x.shape[1] - 2:
        raise ValueError(f"{phi.shape[0]} mode shapes cannot be told apart on "
                         f"{x.shape[1] - 2} interior nodes: use fewer modes")
    h = np.diff(z)
    w = np.zeros(z.size)
    w[:-1] += 0.5 * h
    w[1:] += 0.5 * h
    w = w * np.broadcast_to(np.asarray(mass_per_length, dtype=float), w.shape)
    gram = (phi * w) @ phi.T                        # (n_modes, n_modes) modal masses
    eta = np.linalg.solve(gram, (phi * w) @ x.T)    # (n_modes, n_t)
    omega = 2.0 * math.pi * np.asarray(modes.frequencies_hz, dtype=float)
    return 0.5 * np.diag(gram) * omega**2 * np.mean(eta**2, axis=1)


def summarise_direction(signal: np.ndarray, modes: Modes, dt: float, diameter: float,
                        mass_per_length: float | np.ndarray = 1.0) -> DirectionSummary:
    """The statistics of one direction's series (n_t >= 1, n_nodes) [m] (already past the
    transient), sampled every dt [s], for an outer diameter [m]; see the module docstring
    for when they are None."""
    x = np.asarray(signal, dtype=float)
    peak = float(np.abs(x).max())
    if x.shape[0] < MIN_SAMPLES:
        return DirectionSummary(peak, None, None, None)
    nodal = x.std(axis=0)
    node = int(np.argmax(nodal))
    rms = float(nodal[node] / diameter)
    if not rms >= STILL_RMS_OVER_D:
        return DirectionSummary(peak, rms, None, None, node)
    energy = modal_energies(x, modes, mass_per_length)
    return DirectionSummary(peak, rms, dominant_frequency(x, dt), int(np.argmax(energy)) + 1,
                            node)


def summarise_response(displacements: np.ndarray, current, modes: Modes, dt: float,
                       diameter: float, transient: float = 0.0,
                       mass_per_length: float | np.ndarray = 1.0
                       ) -> dict[str, DirectionSummary]:
    """``{"inline": ..., "crossflow": ...}`` :class:`DirectionSummary` of nodal displacement
    series (n_t, n_nodes, 2) [m] in x, y sampled every dt [s], skipping the first ``transient``
    [s]. ``current``: direction in degrees from x, a vector (2,) or the nodal current (n_nodes,
    2) [m/s] (in-line and cross-flow are relative to it, node by node); ``modes``:
    :func:`~riser_ros.model.structure.modes.compute_modes` of the riser; diameter D_o [m];
    mass_per_length [kg/m] weights the modal projection (uniform by default). The transient is
    skipped as given (see :func:`statistics_window` for the rule runs use); with fewer than
    MIN_SAMPLES samples left the RMS, frequency and mode are None, with none an error."""
    for name, v in (("dt", dt), ("diameter", diameter)):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and > 0, got {v!r}")
    if not (math.isfinite(transient) and transient >= 0):
        raise ValueError(f"transient must be finite and >= 0, got {transient!r}")
    d = np.asarray(displacements, dtype=float)
    skip = int(math.ceil(transient / dt - 1e-9))
    if d.ndim != 3 or d.shape[0] - skip < 1:
        raise ValueError(f"{d.shape[0] if d.ndim == 3 else 0} samples leave none after a "
                         f"{transient} s transient at dt = {dt} s")
    if not np.all(np.isfinite(d)):
        raise ValueError("displacements hold NaN or infinite values")
    inline, cross = split_directions(d[skip:], current)
    return {"inline": summarise_direction(inline, modes, dt, diameter, mass_per_length),
            "crossflow": summarise_direction(cross, modes, dt, diameter, mass_per_length)}
