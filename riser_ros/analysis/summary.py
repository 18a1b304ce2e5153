"""The replay analysis of a loaded recording: statistics, dominant response, transfer function.

:func:`analyse` turns a :class:`~.dataset.Dataset` into an :class:`Analysis`: the JSON summary
(``summary``) and the arrays the plots need. Statistics skip the configured start-up transient
(``analysis.transient`` of the recorded config) by the rule ``riser sim`` uses,
:func:`riser_ros.model.runs.response.statistics_window` (at most half the record; RMS, dominant
frequency and mode null when too few samples remain), so both report the same statistics for
the same run. Those statistics come from :func:`riser_ros.model.runs.response.summarise_response`
(one call site, :func:`dominant_response`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..model import Riser
from ..model.runs import (MIN_SAMPLES, dominant_frequency, response_modes, statistics_window,
                          summarise_response)
from .dataset import Dataset
from .envelopes import (Envelope, StressPeak, component_summary, displacement_components, envelope,
                        moment_components, stress_peak, worst_node)
from .fatigue import FatigueResult, fatigue_of
from .inputs import input_on, input_statistics, mean_current_direction
from .spectra import SampleGrid, Stretch, longest_stretch, on_grid, sample_grid, spectrogram
from .transfer import TransferFunction, transfer_function

__all__ = ["TRANSFER_INPUTS", "TRANSFER_RESPONSES", "Analysis", "analyse", "plot_band", "riser_for",
           "dominant_response", "json_ready"]

#: Inputs a transfer function can start from (the first that varies is chosen by default);
#: top_x, top_y: the top motion (the top node's displacement: vessel offset and motion).
#: top_wall_tension: the recorded wall tension at the top node (/tension), T_top(t) with
#: riser.tension_amplitude (the top_tension input is the applied mean).
TRANSFER_INPUTS = {"current_speed": "m/s", "flow_rate": "m^3/s", "top_tension": "N",
                   "top_x": "m", "top_y": "m", "top_wall_tension": "N"}
#: Displacement components a transfer function can end at (at the worst node by default).
TRANSFER_RESPONSES = ("inline", "crossflow", "x", "y")


@dataclass
class Analysis:
    """Everything :func:`analyse` computed. summary: the JSON summary. Arrays: elevation
    (n,) [m]; envelopes of displacement components [m] and of moments [N m] over the
    analysed window; stress peaks; worst node index; time (n_s,) [s] of all displacement
    samples with the worst node's components [m] over them and the inputs held onto them;
    spectrograms at the worst node; the transfer function; natural frequencies [Hz]; the
    fatigue (:func:`~.fatigue.fatigue_of`)."""

    summary: dict
    elevation: np.ndarray
    transient_s: float
    displacement_envelopes: dict[str, Envelope] = field(default_factory=dict)
    moment_envelopes: dict[str, Envelope] = field(default_factory=dict)
    stress: StressPeak | None = None
    worst: int | None = None
    time: np.ndarray | None = None
    history: dict[str, np.ndarray] = field(default_factory=dict)
    input_history: dict[str, tuple[np.ndarray, str]] = field(default_factory=dict)
    spectrograms: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = field(
        default_factory=dict)
    transfer: TransferFunction | None = None
    transfer_label: dict[str, str] = field(default_factory=dict)
    natural_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fatigue: FatigueResult | None = None


def riser_for(ds: Dataset) -> Riser:
    """A Riser from the recorded config, with the recorded number of nodes."""
    cfg = ds.config
    if ds.n_nodes >= 2 and ds.n_nodes != cfg.solver.n_elements + 1:
        cfg = cfg.replace(**{"solver.n_elements": ds.n_nodes - 1})
    return Riser(cfg)


def json_ready(value):
    """``value`` with numpy scalars/arrays as Python numbers/lists and NaN/inf as None."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def _window(time: np.ndarray, transient: float, warnings: list[str]) -> tuple[slice, float]:
    """The samples after the transient by statistics_window, its warnings added once."""
    w = statistics_window(time, transient)
    warnings.extend(m for m in w.warnings if m not in warnings)
    return slice(w.start, None), w.transient_s


