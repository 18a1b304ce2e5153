"""riser_node recordings over real DDS: an independent decoder reads them back, replay
reproduces them, a SIGKILLed run is salvaged up to its last complete chunk, and a full disk
stops the recording (reported in /diagnostics) while the node keeps publishing."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Message as McapMessage
from mcap_ros2.decoder import DecoderFactory
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger

from test_node_harness import (REPO, STARTUP_TIMEOUT, Client, NodeProcess, diag_values,
                               new_domain, warm_up)
from tick_reference import complete_chunk_messages, without_last_tick

PARAMS = {"solver.n_elements": 40, "node.diagnostics_rate": 5.0}
#: The configured inputs of config/riser.yaml (0.5 m/s in x over the current band, no flow):
#: sent first, until the node has received each, they leave its state as it is.
WARM_CURRENT, WARM_FLOW = (0.5, 0.0), 0.0


def wait_for_file(runs: Path, timeout: float = STARTUP_TIMEOUT) -> Path:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        files = sorted(runs.glob("*/*.mcap"))
        if files:
            return files[0]
        time.sleep(0.05)
    raise AssertionError(f"no recording appeared in {runs}")


def current_msg(cx: float, cy: float) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.vector.x, msg.vector.y = cx, cy
    return msg


def drive(client: Client, inbox, diag, n_outputs: int) -> tuple[list, list]:
    """Once the node publishes and has received the configured inputs (so that the best-effort
    path is matched on both sides), publish three current steps and flow changes; return what
    was sent."""
    assert client.spin_until(lambda: len(inbox) >= 3, STARTUP_TIMEOUT)
    cur = client.publisher(Vector3Stamped, "current")
    flow = client.publisher(Float64, "flow_rate")
    warm_up(client, diag, {"current": (cur, current_msg(*WARM_CURRENT)),
                           "flow_rate": (flow, Float64(data=WARM_FLOW))})
    sent_c, sent_q = [], []
    for k, (cx, cy) in enumerate(((0.8, 0.0), (0.4, 0.3), (0.6, -0.2))):
        cur.publish(current_msg(cx, cy))
        sent_c.append((cx, cy))
        q = Float64(data=1e-4 * (k + 1))
        flow.publish(q)
        sent_q.append(q.data)
        start = len(inbox)
        assert client.spin_until(lambda: len(inbox) >= start + n_outputs, STARTUP_TIMEOUT)
    return sent_c, sent_q


def read_all(path: Path) -> dict[str, list]:
    """topic -> [(log_time, decoded)] with mcap's reader and mcap_ros2's decoder."""
    out: dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for _, channel, message, ros_msg in reader.iter_decoded_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append((message.log_time, ros_msg))
    return out


@pytest.fixture(scope="module")
def fast_run(tmp_path_factory):
    """A node at realtime_factor 0, recording, driven by three current and flow messages."""
    domain = new_domain()
    node = NodeProcess(domain, {**PARAMS, "node.realtime_factor": 0.0},
                       workdir=tmp_path_factory.mktemp("fast_run"))
    client = Client(domain)
    disp = client.subscribe(Float64MultiArray, "displacements")
    diag = client.subscribe(DiagnosticArray, "/diagnostics")
    try:
        sent = drive(client, disp, diag, 25)
        assert client.spin_until(lambda: len(diag) >= 1, STARTUP_TIMEOUT)
        received = [np.asarray(m.data) for _, m in disp.items]
    finally:
        client.close()
        assert node.stop(signal.SIGINT) == 0, node.log()
    return wait_for_file(node.runs), sent, received


def test_node_recording_reads_back_with_an_independent_decoder(fast_run):
    path, (sent_c, sent_q), received = fast_run
    msgs = read_all(path)
    for topic in ("/displacements", "/bending_moments", "/tension", "/riser_marker", "/clock",
                  "/node_elevations", "/current", "/flow_rate", "/diagnostics"):
        assert topic in msgs, topic
    n = len(msgs["/displacements"])
    assert len(msgs["/bending_moments"]) == len(msgs["/tension"]) == len(msgs["/clock"]) == n
    assert len(msgs["/node_elevations"]) == 1
    np.testing.assert_allclose(msgs["/node_elevations"][0][1].data,
                               np.linspace(0.0, 13.12, 41), rtol=0, atol=1e-12)
    # every input the node received, with its values, in order: the warm-up samples (as many
    # as it took for the node to hear one), then every one sent after them (none is lost once
    # the best-effort path has matched on both sides)
    got_c = [(m.vector.x, m.vector.y) for _, m in msgs["/current"]]
    got_q = [m.data for _, m in msgs["/flow_rate"]]
    k_c, k_q = len(got_c) - len(sent_c), len(got_q) - len(sent_q)
    assert k_c >= 1 and got_c == [WARM_CURRENT] * k_c + sent_c, got_c
    assert k_q >= 1 and got_q == [WARM_FLOW] * k_q + sent_q, got_q
    # what a subscriber received was recorded, value for value
    recorded = {np.asarray(m.data).tobytes() for _, m in msgs["/displacements"]}
    assert len(received) > 50
    assert all(r.tobytes() in recorded for r in received)
    # metadata.yaml agrees with the file
    import yaml
    info = yaml.safe_load((path.parent / "metadata.yaml").read_text())
    info = info["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in info["topics_with_message_count"]}
    assert counts["/displacements"] == n
    assert info["message_count"] == sum(len(v) for v in msgs.values())


def test_replay_of_a_realtime_factor_0_node_recording(fast_run):
    path, _, _ = fast_run
    res = subprocess.run([sys.executable, "-m", "riser_ros.cli", "replay", str(path), "--json"],
                         capture_output=True, text=True, cwd=REPO, timeout=120)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["source"] == "riser_node"
    msgs = read_all(path)
    assert out["inputs_applied"] == len(msgs["/current"]) + len(msgs["/flow_rate"])
    assert out["samples_compared"] > 50
    for topic in ("displacements", "bending_moments", "tension"):
        assert out["max_relative_difference"][topic] <= 1e-9, out


def test_sigkill_leaves_a_recording_analyze_recovers(tmp_path):
    """recording.writer: thread: a SIGKILL cuts the file; analyze recovers every message of
    its complete chunks but those of the tick the cut may have split (whole ticks only)."""
    domain = new_domain()
    node = NodeProcess(domain, {**PARAMS, "recording.chunk_size": 4096,
                                "recording.writer": "thread"}, workdir=tmp_path)
    client = Client(domain)
    disp = client.subscribe(Float64MultiArray, "displacements")
    try:
        assert client.spin_until(lambda: len(disp) >= 100, STARTUP_TIMEOUT)
    finally:
        client.close()
        node.stop(signal.SIGKILL)
    path = wait_for_file(node.runs)
    assert not (path.parent / "metadata.yaml").exists()  # it never finished
    expected = len(without_last_tick(complete_chunk_messages(path)))
    assert expected > 100
    out_dir = tmp_path / "analysis"
    res = subprocess.run([sys.executable, "-m", "riser_ros.cli", "analyze", str(path), "--out",
                          str(out_dir), "--json", "--quiet", "--no-plots"],
                         capture_output=True, text=True, cwd=REPO, timeout=120)
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    rec = summary["recovery"]
    assert rec["complete"] is False
    assert rec["messages_recovered"] == expected


#: Samples a SIGKILL may cost the node's recording (docs/interfaces.md): those of the last
#: NODE_MAX_UNSENT = 1 s at the default 50 Hz, and the one call the sender has in hand.
SIGKILL_LOSS = 50 + 1


def busy_loops(n: int) -> list[subprocess.Popen]:
    """``n`` processes spinning on a core each: the load under which the suite once lost a
    killed node's whole recording (its recording process had not read its input yet)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def recorder_child(pid: int) -> int:
    """The process id of the recording process that node ``pid`` started."""
    for task in Path(f"/proc/{pid}/task").iterdir():
        for child in (task / "children").read_text().split():
            cmd = Path(f"/proc/{child}/cmdline").read_bytes().split(b"\0")
            if b"riser_ros.recording.recorder_process" in cmd:
                return int(child)
    raise AssertionError(f"node {pid} has no recording process")


