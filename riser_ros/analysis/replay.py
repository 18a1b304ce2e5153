"""``riser replay``: feed a recording's inputs back through the solver and compare outputs.

The recorded config (the ``riser_ros`` metadata record) builds the Simulator; inputs are applied
at the simulated time they were applied in the run: for offline runs (``riser sim``) the log
time itself, for the node the simulated time of the last /clock logged before the input (each
tick logs /clock with the tick's ROS time, the same log time as its outputs). Every recorded
output sample is compared with the replayed state at its simulated time, and every recorded
fatigue update with a :class:`~riser_ros.model.fatigue.monitor.FatigueMonitor` fed the replayed
outputs of the recorded ticks (a recording without fatigue updates compares none), and every
recorded ``viv_state`` update with a :class:`~riser_ros.model.viv.monitor.VivMonitor` fed the
replayed displacements of the recorded ticks (none in a recording made before the topic).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model import Simulator
from ..model.config import config_from_yaml
from ..model.fatigue import FatigueMonitor
from ..model.viv import VivMonitor
from ..recording import read_config_text, read_recording, read_run_metadata
from ..recording import run_format as rf
from ..recording.cdr import decode_clock, decode_multiarray
from ..recording.inputs import INPUT_TOPICS, apply_input, decode_input

#: The longest stretch of simulated time replayed between two messages (or from 0 to the
#: first) [s]: a recording has an output every sample (or a /clock every tick), so a longer
#: jump is a damaged time stamp (or a recording started late in a long run).
MAX_ADVANCE_S = 600.0

#: Output topics compared, by their last name component, and the replayed quantity.
COMPARED = ("displacements", "bending_moments", "tension", "fatigue", "viv_state")


@dataclass
class ReplayReport:
    """max_abs_difference and max_relative_difference per topic [unit of the topic, -]
    (relative to the largest recorded magnitude of that topic), samples compared, inputs
    applied and rejected (with reasons)."""

    source: str
    samples_compared: int = 0
    inputs_applied: int = 0
    inputs_rejected: dict[str, int] = field(default_factory=dict)
    max_abs_difference: dict[str, float] = field(default_factory=dict)
    max_relative_difference: dict[str, float] = field(default_factory=dict)
    duration_s: float = 0.0

    def as_dict(self) -> dict:
        """Plain values, for JSON."""
        return dict(self.__dict__)


def _short(topic: str) -> str:
    return topic.rsplit("/", 1)[-1]


def _replayed(sim: Simulator, name: str) -> np.ndarray:
    if name == "displacements":
        return sim.displacements
    if name == "bending_moments":
        return sim.bending_moments
    return np.column_stack([sim.effective_tension, sim.wall_tension])


def replay(path, progress: bool = False) -> ReplayReport:
    """Replay a recording (``.mcap`` or run directory) and report the largest differences."""
    text = read_config_text(path)
    if text is None:
        raise ValueError(f"{path}: no riser_ros config in the recording; cannot replay")
    cfg = config_from_yaml(text, source=f"{path} (recorded config)")
    meta = read_run_metadata(path)
    source = meta.get(rf.KEY_SOURCE, rf.SOURCE_OFFLINE)
    epoch = int(meta.get(rf.KEY_SIM_EPOCH_NS, "0"))
    offline = source == rf.SOURCE_OFFLINE
    sim = Simulator(cfg)
    # the node and riser sim record fatigue updates only with fatigue.enabled
    monitor = (FatigueMonitor(cfg, sim.riser.n_nodes, start=sim.time) if cfg.fatigue.enabled
               else None)
    # and viv_state updates only with viv.monitor_enabled (older recordings: none at all)
    viv = (VivMonitor(cfg, sim.riser, start=sim.time) if cfg.viv.monitor_enabled
           else None)
    dt = sim.dt
    report = ReplayReport(source=source)
    peak: dict[str, float] = {}
    clock_at: dict[int, int] = {}   # log time [ns] -> simulated time [ns] of the node's ticks
    last_clock_ns = 0

    def advance_to(sim_ns: int) -> None:
        target = int(round(sim_ns * 1e-9 / dt))
        done = int(round(sim.time / dt))
        if (target - done) * dt > MAX_ADVANCE_S:
            raise ValueError(f"{path}: a message at simulated time {sim_ns * 1e-9:.6g} s, "
                             f"{(target - done) * dt:.6g} s after the previous one (more than "
                             f"{MAX_ADVANCE_S:g} s): a damaged time stamp, or a recording "
                             "that starts late in a run, is not replayed")
        if target > done:
            sim.step(target - done)

    for rec in read_recording(path, decoder="raw", allow_incomplete=True):  # cut-off: salvage
        name = _short(rec.topic)
        if name == "clock":
            last_clock_ns = decode_clock(rec.message)
            clock_at[rec.log_time_ns] = last_clock_ns
            continue
        if name in INPUT_TOPICS:
            at = rec.log_time_ns - epoch if offline else last_clock_ns
            advance_to(at)
            try:
                apply_input(sim, name, decode_input(name, rec.message))
                report.inputs_applied += 1
            except ValueError as exc:
                key = type(exc).__name__
                report.inputs_rejected[key] = report.inputs_rejected.get(key, 0) + 1
            continue
        if name not in COMPARED:
            continue
        at = rec.log_time_ns - epoch if offline else clock_at.get(rec.log_time_ns)
        if at is None:
            continue  # an output without its tick's clock: cannot be placed in time
        advance_to(at)
        recorded = decode_multiarray(rec.message).values
        if (monitor is None and name == "fatigue") or (viv is None and name == "viv_state"):
            continue
        if name == "tension" and monitor is not None:   # one per tick: what the node counted
            monitor.add(sim.wall_tension, sim.bending_moments)
        if name == "fatigue":
            mine = monitor.update(sim.time).as_array()
        elif name == "viv_state":
            mine = viv.update(sim.time, sim.current).as_array()
        else:
            mine = _replayed(sim, name)
        if name == "displacements" and viv is not None:  # one per tick: what the node watched
            viv.add(sim.time, mine)
        if recorded.shape != mine.shape:
            raise ValueError(f"{rec.topic}: recorded shape {recorded.shape} differs from the "
                             f"replayed {mine.shape}")
        diff = float(np.max(np.abs(recorded - mine)))
        report.max_abs_difference[name] = max(report.max_abs_difference.get(name, 0.0), diff)
        peak[name] = max(peak.get(name, 0.0), float(np.max(np.abs(recorded))))
        if name == "displacements":
            report.samples_compared += 1
    for name, d in report.max_abs_difference.items():
        report.max_relative_difference[name] = d / peak[name] if peak[name] > 0 else d
    report.duration_s = sim.time
    return report