def _gap_free(time: np.ndarray, keep: slice, warnings: list[str]) -> slice:
    """The longest stretch without a gap of the samples ``time[keep]`` [s] (the statistics,
    spectra and transfer function need one sample interval), a warning added if it is not all
    of them."""
    stretch: Stretch = longest_stretch(time[keep])
    if not stretch.gaps:
        return keep
    start = keep.start or 0
    out = slice(start + stretch.samples.start, start + stretch.samples.stop)
    warnings.append(
        f"{stretch.gaps} gap(s) in the samples (the longest {stretch.longest_gap_s:.3g} s at "
        f"t = {stretch.gap_at:.6g} s: the node was paused or a tick overran): analysed the "
        f"longest stretch without one, t = {time[out.start]:.6g} .. {time[out.stop - 1]:.6g} s")
    return out


def dominant_response(xy: np.ndarray, direction: float, grid: SampleGrid, riser: Riser,
                      top_tension: float, flow_rate: float) -> tuple[dict, np.ndarray]:
    """``{"inline"|"crossflow": DirectionSummary dict}`` from
    :func:`riser_ros.model.runs.response.summarise_response` on the uniform-grid x-y
    displacements (n_s, n, 2) [m] relative to a current towards ``direction`` [deg from x],
    with :func:`~riser_ros.model.runs.response.response_modes` of ``riser`` at the mean top
    tension [N] and flow rate [m^3/s]; also the natural frequencies [Hz]."""
    modes = response_modes(riser, top_tension, flow_rate)
    stats = summarise_response(xy, direction, modes, grid.dt, riser.props.outer_diameter, 0.0,
                               riser.props.transverse_mass)
    return {k: v.as_dict() for k, v in stats.items()}, np.asarray(modes.frequencies_hz)


def _choose_input(ds: Dataset, t: np.ndarray, wanted: str | None) -> tuple[str | None, str]:
    if wanted is not None:
        if wanted not in TRANSFER_INPUTS:
            raise ValueError(f"transfer input {wanted!r} is not one of "
                             f"{', '.join(TRANSFER_INPUTS)}")
        return wanted, ""
    for name in TRANSFER_INPUTS:
        values, _ = input_on(ds, name, t)
        if np.ptp(values) > 0:
            return name, ""
    return None, "no input varies over the analysed window"


def _stress(ds: Dataset, riser: Riser, m_time: np.ndarray, moments: np.ndarray,
            z: np.ndarray, warnings: list[str]) -> StressPeak:
    ten = ds.output("tension")
    if ten is not None and ten.time.size:
        idx = np.clip(np.searchsorted(ten.time, m_time, side="right") - 1, 0, None)
        wall = ten.values[idx, :, 1]
    else:
        warnings.append("no tension recorded: stresses use the static wall tension")
        static = riser.wall_tension(riser.effective_tension())
        wall = np.broadcast_to(static, moments.shape[:2])
    return stress_peak(riser, moments, np.ascontiguousarray(wall), m_time, z)


def _outputs_section(ds: Dataset, a: Analysis, riser: Riser, transient: float,
                     direction: float, warnings: list[str]) -> None:
    s, z = a.summary, a.elevation
    mom = ds.output("bending_moments")
    if mom is None or mom.time.size == 0:
        return
    keep, _ = _window(mom.time, transient, warnings)
    t, values = mom.time[keep], mom.values[keep]
    comps = moment_components(values, direction)
    s["bending_moment"] = {k: component_summary(v, t, z, "Nm") for k, v in comps.items()}
    a.moment_envelopes = {k: envelope(v) for k, v in comps.items()}
    s["max_bending_moment_Nm"] = s["bending_moment"]["resultant"]["max_abs_Nm"]
    a.stress = _stress(ds, riser, t, values, z, warnings)
    s["stress"] = a.stress.as_dict()
    s["max_stress_Pa"] = a.stress.value
    a.fatigue = fatigue_of(ds, transient=transient)
    if a.fatigue is not None:
        s["fatigue"] = a.fatigue.as_dict()


