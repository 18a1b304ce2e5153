"""The recording of a ``riser sim`` run: run_simulation's sample and event hooks to a recorder.

The samples are already held by the run's :class:`~riser_ros.model.runs.run.RunResult`; they are
handed to the recorder in blocks of :data:`BLOCK` (and before every input event, and at the
end). With ``viv.monitor_enabled`` the live mode monitor
(:class:`~riser_ros.model.viv.monitor.VivMonitor`, cheap) runs here on every sample and its
updates go with their samples. With ``recording.writer: process`` the encoding and writing happen in the recorder's own
process; ``auto`` keeps them in a writer thread here (see
:mod:`.recorder_process`).
"""

from __future__ import annotations

import numpy as np

from ..model import InputEvent, RunResult, Simulator
from ..model.config import Config
from ..model.viv import VivMonitor
from .recorder_process import RecorderProcess, open_run_recorder
from .run_recorder import RunRecorder, run_name, stamp_ns
from .status import RecorderStatus

__all__ = ["SimRecording", "BLOCK"]

#: Samples handed over at once [-] (5 s of a 50 Hz run).
BLOCK = 250


class SimRecording:
    """Record a run_simulation run: pass :meth:`on_sample` and :meth:`on_event` to it, then
    :meth:`close` (also after an exception: what was sampled is recorded).

    cfg: the run's config; elevation: node elevations (n,) [m]; name/directory: as for the
    run recorder (default ``riser_sim_<date>_<time>`` in ``recording.directory``); fatigue
    (default ``fatigue.enabled``): count fatigue live in the recorder and record its updates
    (run_simulation's own ``live_fatigue`` can then stay off). recorder: a run recorder to
    write to instead of a new one (e.g. one over the live server, :mod:`riser_ros.live`);
    block: samples handed over at once [-] (1: each as it comes).
    """

    def __init__(self, cfg: Config, elevation: np.ndarray, name: str | None = None,
                 directory: str | None = None, fatigue: bool | None = None,
                 recorder: RunRecorder | RecorderProcess | None = None,
                 block: int = BLOCK) -> None:
        directory = directory or cfg.recording.directory
        self._cfg = cfg
        self._block = max(1, int(block))
        self.recorder: RunRecorder | RecorderProcess = recorder or open_run_recorder(
            cfg, elevation, auto="thread", name=name or run_name("riser_sim", directory),
            directory=directory)
        self.recorder.write_elevations(stamp_ns(0.0))
        if cfg.fatigue.enabled if fatigue is None else fatigue:
            self.recorder.count_fatigue(cfg, 0.0)
        self._result: RunResult | None = None
        self._first = 0          # first sample not handed over yet
        self._next = 0           # one past the last sample filled
        self._viv: VivMonitor | None = None
        self._viv_states: dict[int, np.ndarray] = {}   # sample index -> viv_state (2, 4)

    def _record_inputs(self, sim: Simulator, t_ns: int) -> None:
        rec = self.recorder
        if self._cfg.current.profile:
            rec.write_profile(t_ns, np.asarray(self._cfg.current.profile))
        else:
            speed = np.hypot(sim.current[:, 0], sim.current[:, 1])
            i = int(np.argmax(speed))
            rec.write_current(t_ns, *sim.current[i])
        rec.write_scalar("flow_rate", t_ns, sim.flow_rate)
        rec.write_scalar("top_tension", t_ns, sim.top_tension)

    def flush(self) -> None:
        """Hand the samples filled so far to the recorder."""
        res, i0, i1 = self._result, self._first, self._next
        if res is None or i1 <= i0:
            return
        t = res.time[i0:i1]
        viv = [self._viv_states.pop(i, None) for i in range(i0, i1)]
        self.recorder.write_output_block(
            [stamp_ns(v) for v in t], t, res.displacement[i0:i1], res.bending_moment[i0:i1],
            res.tension[i0:i1, :, 0], res.tension[i0:i1, :, 1],
            sim_time_ns=[int(round(v * 1e9)) for v in t],
            viv_state=viv if any(v is not None for v in viv) else None)
        self._first = i1

    def on_sample(self, sim: Simulator, result: RunResult, i: int) -> None:
        """run_simulation's sample hook: sample i of ``result`` is filled."""
        if self._result is None:
            self._result = result
            self._record_inputs(sim, stamp_ns(result.time[i]))
            if self._cfg.viv.monitor_enabled:
                self._viv = VivMonitor(self._cfg, sim.riser, start=float(result.time[i]))
        if self._viv is not None:
            state = self._viv.sample(float(result.time[i]), result.displacement[i],
                                     result.current[i])
            if state is not None:
                self._viv_states[i] = state.as_array()
        self._next = i + 1
        if self._next - self._first >= self._block:
            self.flush()

    def on_event(self, sim: Simulator, ev: InputEvent) -> None:
        """run_simulation's event hook: the input, logged at the simulated time it applies."""
        self.flush()           # the samples before it first: the file keeps the run's order
        t, rec = stamp_ns(sim.time), self.recorder
        if ev.kind == "current":
            rec.write_current(t, *ev.value)
        elif ev.kind == "vessel_offset":
            rec.write_vessel_offset(t, *ev.value)
        else:
            rec.write_scalar("flow_rate", t, ev.value[0])

    def close(self) -> RecorderStatus:
        """Hand over the last samples and finish the recording."""
        try:
            self.flush()
        finally:
            status = self.recorder.close()
        return status
