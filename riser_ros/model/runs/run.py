"""Offline runs: a Simulator driven by a schedule of input events, sampled like the node.

The node and ``riser sim`` produce the same samples for the same inputs: inputs change at
whole steps, outputs are sampled every ``round(1 / (sample_rate dt))`` steps.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from ..fatigue.monitor import FatigueMonitor, FatigueState
from ..solver.simulator import Simulator
from ..structure.outputs import fibre_stress
from ..structure.riser import Riser
from .response import response_modes, statistics_window, summarise_response
from .run_size import MAX_SAMPLE_BYTES, MAX_STEPS, check_run_size

if TYPE_CHECKING:
    from ..config import Config


@dataclass(frozen=True)
class InputEvent:
    """An input change at time ``t`` [s]: kind "current" (value the uniform current vector
    (c_x, c_y) [m/s]), "flow" (value (flow rate [m^3/s],)) or "vessel_offset" (value the mean
    top offset (x, y) [m]), reached over ``ramp`` [s] (vessel_offset: 0 takes
    ``top.ramp_time``)."""

    t: float
    kind: str
    value: tuple[float, ...]
    ramp: float = 0.0


def parse_event(kind: str, text: str) -> InputEvent:
    """``"0.8,30@10"`` -> current 0.8 m/s towards 30 deg from t = 10 s; ``"0.002@5"`` -> flow;
    ``"0.5,-0.2@20"`` -> vessel_offset (x, y) = (0.5, -0.2) m from t = 20 s."""
    body, _, at = text.partition("@")
    try:
        t = float(at) if at else 0.0
        vals = tuple(float(v) for v in body.split(","))
    except ValueError:
        raise ValueError(f"cannot parse {kind} {text!r}: expected VALUE[,DIR][@T]") from None
    if not all(math.isfinite(v) for v in vals + (t,)) or t < 0:
        raise ValueError(f"{kind} {text!r}: values must be finite and the time >= 0")
    if kind == "current":
        if len(vals) not in (1, 2):
            raise ValueError(f"current {text!r}: expected SPEED[,DIR]")
        th = math.radians(vals[1] if len(vals) == 2 else 0.0)
        vals = (vals[0] * math.cos(th), vals[0] * math.sin(th))
    elif kind == "vessel_offset":
        if len(vals) != 2:
            raise ValueError(f"vessel offset {text!r}: expected X,Y[@T]")
    elif len(vals) != 1:
        raise ValueError(f"flow {text!r}: expected one rate")
    return InputEvent(t, kind, vals)


@dataclass
class RunResult:
    """Samples of a run. time (n_s,) [s]; displacement (n_s, n_nodes, 3) [m]; bending_moment
    (n_s, n_nodes, 2) [N m]; tension (n_s, n_nodes, 2) effective and wall [N]; stress (n_s,
    n_nodes) [Pa]; current (n_s, n_nodes, 2) [m/s]; flow_rate (n_s,) [m^3/s]; wall_s [s]."""

    elevation: np.ndarray
    time: np.ndarray
    displacement: np.ndarray
    bending_moment: np.ndarray
    tension: np.ndarray
    stress: np.ndarray
    current: np.ndarray
    flow_rate: np.ndarray
    steps: int
    wall_s: float
    dt: float
    events: list[InputEvent] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    fatigue: dict[int, FatigueState] = field(default_factory=dict)
    #: simulated time [s] at which the steps switched from the numpy kernel to the compiled
    #: one (a background compile, see Simulator's kernel_compile), None if they did not
    kernel_switch_s: float | None = None


def apply_event(sim: Simulator, ev: InputEvent) -> None:
    """Apply one input event to the simulator [SI]."""
    if ev.kind == "current":
        sim.set_current(ev.value, ramp_time=ev.ramp)
    elif ev.kind == "flow":
        sim.set_flow_rate(ev.value[0], ramp_time=ev.ramp if ev.ramp else None)
    elif ev.kind == "vessel_offset":
        sim.set_top_offset(ev.value[0], ev.value[1], ramp_time=ev.ramp if ev.ramp else None)
    else:
        raise ValueError(f"unknown input event kind {ev.kind!r}")


def run_simulation(cfg: Config, duration: float, events: list[InputEvent] = (),
                   sample_rate: float = 50.0, progress: Callable | None = None,
                   on_sample: Callable | None = None, on_event: Callable | None = None,
                   live_fatigue: bool | None = None, max_steps: float = MAX_STEPS,
                   max_bytes: float = MAX_SAMPLE_BYTES, kernel_compile: str = "wait"
                   ) -> RunResult:
    """Run ``duration`` [s] from the static state, applying ``events`` at whole steps and
    sampling at ``sample_rate`` [Hz]. ``on_sample(sim, result, i)`` is called once sample i
    of ``result`` is filled, ``on_event(sim, event)`` after each event is applied.
    ``live_fatigue`` (default ``fatigue.enabled``) runs the node's streaming fatigue count into
    ``result.fatigue``, for a recording; a caller that counts the samples afterwards (riser
    analyze, sweeps) can leave it off and save its cost. A run of more than ``max_steps``
    steps or ``max_bytes`` of samples is refused before it starts (:mod:`.run_size`).
    ``kernel_compile``: the Simulator's (``"background"`` starts at once on a cold Numba
    cache)."""
    if not (math.isfinite(duration) and duration >= 0):
        raise ValueError(f"duration must be finite and >= 0, got {duration}")
    if not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ValueError(f"sample rate must be > 0, got {sample_rate}")
    check_run_size(cfg.solver.n_elements, cfg.solver.dt, duration, sample_rate, max_steps,
                   max_bytes)
    sim = Simulator(cfg, kernel_compile=kernel_compile)
    dt = sim.dt
    every = max(1, int(round(1.0 / (sample_rate * dt))))
    n_steps = int(math.floor(duration / dt + 1e-9))
    pending = sorted(events, key=lambda e: e.t)
    ev_steps = [int(round(e.t / dt)) for e in pending]
    n_s = n_steps // every + 1
    nn = sim.riser.n_nodes
    out = RunResult(sim.riser.z.copy(), np.zeros(n_s), np.zeros((n_s, nn, 3)),
                    np.zeros((n_s, nn, 2)), np.zeros((n_s, nn, 2)), np.zeros((n_s, nn)),
                    np.zeros((n_s, nn, 2)), np.zeros(n_s), n_steps, 0.0, dt, list(pending))
    live = cfg.fatigue.enabled if live_fatigue is None else live_fatigue
    monitor = FatigueMonitor(cfg, nn, start=sim.time) if live else None
    t0 = time.perf_counter()
    k = 0
    i_ev = 0

    def sample(i: int) -> None:
        out.time[i] = sim.time
        out.displacement[i] = sim.displacements
        out.bending_moment[i] = sim.bending_moments
        out.tension[i, :, 0] = sim.effective_tension
        out.tension[i, :, 1] = sim.wall_tension
        out.stress[i] = fibre_stress(sim.riser, out.tension[i, :, 1], out.bending_moment[i])
        out.current[i] = sim.current
        out.flow_rate[i] = sim.flow_rate
        if monitor is not None:
            state = monitor.sample(sim.time, out.tension[i, :, 1], out.bending_moment[i])
            if state is not None:
                out.fatigue[i] = state
        if on_sample is not None:
            on_sample(sim, out, i)

    step = 0
    while True:
        while i_ev < len(pending) and ev_steps[i_ev] <= step:
            apply_event(sim, pending[i_ev])
            if on_event is not None:
                on_event(sim, pending[i_ev])
            i_ev += 1
        if step % every == 0:
            sample(k)
            k += 1
            if progress is not None:
                progress(sim)
        if step >= n_steps:
            break
        nxt = min(n_steps, (step // every + 1) * every,
                  ev_steps[i_ev] if i_ev < len(pending) else n_steps)
        sim.step(nxt - step)
        step = nxt
    out.wall_s = time.perf_counter() - t0
    out.warnings = sim.viv_warnings
    out.kernel_switch_s = sim.kernel_switch_time
    if progress is not None:
        progress(sim, done=True)
    return out


def summarise(cfg: Config, result: RunResult) -> dict:
    """The ``riser sim --json`` summary [SI]: every key always present (``viv`` names the VIV
    model, its coefficient set and drag amplification, null without VIV; ``mean_top_tension_N``
    the wall top tension averaged over the analysed samples). In-line and cross-flow
    are relative to the local current averaged over the samples after the transient; the
    statistics (and the maxima of bending moment and stress) use the samples of
    :func:`~riser_ros.model.runs.response.statistics_window` (``analysis.transient``, at most half
    the run), as ``riser analyze`` does on the recording of the run; RMS, dominant frequency
    and mode are null when the rule leaves too few samples or nothing moves (``warnings``
    says which)."""
    duration = float(result.steps * result.dt)
    window = statistics_window(result.time, float(cfg.analysis.transient))
    keep = slice(window.start, None)
    sample_dt = float(np.median(np.diff(result.time))) if result.time.size > 1 else result.dt
    riser = Riser(cfg)
    # the modes at the run's mean top tension (a top spring raises it as the riser bows)
    top = float(result.tension[keep, -1, 1].mean()) if result.time.size else \
        cfg.riser.top_tension
    modes = response_modes(riser, top, float(result.flow_rate[keep].mean()))
    stats = summarise_response(result.displacement[keep, :, :2],
                               result.current[keep].mean(axis=0), modes, sample_dt,
                               cfg.riser.outer_diameter, 0.0, riser.props.transverse_mass)
    summary: dict = {
        "duration_s": duration, "steps": int(result.steps), "wall_s": float(result.wall_s),
        "realtime_factor": float(duration / max(result.wall_s, 1e-12)),
        "transient_s": window.transient_s, "samples": int(result.time.size),
        "samples_analysed": int(result.time.size - window.start),
        "kernel_switch_s": result.kernel_switch_s,
    }
    for key in ("max_displacement_m", "max_rms_a_over_d", "dominant_frequency_hz",
                "dominant_mode"):
        summary[key] = {d: getattr(stats[d], key) for d in ("inline", "crossflow")}
    m = np.hypot(result.bending_moment[keep, :, 0], result.bending_moment[keep, :, 1])
    summary["max_bending_moment_Nm"] = float(m.max())
    summary["max_stress_Pa"] = float(result.stress[keep].max())
    summary["mean_top_tension_N"] = top
    v = cfg.viv
    summary["viv"] = {"model": v.model if v.enabled else None,
                      "coefficients": (v.coefficients if v.enabled and
                                       v.model == "synchronisation" else None),
                      "drag_amplification": v.drag_amplification if v.enabled else None}
    summary["warnings"] = list(result.warnings) + list(window.warnings)
    return summary