def _transfer_section(ds: Dataset, a: Analysis, grid: SampleGrid, series: np.ndarray,
                      response: str, wanted: str | None) -> None:
    name, reason = _choose_input(ds, grid.time, wanted)
    node = a.worst
    if name is None:
        a.summary["transfer"] = {"input": None, "reason": reason}
        return
    x, source = input_on(ds, name, grid.time)
    tf = transfer_function(x, series, grid.fs)
    unit = TRANSFER_INPUTS[name]
    a.transfer = tf
    a.transfer_label = {"input": name, "input_unit": unit, "response": response,
                        "gain_unit": f"m/({unit})", "node": str(node),
                        "elevation_m": f"{a.elevation[node]:.4g}"}
    peak_hz = dominant_frequency(x, grid.dt)
    a.summary["transfer"] = {
        "input": name, "input_unit": unit, "input_source": source,
        "response": f"{response} displacement", "response_unit": "m", "node": node,
        "elevation_m": float(a.elevation[node]), "gain_unit": f"m/({unit})",
        "input_dominant_frequency_hz": peak_hz,
        **tf.as_dict(f_max=plot_band(a.summary, grid.fs))}


def plot_band(summary: dict, fs: float) -> float:
    """Upper frequency [Hz] of the spectral plots and curves: the larger of three times the
    dominant frequencies, 1.2 times the third natural frequency and 1 Hz, at most fs / 2."""
    nat = [float(f) for f in summary.get("natural_frequencies_hz", [])]
    dom = list((summary.get("dominant_frequency_hz") or {}).values())
    top = max([3.0 * f for f in dom if f] + [1.2 * nat[min(2, len(nat) - 1)]] * bool(nat)
              + [1.0])
    return float(min(fs / 2.0, top))


