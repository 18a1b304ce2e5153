"""riser_node and riser_scenario under every way a terminal, make or launch stops them.

- Running, then a second signal while they shut down (SIGINT + SIGINT after 1, 10 and 100 ms,
  SIGINT + SIGTERM, SIGTERM + SIGINT): exit status 0, no traceback, and the node's recording is
  complete every time: every file with its summary and chunk indexes, metadata.yaml with the
  message count an independent stream read finds. riser_scenario records nothing.
- Ctrl-C while Python still imports (50, 150, 300 ms into the package's start-up, through the
  declared console scripts and ``python -m``): quiet, status 130 (stopped before it ran), or 0
  if it was already running.
- ``make run`` (the demo) stopped as a terminal does, running and at its start: status 0, quiet.

The processes of a matrix start at once (one start-up cost), each on its own DDS domain.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from geometry_msgs.msg import Vector3Stamped
from mcap.reader import make_reader
from mcap.records import Message as McapMessage
from mcap.stream_reader import StreamReader
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from test_node_harness import (RELIABLE, REPO, STARTUP_TIMEOUT, Client, NodeProcess, new_domain,
                               ros_env)

#: riser_scenario publishes its inputs best effort (interface.INPUT_QOS).
BEST_EFFORT = QoSProfile(depth=50, reliability=ReliabilityPolicy.BEST_EFFORT)

#: (first signal, gap [s], second signal): a double Ctrl-C (terminal + make, or launch
#: forwarding one) at three gaps, and Ctrl-C with SIGTERM either way round (launch escalates).
SEQUENCES = [(signal.SIGINT, 0.001, signal.SIGINT), (signal.SIGINT, 0.010, signal.SIGINT),
             (signal.SIGINT, 0.100, signal.SIGINT), (signal.SIGINT, 0.010, signal.SIGTERM),
             (signal.SIGTERM, 0.010, signal.SIGINT)]
SEQ_IDS = [f"{signal.Signals(a).name}+{signal.Signals(b).name}@{g * 1e3:g}ms"
           for a, g, b in SEQUENCES]
NODE_PARAMS = {"solver.n_elements": 40, "node.diagnostics_rate": 5.0}
#: Longest wait for the first outputs of processes that all start together [s] (the harness's
#: STARTUP_TIMEOUT is for one; five share the machine's two cores).
GROUP_STARTUP_TIMEOUT = 3 * STARTUP_TIMEOUT
#: Longest a stopped process may take to finish [s] (a recording of a few seconds).
STOP_TIMEOUT = 30.0
#: What a clean stop never prints.
NOISE = re.compile(r"Traceback|KeyboardInterrupt|Exception ignored|ignored due to race")


class Running:
    """One executable per sequence, all started together, each on its own domain."""

    def __init__(self, root: Path, module: str, topic: str, msg_type, params: dict,
                 qos: QoSProfile = RELIABLE) -> None:
        self.cases = {}
        for seq_id in SEQ_IDS:
            domain = new_domain()
            work = root / seq_id
            work.mkdir()
            proc = NodeProcess(domain, params, workdir=work, module=module)
            client = Client(domain)
            self.cases[seq_id] = (proc, client, client.subscribe(msg_type, topic, qos))

    def stop(self, seq_id: str, first: int, gap: float, second: int) -> NodeProcess:
        """Once the process publishes, send ``first``, then ``second`` after ``gap`` [s];
        the exited process."""
        proc, client, inbox = self.cases[seq_id]
        try:
            assert client.spin_until(lambda: len(inbox) >= 3, GROUP_STARTUP_TIMEOUT), proc.log()
        finally:
            client.close()
        proc.proc.send_signal(first)
        time.sleep(gap)
        if proc.proc.poll() is None:
            proc.proc.send_signal(second)
        proc.proc.wait(timeout=STOP_TIMEOUT)
        return proc

    def close(self) -> None:
        for proc, client, _ in self.cases.values():
            proc._kill()
            if client.ctx.ok():
                client.close()


@pytest.fixture(scope="module")
def nodes(tmp_path_factory):
    running = Running(tmp_path_factory.mktemp("node_signals"), "riser_ros.ros.node",
                      "displacements", Float64MultiArray, NODE_PARAMS)
    yield running
    running.close()


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory):
    running = Running(tmp_path_factory.mktemp("scenario_signals"), "riser_ros.ros.scenario",
                      "current", Vector3Stamped, {}, BEST_EFFORT)
    yield running
    running.close()


def streamed_message_count(path: Path) -> int:
    """Messages in an MCAP file, read front to back without its summary [-]."""
    with path.open("rb") as fh:
        return sum(isinstance(r, McapMessage)
                   for r in StreamReader(fh, skip_magic=False).records)


@pytest.mark.parametrize("first, gap, second", SEQUENCES, ids=SEQ_IDS)
def test_node_stopped_twice_exits_0_with_a_complete_recording(nodes, first, gap, second):
    seq_id = SEQ_IDS[SEQUENCES.index((first, gap, second))]
    proc = nodes.stop(seq_id, first, gap, second)
    log = proc.log()
    assert proc.proc.returncode == 0, log
    assert not NOISE.search(log), log
    runs = sorted(proc.runs.iterdir())
    assert len(runs) == 1, runs
    files = sorted(runs[0].glob("*.mcap"))
    assert files, runs[0]
    streamed = 0
    for path in files:
        with path.open("rb") as fh:
            summary = make_reader(fh).get_summary()
        assert summary is not None, f"{path} has no summary"
        assert summary.chunk_indexes, f"{path} has no chunk index"
        n = streamed_message_count(path)
        # the summary's statistics count exactly the messages in the file
        assert summary.statistics.message_count == n, path
        streamed += n
    assert streamed > 3  # it ran: the 3 outputs seen on DDS were recorded, and more
    meta = yaml.safe_load((runs[0] / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    assert info["message_count"] == streamed
    assert sorted(Path(p).name for p in info["relative_file_paths"]) == [f.name for f in files]


@pytest.mark.parametrize("first, gap, second", SEQUENCES, ids=SEQ_IDS)
def test_scenario_stopped_twice_exits_0_quietly(scenarios, first, gap, second):
    seq_id = SEQ_IDS[SEQUENCES.index((first, gap, second))]
    proc = scenarios.stop(seq_id, first, gap, second)
    log = proc.log()
    assert proc.proc.returncode == 0, log
    assert not NOISE.search(log), log
    # riser_scenario writes nothing: its work directory holds its log alone
    assert [p.name for p in proc._log_path.parent.iterdir()] == [proc._log_path.name]


def console_script(name: str) -> list[str]:
    """The command pip's (and colcon's) wrapper of the console script ``name`` declared in
    setup.py amounts to: import the entry point's module, call its function."""
    setup = (REPO / "setup.py").read_text()
    module, func = re.search(rf'"{name} = ([\w.]+):(\w+)"', setup).groups()
    return [sys.executable, "-c",
            f"import sys\nfrom {module} import {func}\nsys.exit({func}())"]


