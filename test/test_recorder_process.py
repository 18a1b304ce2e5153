"""The recording in a child process (recording.writer: process) against the writer thread.

The same riser sim run recorded both ways must give the same messages (topic, log time,
publish time, CDR bytes, in order); a run killed with SIGKILL must still leave a complete
recording of what it handed over; a child that dies shows as an error and the run goes on; a
child that stops reading makes the run drop (and count) rather than wait.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from riser_ros.model import load_config
from riser_ros.model.runs.run import parse_event, run_simulation
from riser_ros.recording import is_complete, read_recording, recording_summary
from riser_ros.recording.recorder_process import RecorderProcess, open_run_recorder
from riser_ros.recording.run_recorder import RunRecorder
from riser_ros.recording.sim_recording import BLOCK, SimRecording

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
SMALL = ["solver.n_elements=20", "solver.dt=0.002"]


def _messages(path):
    return [(m.topic, m.log_time_ns, m.publish_time_ns, bytes(m.message))
            for m in read_recording(path)]


def _record_sim(tmp_path, writer: str, duration: float = 12.0) -> Path:
    cfg = load_config(CONFIG, SMALL + [f"recording.writer={writer}"])
    events = [parse_event("current", "0.8,30@2.01"), parse_event("flow", "0.0001@7")]
    rec = SimRecording(cfg, run_simulation_z(cfg), name=writer, directory=str(tmp_path))
    try:
        run_simulation(cfg, duration, events, on_sample=rec.on_sample, on_event=rec.on_event)
    finally:
        status = rec.close()
    assert status.error is None and status.dropped == 0
    return rec.recorder.path


def run_simulation_z(cfg) -> np.ndarray:
    from riser_ros.model import Riser
    return Riser(cfg).z


def test_process_and_thread_record_the_same_messages(tmp_path):
    """12 s at 50 Hz (601 samples: more than two blocks of 250), a current step and a flow
    step mid-run: the files hold the same message sequence, byte for byte."""
    a = _messages(_record_sim(tmp_path, "process"))
    b = _messages(_record_sim(tmp_path, "thread"))
    assert len(a) == len(b) > 3 * BLOCK
    assert a == b
    topics = {t for t, *_ in a}
    assert {"/displacements", "/fatigue", "/clock", "/current", "/flow_rate"} <= topics
    # the inputs sit in the run's order: the current step between the samples of 2.00 and
    # 2.02 s (the event applies at the step of 2.01 s)
    order = [(t, lt) for t, lt, *_ in a if t in ("/current", "/displacements")]
    k = [i for i, (t, lt) in enumerate(order) if t == "/current" and lt > 0][0]
    assert order[k - 1][1] < order[k][1] <= order[k + 1][1]


def test_open_run_recorder_follows_the_config(tmp_path):
    z = np.linspace(0.0, 10.0, 5)
    for writer, auto, cls in (("process", "thread", RecorderProcess),
                              ("thread", "process", RunRecorder),
                              ("auto", "process", RecorderProcess),
                              ("auto", "thread", RunRecorder)):
        cfg = load_config(CONFIG, [f"recording.writer={writer}"])
        rec = open_run_recorder(cfg, z, auto=auto, name=f"{writer}_{auto}",
                                directory=tmp_path)
        assert type(rec) is cls
        rec.write_elevations(0)
        status = rec.close()
        assert status.message_count == 1 and status.error is None
        assert is_complete(rec.path)


def test_unknown_writer_is_refused():
    with pytest.raises(ValueError, match="recording.writer"):
        load_config(CONFIG, ["recording.writer=disk"])


KILLED = textwrap.dedent("""
    import os, signal, sys, time
    import numpy as np
    sys.path.insert(0, {root!r})
    from riser_ros.model import load_config
    from riser_ros.recording.recorder_process import RecorderProcess
    cfg = load_config({cfg!r})
    z = np.linspace(0.0, 10.0, 11)
    rec = RecorderProcess(cfg, z, name="killed", directory={out!r})
    rec.write_elevations(0)
    d = np.zeros((11, 3)); m = np.zeros((11, 2)); t = np.ones(11)
    for k in range({n}):
        rec.write_outputs(k * 20_000_000, d, m, t, t, sim_time_ns=k * 20_000_000)
    while rec.pending:                # handed over to the child
        time.sleep(0.01)
    os.kill(os.getpid(), signal.SIGKILL)
""")


def test_a_killed_run_leaves_a_complete_recording(tmp_path):
    """SIGKILL of the run after 300 samples: the child reads the end of its input and
    finishes the file: complete, every message there (1 + 300 x 5)."""
    n = 300
    code = KILLED.format(root=str(ROOT), cfg=str(CONFIG), out=str(tmp_path), n=n)
    proc = subprocess.run([sys.executable, "-c", code], timeout=60)
    assert proc.returncode == -signal.SIGKILL
    path = tmp_path / "killed" / "killed_0.mcap"
    deadline = time.monotonic() + 20
    while not (tmp_path / "killed" / "metadata.yaml").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert is_complete(path)
    assert recording_summary(path).message_count == 1 + 5 * n
    meta = yaml.safe_load((tmp_path / "killed" / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["message_count"] == 1 + 5 * n


def _child_pid(rec: RecorderProcess) -> int:
    return rec._proc.pid    # noqa: SLF001 - the test plays the failing child


def test_a_dead_child_is_an_error_not_an_exception(tmp_path):
    cfg = load_config(CONFIG)
    z = np.linspace(0.0, 10.0, 11)
    rec = RecorderProcess(cfg, z, name="dead", directory=tmp_path)
    rec.write_elevations(0)
    time.sleep(0.5)
    os.kill(_child_pid(rec), signal.SIGKILL)
    deadline = time.monotonic() + 10
    d = np.zeros((11, 3))
    while rec.error is None and time.monotonic() < deadline:
        rec.write_outputs(0, d, d[:, :2], z, z)
        time.sleep(0.01)
    assert rec.error is not None and "exited" in str(rec.error)
    assert rec.write_outputs(0, d, d[:, :2], z, z) is False      # dropped, counted
    status = rec.close(timeout=10)
    assert status.error is not None and status.dropped >= 4 and not status.is_open


def test_a_stalled_child_makes_the_run_drop_not_wait(tmp_path):
    """The child stopped (SIGSTOP): the caller never blocks; beyond queue_size waiting calls
    the samples are dropped and counted in messages; once it goes on, everything offered
    before is in the file. (A caller that blocked would accept all 5000: the watchdog
    resumes the child after 30 s.)"""
    cfg = load_config(CONFIG)
    z = np.linspace(0.0, 10.0, 11)
    rec = RecorderProcess(cfg, z, name="stalled", directory=tmp_path, queue_size=50)
    d, m = np.zeros((11, 3)), np.zeros((11, 2))
    rec.write_elevations(0)
    time.sleep(0.5)
    pid = _child_pid(rec)
    os.kill(pid, signal.SIGSTOP)
    watchdog = threading.Timer(30.0, os.kill, (pid, signal.SIGCONT))
    watchdog.start()
    try:
        accepted = sum(rec.write_outputs(k, d, m, z, z) for k in range(5000))
    finally:
        watchdog.cancel()
        os.kill(pid, signal.SIGCONT)
    status = rec.close(timeout=30)
    assert accepted < 5000
    assert status.dropped == 4 * (5000 - accepted)
    assert status.error is None
    assert recording_summary(rec.path).message_count == 1 + 4 * accepted
