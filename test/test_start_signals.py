"""SIGINT and SIGTERM swept over the start-up of riser_node and riser sim, from 0.05 s after
the package's first line to past the first step: each must exit within 1 s of the signal
(issue 21's bound, measured from the kill to the process's end as seen by waitpid) with the
right status, quietly, and with a complete recording or none.

- Status: riser_node 128 + signal while it starts (it had not run), 0 once it spins (it ran
  and stopped cleanly; docs: riser_ros/ros/shutdown.py); riser sim 128 + signal at any moment
  (docs/interfaces.md: 130 on Ctrl-C, 143 on SIGTERM).
- Recording: every run directory left behind holds a complete file (its summary and chunk
  indexes, statistics equal to the messages a front-to-back read finds) and a metadata.yaml
  that counts them.
- A compile in progress must not hold the signal: every other start runs on a cold Numba
  cache (NUMBA_CACHE_DIR in a fresh directory), where the first start leaves a compile child
  running (its lock file names it; the later cold starts find it and start none) and steps
  with numpy meanwhile. The compile child is ended when the test ends.

The sweep: the time of the first step is measured first (riser_node: its first displacements
at a subscriber; riser sim: its first progress line, printed at sample 0, just before the
first step), then SWEEP_STEPS instants from 0.05 s to the first step, and last the moment
the process is seen to have stepped (as measured: a start slower than the calibration's
still reaches it), each with SIGINT and with SIGTERM, one process at a time.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from std_msgs.msg import Float64MultiArray

from riser_ros.model.solver.kernel_cache import end_compiles
from test_node_harness import CONFIG, STARTUP_TIMEOUT, Client, new_domain, ros_env
from test_node_signals import NOISE, console_script, start_up_handler_in_place, \
    streamed_message_count

#: The longest a process may take from the signal to its end [s] (issue 21).
EXIT_BOUND = 1.0
#: Instants of the sweep [-] (each with SIGINT and SIGTERM).
SWEEP_STEPS = 6
SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: riser sim runs long enough never to end by itself during the sweep [s] (simulated).
SIM_DURATION = 600


def _command(exe: str, work: Path) -> list[str]:
    if exe == "riser_node":
        return console_script("riser_node") + [
            "--ros-args", "--params-file", str(CONFIG), "-p", f"recording.directory:={work}"]
    return console_script("riser") + ["sim", str(CONFIG), "--duration", str(SIM_DURATION),
                                      "--directory", str(work)]


def _start(exe: str, work: Path, cache: Path | None) -> tuple[subprocess.Popen, int]:
    domain = new_domain()
    env = ros_env(domain)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    work.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen(_command(exe, work), env=env, cwd=work, stdout=subprocess.DEVNULL,
                            stderr=(work / "stderr.log").open("w"), text=True)
    return proc, domain


def _wait_running(exe: str, proc: subprocess.Popen, work: Path, domain: int) -> None:
    """Until ``proc`` has stepped: riser_node's first displacements at a subscriber, riser
    sim's first progress line (printed at sample 0, just before the first step)."""
    if exe == "riser_node":
        client = Client(domain)
        try:
            disp = client.subscribe(Float64MultiArray, "displacements")
            assert client.spin_until(lambda: len(disp) >= 1, STARTUP_TIMEOUT)
        finally:
            client.close()
        return
    t0 = time.monotonic()
    log = work / "stderr.log"
    while "riser sim [" not in log.read_text():
        assert proc.poll() is None and time.monotonic() - t0 < STARTUP_TIMEOUT, log.read_text()
        time.sleep(0.005)


def _first_step_time(exe: str, work: Path) -> float:
    """Seconds from the package's first line to the first step (warm cache) [s]."""
    proc, domain = _start(exe, work, None)
    try:
        assert start_up_handler_in_place(proc), (work / "stderr.log").read_text()
        t0 = time.monotonic()
        _wait_running(exe, proc, work, domain)
        return time.monotonic() - t0
    finally:
        proc.kill()
        proc.wait()


def _check_recordings(work: Path, log: str) -> int:
    """Every run directory under ``work`` is complete; the messages found [-]."""
    total = 0
    for run in sorted(p for p in work.iterdir() if p.is_dir()):
        files = sorted(run.glob("*.mcap"))
        assert files, f"{run} has a directory but no file\n{log}"
        assert (run / "metadata.yaml").exists(), f"{run}: no metadata.yaml\n{log}"
        streamed = 0
        for path in files:
            with path.open("rb") as fh:
                summary = make_reader(fh).get_summary()
            assert summary is not None and summary.chunk_indexes, f"{path} is not finished"
            n = streamed_message_count(path)
            assert summary.statistics.message_count == n, path
            streamed += n
        info = yaml.safe_load((run / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert info["message_count"] == streamed, run
        total += streamed
    return total


@pytest.mark.parametrize("exe", ["riser_node", "riser_sim"])
def test_a_signal_at_any_moment_of_the_start_ends_it_within_1_s(tmp_path, exe):
    first = _first_step_time(exe, tmp_path / "calibration")
    step = max(first - 0.05, 0.0) / (SWEEP_STEPS - 1)
    # the last instant: once it has stepped (a start slower than the calibration's would
    # otherwise take the sweep's end for one more instant of the start)
    instants = [0.05 + k * step for k in range(SWEEP_STEPS)] + [None]
    cache = tmp_path / "numba_cache"
    cache.mkdir()
    results = []
    try:
        for k, delay in enumerate(instants):
            for sig in SIGNALS:
                cold = (k + SIGNALS.index(sig)) % 2 == 1
                work = tmp_path / f"{k}_{signal.Signals(sig).name}"
                proc, domain = _start(exe, work, cache if cold else None)
                assert start_up_handler_in_place(proc), (work / "stderr.log").read_text()
                if delay is None:
                    _wait_running(exe, proc, work, domain)
                else:
                    time.sleep(delay)
                t_sig = time.monotonic()
                proc.send_signal(sig)
                try:
                    proc.wait(timeout=30.0)
                finally:
                    if proc.poll() is None:
                        proc.kill()
                        proc.wait()
                took = time.monotonic() - t_sig
                log = (work / "stderr.log").read_text()
                when = "once it stepped" if delay is None else f"at {delay:.2f} s"
                what = (f"{exe} {signal.Signals(sig).name} {when} "
                        f"({'cold' if cold else 'warm'} cache): status {proc.returncode}, "
                        f"{took:.2f} s\n{log}")
                results.append((delay, sig, cold, proc.returncode, took))
                assert took <= EXIT_BOUND, what
                assert not NOISE.search(log), what
                allowed = {128 + sig} | ({0} if exe == "riser_node" else set())
                assert proc.returncode in allowed, what
                _check_recordings(work, log)
    finally:
        end_compiles(cache)
    # the last instants found it running: a node that spins ends with 0; riser sim had begun
    # its recording
    last = [r for r in results if r[0] is None]
    if exe == "riser_node":
        assert [r[3] for r in last] == [0, 0], results
    else:
        for s in SIGNALS:
            assert list((tmp_path / f"{len(instants) - 1}_{signal.Signals(s).name}"
                         ).glob("*/*.mcap")), results