def analyse(ds: Dataset, *, transient: float | None = None, transfer_input: str | None = None,
            transfer_response: str = "inline") -> Analysis:
    """The analysis of ``ds``: statistics over the window after ``transient`` [s] (default:
    the recorded config's analysis.transient); the transfer function from ``transfer_input``
    (one of TRANSFER_INPUTS; default the first that varies) to the ``transfer_response``
    displacement component (TRANSFER_RESPONSES) at the worst node."""
    if transfer_response not in TRANSFER_RESPONSES:
        raise ValueError(f"transfer response {transfer_response!r} is not one of "
                         f"{', '.join(TRANSFER_RESPONSES)}")
    warnings = list(ds.warnings)
    cfg = ds.config
    skip = float(cfg.analysis.transient if transient is None else transient)
    if not (math.isfinite(skip) and skip >= 0):
        raise ValueError(f"transient must be finite and >= 0 [s], got {transient!r}")
    riser = riser_for(ds)
    z = ds.elevation
    series = [*ds.outputs.values(), *ds.inputs.values()]
    starts = [float(s.time[0]) for s in series if s.time.size]
    ends = [float(s.time[-1]) for s in series if s.time.size]
    s: dict = {"recording": ds.source, "recovery": ds.recovery.as_dict(),
               "inputs_rejected": dict(ds.inputs_rejected),
               "config_source": ds.config_source, "elevation_source": ds.elevation_source,
               "n_nodes": ds.n_nodes, "start_time_ns": ds.t0_ns,
               "time_span_s": {"start": min(starts, default=0.0), "end": max(ends, default=0.0),
                               "duration": max(ends, default=0.0) - min(starts, default=0.0)},
               "sample_counts": dict(sorted(ds.counts.items())), "read_s": ds.read_s,
               "elevation_m": z}
    a = Analysis(s, z, skip)
    disp = ds.output("displacements")
    if disp is None or disp.time.size < 2:
        warnings.append("no displacements recorded: no displacement statistics; input "
                        "statistics over the input messages' own times")
        t_all = np.unique(np.concatenate([x.time for x in ds.inputs.values()] or [[]]))
        direction = mean_current_direction(ds, t_all)
        s.update(current_direction_deg=direction, transient_s=skip,
                 inputs=input_statistics(ds, t_all))
        _outputs_section(ds, a, riser, skip, direction, warnings)
        s["warnings"] = warnings
        a.summary = json_ready(s)
        return a
    keep, applied = _window(disp.time, skip, warnings)
    a.transient_s = applied
    keep = _gap_free(disp.time, keep, warnings)
    t = disp.time[keep]
    direction = mean_current_direction(ds, t)
    # a window of one sample (a two-sample record) keeps the record's sample rate
    grid = sample_grid(t) if t.size > 1 else replace(sample_grid(disp.time), time=t,
                                                     resampled=False)
    comps = displacement_components(disp.values[keep], direction)
    s.update(transient_s=applied, analysis_window_s=[float(t[0]), float(t[-1])],
             samples_analysed=int(t.size), sample_rate_hz=grid.fs,
             resampled_to_uniform=grid.resampled, current_direction_deg=direction)
    s["displacement"] = {k: component_summary(v, t, z, "m") for k, v in comps.items()}
    a.displacement_envelopes = {k: envelope(v) for k, v in comps.items()}
    a.worst = worst_node(comps)
    s["worst_node"] = {"node": a.worst, "elevation_m": float(z[a.worst]),
                       "criterion": "largest RMS about the mean of the horizontal motion"}
    inputs = input_statistics(ds, t)
    s["inputs"] = inputs
    dom, a.natural_hz = dominant_response(on_grid(grid, t, disp.values[keep][..., :2]),
                                          direction, grid, riser,
                                          inputs["top_tension"]["mean"],
                                          inputs["flow_rate"]["mean"])
    s["natural_frequencies_hz"] = a.natural_hz
    for key in ("max_displacement_m", "max_rms_a_over_d", "dominant_frequency_hz",
                "dominant_mode"):
        s[key] = {d: dom[d][key] for d in dom}
    s["dominant_frequency_resolution_hz"] = grid.fs / max(grid.time.size // 2, 8)
    _outputs_section(ds, a, riser, applied, direction, warnings)
    # histories and spectrograms at the worst node over the whole record
    full = displacement_components(disp.values[:, a.worst:a.worst + 1], direction)
    a.time = disp.time
    a.history = {k: full[k][:, 0] for k in ("inline", "crossflow")}
    for name, unit in (("current_speed", "m/s"), ("flow_rate", "m^3/s"),
                       ("top_tension", "N"), ("top_x", "m"), ("top_y", "m")):
        values, source = input_on(ds, name, disp.time)
        if source == "recorded" and (not name.startswith("top_") or np.ptp(values) > 0):
            a.input_history[name.replace("_", " ")] = (values, unit)
    whole = longest_stretch(disp.time).samples       # a spectrogram does not span a gap
    t_whole = disp.time[whole]
    full_grid = sample_grid(t_whole)
    lowest = [f for f in (*a.natural_hz[:1], *s["dominant_frequency_hz"].values()) if f]
    for k, v in a.history.items():
        f, tw, psd = spectrogram(on_grid(full_grid, t_whole, v[whole]), full_grid.fs,
                                 resolution_hz=min(lowest) / 4 if lowest else None)
        a.spectrograms[k] = (f, tw + (t_whole[0] - disp.time[0]), psd)
    if t.size >= MIN_SAMPLES:
        response = on_grid(grid, t, comps[transfer_response][:, a.worst])
        _transfer_section(ds, a, grid, response, transfer_response, transfer_input)
    else:
        s["transfer"] = {"input": None, "reason": f"{t.size} samples after the transient, "
                                                  f"fewer than {MIN_SAMPLES}"}
    s["warnings"] = warnings
    a.summary = json_ready(s)
    return a
