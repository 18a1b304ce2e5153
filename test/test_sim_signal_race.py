"""A signal while `riser sim` begins its recording (its run directory made, its file not yet):
the recording is begun whole, then finished, and the command ends 130. In a fresh clone's CI
run, test_start_signals found a run directory without a file: the signal had been blocked in
the main thread only, went to another thread (a BLAS one), and Python ran its handler inside
the section. Here the signal is raised at the worst moment on purpose: right after the run's
name (and directory) is reserved."""

from __future__ import annotations

import signal
from pathlib import Path

from riser_ros import cli
from riser_ros.recording import is_complete
from riser_ros.recording import sim_recording

CONFIG = Path(__file__).resolve().parent.parent / "config" / "riser.yaml"


def test_sigint_while_the_recording_begins_leaves_a_complete_file(tmp_path, monkeypatch):
    reserve = sim_recording.run_name

    def reserve_then_signal(prefix, directory=None):
        name = reserve(prefix, directory)
        # what Python does when the signal went to another thread: the handler runs in the
        # main thread at its next bytecode check, here (a raise_signal would be held by the
        # main thread's mask, which is not what happened)
        signal.getsignal(signal.SIGINT)(signal.SIGINT, None)
        return name

    monkeypatch.setattr(sim_recording, "run_name", reserve_then_signal)
    status = cli.main(["sim", str(CONFIG), "--duration", "5", "--directory", str(tmp_path),
                       "--set", "solver.n_elements=20", "--set", "viv.enabled=false",
                       "--set", "solver.dt=0.001", "--quiet"])
    assert status == 130
    runs = [p for p in tmp_path.iterdir() if p.is_dir()]
    assert len(runs) == 1
    files = sorted(runs[0].glob("*.mcap"))
    assert len(files) == 1 and is_complete(files[0])
    assert (runs[0] / "metadata.yaml").is_file()
