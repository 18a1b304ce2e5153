"""``riser sim --live``: serve an offline run as it is sampled, paced for a person to watch.

The run's samples and inputs go through :class:`~riser_ros.recording.sim_recording.SimRecording`
to a :class:`~riser_ros.recording.run_recorder.RunRecorder` whose sink is a
:class:`~.server.LiveServer` (:func:`~.server.open_live_run`), one sample at a time, after
:class:`~.pace.WallPace` has held the run to its real-time factor. The recording of the same
run (if any) is written by its own SimRecording from the same hooks, encoded by the same
code: the client sees the bytes of the file.
"""

from __future__ import annotations

import numpy as np

from ..model import InputEvent, RunResult, Simulator
from ..model.config import Config
from ..recording.run_recorder import SOURCE_OFFLINE
from ..recording.sim_recording import SimRecording
from ..recording.status import RecorderStatus
from .pace import WallPace
from .server import LiveServer, open_live_run

__all__ = ["LiveSim"]


class LiveSim:
    """run_simulation's sample and event hooks that serve the run live.

    cfg: the run's config (``live.host``, ``live.port``; fatigue counted as the recording
    counts it); elevation: node elevations (n,) [m]; realtime_factor [-]: simulated over wall
    time (0: unpaced); fatigue: as for SimRecording (default ``fatigue.enabled``).
    """

    def __init__(self, cfg: Config, elevation: np.ndarray, realtime_factor: float = 1.0,
                 fatigue: bool | None = None) -> None:
        self._pace = WallPace(realtime_factor)
        run = open_live_run(cfg, elevation, name="riser sim", source=SOURCE_OFFLINE)
        self.server: LiveServer = run.recorder
        try:
            self._served = SimRecording(cfg, elevation, fatigue=fatigue, recorder=run,
                                        block=1)
        except BaseException:
            run.close()
            raise

    @property
    def url(self) -> str:
        return self.server.url

    def on_sample(self, sim: Simulator, result: RunResult, i: int) -> None:
        """Wait until sample i is due on the wall clock, then serve it."""
        self._pace.wait(float(result.time[i]))
        self._served.on_sample(sim, result, i)

    def on_event(self, sim: Simulator, ev: InputEvent) -> None:
        """Serve an input when it applies."""
        self._pace.wait(sim.time)
        self._served.on_event(sim, ev)

    def close(self) -> RecorderStatus:
        """Serve what is left and stop the server."""
        return self._served.close()