#: How long the recording process is held behind (stopped) before the node is killed [s]:
#: the lag of a loaded machine, made sure of.
LAG = 1.5


def test_sigkill_of_the_node_still_finishes_its_recording(tmp_path):
    """recording.writer: process (the node's default, auto): the recording's own process reads the end of
    its input when the node is killed and finishes the file: complete, metadata.yaml written,
    every sample a subscriber saw recorded but at most the last second's (what the node had
    not yet written into the recording process's input), with two busy loops taking both
    cores and the recording process held back for LAG s just before the kill (as a loaded
    machine does). It failed before: the recording process stopped reading its input as
    soon as a status report to the dead node failed, and finished the file without the
    samples still in the pipe (under load: all of them)."""
    load = busy_loops(2)
    child = None
    try:
        domain = new_domain()
        node = NodeProcess(domain, PARAMS, workdir=tmp_path)
        client = Client(domain)
        disp = client.subscribe(Float64MultiArray, "displacements")
        try:
            assert client.spin_until(lambda: len(disp) >= 100, 3 * STARTUP_TIMEOUT), node.log()
            child = recorder_child(node.proc.pid)
            os.kill(child, signal.SIGSTOP)
            client.spin_for(LAG)
            received = [np.asarray(m.data).tobytes() for _, m in disp.items]
        finally:
            client.close()
            node.stop(signal.SIGKILL)
            if child is not None:
                os.kill(child, signal.SIGCONT)
    finally:
        for proc in load:
            proc.kill()
            proc.wait()
    path = wait_for_file(node.runs)
    deadline = time.monotonic() + 20.0
    while not (path.parent / "metadata.yaml").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert (path.parent / "metadata.yaml").exists()
    msgs = read_all(path)                   # through the summary: the file is complete
    recorded = {np.asarray(m.data).tobytes() for _, m in msgs.get("/displacements", [])}
    assert sum(r in recorded for r in received) >= len(received) - SIGKILL_LOSS
    meta = yaml.safe_load((path.parent / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["message_count"] == sum(map(len, msgs.values()))


@pytest.mark.parametrize("gap_s", [0.001, 0.1])
def test_a_second_sigint_during_shutdown_leaves_a_complete_recording(tmp_path, gap_s):
    """Ctrl-C, then Ctrl-C again while the node finishes its recording (a terminal and make,
    or launch, each forward one): the file is still complete (footer, summary, metadata.yaml)
    and the node exits 0. (Issue 12 asks for the whole set of signal sequences; this is the
    one seen in `make run`.)"""
    domain = new_domain()
    node = NodeProcess(domain, PARAMS, workdir=tmp_path)
    client = Client(domain)
    disp = client.subscribe(Float64MultiArray, "displacements")
    try:
        assert client.spin_until(lambda: len(disp) >= 50, STARTUP_TIMEOUT)
    finally:
        client.close()
    node.proc.send_signal(signal.SIGINT)
    time.sleep(gap_s)
    assert node.stop(signal.SIGINT, timeout=20.0) == 0, node.log()
    path = wait_for_file(node.runs)
    assert (path.parent / "metadata.yaml").exists(), node.log()
    with path.open("rb") as fh:
        summary = make_reader(fh).get_summary()
    assert summary is not None and summary.statistics.message_count > 50


def test_full_disk_stops_the_recording_and_the_node_keeps_running(tiny_disk, tmp_path):
    domain = new_domain()
    node = NodeProcess(domain, {**PARAMS, "recording.directory": str(tiny_disk),
                                "recording.chunk_size": 4096, "node.realtime_factor": 4.0},
                       workdir=tmp_path)
    client = Client(domain)
    disp = client.subscribe(Float64MultiArray, "displacements")
    diag = client.subscribe(DiagnosticArray, "/diagnostics")
    try:
        def stopped() -> bool:
            if not len(diag):
                return False
            return diag_values(diag.last)["recording"].startswith("error: ")
        assert client.spin_until(stopped, 60.0), node.log()
        assert diag.last.status[0].level == DiagnosticStatus.ERROR
        assert "No space left" in diag_values(diag.last)["recording"]
        n = len(disp)
        assert client.spin_until(lambda: len(disp) >= n + 20, 10.0)  # still publishing
        assert all(np.all(np.isfinite(m.data)) for _, m in disp.items[-20:])
    finally:
        client.close()
        assert node.stop(signal.SIGTERM) == 0, node.log()


def test_realtime_factor_0_node_equals_riser_sim_for_the_same_inputs(fast_run, tmp_path):
    """The node at realtime_factor 0 and `riser sim` give the same outputs for the same inputs:
    the inputs the node applied (at the simulated time of its tick, from the recording) are
    given to `riser sim` as timed events, and the two recordings are compared sample by sample."""
    path, _, _ = fast_run
    msgs = read_all(path)
    clocks = sorted((t, m.clock.sec + 1e-9 * m.clock.nanosec) for t, m in msgs["/clock"])

    def applied_at(log_ns: int) -> float:
        before = [s for t, s in clocks if t <= log_ns]
        return before[-1] if before else 0.0
    args = []
    for t, m in msgs["/current"]:
        speed = math.hypot(m.vector.x, m.vector.y)
        direction = math.degrees(math.atan2(m.vector.y, m.vector.x))
        args += ["--current", f"{speed!r},{direction!r}@{applied_at(t)!r}"]
    for t, m in msgs["/flow_rate"]:
        args += ["--flow", f"{m.data!r}@{applied_at(t)!r}"]
    node_disp = {round(s * 1e9): np.asarray(d.data) for (t, d), (_, s)
                 in zip(msgs["/displacements"], clocks)}
    t_end = clocks[-1][1]
    res = subprocess.run([sys.executable, "-m", "riser_ros.cli", "sim", str(REPO / "config" /
                          "riser.yaml"), "--set", "solver.n_elements=40", "--duration",
                          repr(t_end), "--sample-rate", "50", "--name", "same", "--directory",
                          str(tmp_path), "--quiet", "--record", "--json", *args],
                         capture_output=True, text=True, cwd=REPO, timeout=300)
    assert res.returncode == 0, res.stderr
    sim_msgs = read_all(tmp_path / "same" / "same_0.mcap")
    compared = 0
    scale = max(np.abs(d).max() for d in node_disp.values())
    for t, d in sim_msgs["/displacements"]:
        mine = node_disp.get(t)  # offline log time = simulated time [ns]
        if mine is None:
            continue
        np.testing.assert_allclose(np.asarray(d.data), mine, rtol=0, atol=1e-9 * scale)
        compared += 1
    assert compared >= 0.9 * len(node_disp) and compared > 50


def test_the_single_threaded_executor_runs_and_stops_the_node(tmp_path):
    """node.executor: single_threaded (rclpy.executors.SingleThreadedExecutor; the default,
    events, runs every other node test): outputs and /diagnostics flow, the ~/reset service
    answers, SIGINT ends the spin (exit 0) and the recording is complete with every
    displacement a subscriber saw."""
    domain = new_domain()
    node = NodeProcess(domain, {**PARAMS, "node.executor": "single_threaded"},
                       workdir=tmp_path)
    client = Client(domain)
    disp = client.subscribe(Float64MultiArray, "displacements")
    diag = client.subscribe(DiagnosticArray, "/diagnostics")
    client.service(Trigger, "/riser_node/reset")
    try:
        assert client.spin_until(lambda: len(disp) >= 50 and len(diag) >= 1, STARTUP_TIMEOUT)
        assert client.call(Trigger, "/riser_node/reset", Trigger.Request()).success
        received = [np.asarray(m.data).tobytes() for _, m in disp.items]
    finally:
        client.close()
    assert node.stop(signal.SIGINT, timeout=20.0) == 0, node.log()
    path = wait_for_file(node.runs)
    assert (path.parent / "metadata.yaml").exists()
    recorded = {np.asarray(m.data).tobytes() for _, m in read_all(path)["/displacements"]}
    assert all(r in recorded for r in received)