#: When Ctrl-C comes [s], counted from the moment the package's start-up handler is in place.
EARLY_DELAYS = [0.05, 0.15, 0.3]
#: SIGTERM's bit in /proc/PID/status SigCgt: Python leaves SIGTERM alone at start-up, the
#: package's start-up handler (riser_ros.ros.startup) catches it.
SIGTERM_CAUGHT = 1 << (signal.SIGTERM - 1)


def start_up_handler_in_place(proc: subprocess.Popen, timeout: float = STOP_TIMEOUT) -> bool:
    """Wait until ``proc`` catches SIGTERM, i.e. its interpreter has started and run the
    package's first line; False if it ended first."""
    status = Path(f"/proc/{proc.pid}/status")
    t_end = time.monotonic() + timeout
    while proc.poll() is None and time.monotonic() < t_end:
        caught = re.search(r"^SigCgt:\s*([0-9a-f]+)", status.read_text(), re.M)
        if caught and int(caught.group(1), 16) & SIGTERM_CAUGHT:
            return True
        time.sleep(0.001)
    return False


@pytest.mark.parametrize("exe", ["riser_node", "riser_scenario", "riser_ros.ros.node",
                                 "riser_ros.ros.scenario"])
def test_ctrl_c_during_start_up_is_quiet(tmp_path, exe):
    """Ctrl-C 50, 150 and 300 ms into the package's start-up, while Python imports rclpy,
    NumPy, SciPy and the package (1 to 2 s here): through the console scripts (``ros2 run``,
    launch) and ``python -m`` (``make run``). The delays count from the package's first line,
    seen in /proc: before it, Python's own start-up (30 ms on an idle machine, 150 ms on a
    loaded one) is out of the package's reach, and a signal there gets Python's traceback."""
    env = ros_env(new_domain())
    cmd = console_script(exe) if "." not in exe else [sys.executable, "-m", exe]
    if exe.endswith("node"):
        cmd += ["--ros-args", "-p", f"recording.directory:={tmp_path}"]
    for delay in EARLY_DELAYS:
        proc = subprocess.Popen(cmd, env=env, cwd=tmp_path, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        assert start_up_handler_in_place(proc), proc.communicate()
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=STOP_TIMEOUT)
        assert not NOISE.search(err), f"{exe} at {delay * 1e3:g} ms:\n{err}"
        # 130: stopped before it ran; 0: it was already running (then stopped cleanly)
        assert proc.returncode in (130, 0), f"{exe} at {delay * 1e3:g} ms: {proc.returncode}"
        if delay == EARLY_DELAYS[0]:  # 50 ms into importing rclpy and NumPy, on any machine
            assert proc.returncode == 130
    # a node stopped while it was being built finishes the recording it had begun
    for run in tmp_path.glob("riser_node_*"):
        assert (run / "metadata.yaml").exists(), run


def test_ctrl_c_of_make_run_ends_quietly_with_status_0(tmp_path):
    """``make run`` (riser_ros.ros.demo) stopped as a terminal does: SIGINT to the whole
    process group (make, the demo, both children), the demo forwarding one more to each
    child. Once running: status 0, no traceback, the recording's path printed and the file
    complete. At its start (Python importing), and just as it has started the children (then
    in Python's own start-up): status 0 as well, and quiet.
    (A status other than 0 would make ``make`` print ``*** [run] Error N``.)"""
    env = ros_env(new_domain())
    cmd = [sys.executable, "-m", "riser_ros.ros.demo", str(REPO / "config" / "riser.yaml"),
           "--scenario", str(REPO / "config" / "scenario.yaml")]
    out_path = tmp_path / "demo.log"

    def start() -> subprocess.Popen:
        with out_path.open("w") as out:
            return subprocess.Popen(cmd, env=env, cwd=tmp_path, stdout=out,
                                    stderr=subprocess.STDOUT, start_new_session=True)

    demo = start()
    t_end = time.monotonic() + GROUP_STARTUP_TIMEOUT
    # running: the status line (from the node's /diagnostics, which name the recording) is up
    while "real-time factor" not in out_path.read_text() and time.monotonic() < t_end:
        assert demo.poll() is None, out_path.read_text()
        time.sleep(0.1)
    os.killpg(demo.pid, signal.SIGINT)
    assert demo.wait(timeout=STOP_TIMEOUT) == 0, out_path.read_text()
    log = out_path.read_text()
    assert not NOISE.search(log), log
    printed = re.search(r"^recording: (\S+\.mcap)$", log, re.M)
    assert printed, log
    run = (tmp_path / printed.group(1)).parent
    assert (run / "metadata.yaml").exists(), log
    with (tmp_path / printed.group(1)).open("rb") as fh:
        assert make_reader(fh).get_summary() is not None

    demo = start()
    assert start_up_handler_in_place(demo), out_path.read_text()
    time.sleep(EARLY_DELAYS[0])
    os.killpg(demo.pid, signal.SIGINT)
    assert demo.wait(timeout=STOP_TIMEOUT) == 0, out_path.read_text()
    assert not NOISE.search(out_path.read_text()), out_path.read_text()

    # the moment the demo has started both children: theirs is Python's own start-up
    demo = start()
    children = Path(f"/proc/{demo.pid}/task/{demo.pid}/children")
    t_end = time.monotonic() + GROUP_STARTUP_TIMEOUT
    while demo.poll() is None and time.monotonic() < t_end:
        if len(children.read_text().split()) == 2:
            break
        time.sleep(0.001)
    os.killpg(demo.pid, signal.SIGINT)
    assert demo.wait(timeout=STOP_TIMEOUT) == 0, out_path.read_text()
    assert not NOISE.search(out_path.read_text()), out_path.read_text()
