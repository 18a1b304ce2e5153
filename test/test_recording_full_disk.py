"""Issue 20, defect 3: a full disk, for real (a 256 KiB tmpfs), with either writer.

- The node keeps running, /diagnostics goes ERROR, and the file is finished to its last whole
  tick, or removed if it holds none; a later ``~/record true`` on the full disk (which crashed
  the node with the thread writer: AttributeError in the service) is answered and fails the
  same way, reported.
- ``riser sim`` exits 1 (it printed ``recording: <path>`` of a 0-byte file and exited 0).

The tmpfs is mounted as test_node_recording.py's full-disk test does (the tests run as root).
"""

from __future__ import annotations

import json
import signal
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from mcap.reader import make_reader
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool

from riser_ros.cli import main
from riser_ros.recording import is_complete
from test_node_harness import CONFIG, Client, NodeProcess, diag_values, new_domain
from tick_reference import EVERY_TICK, short, tick_counts, whole

WRITERS = ["thread", "process"]
SIM = ["--duration", "20", "--quiet", "--json", "--set", "recording.chunk_size=4096",
       "--set", "solver.n_elements=40"]


def fill(disk: Path) -> None:
    """Leave no byte free on ``disk``."""
    with open(disk / f"filler{len(list(disk.glob('filler*')))}", "wb", buffering=0) as f:
        try:
            while True:
                f.write(b"\0" * 4096)
        except OSError:
            pass


def messages(path: Path) -> list[tuple[str, int]]:
    with open(path, "rb") as f:
        return [(c.topic, m.log_time) for _, c, m in
                make_reader(f).iter_messages(log_time_order=False)]


def assert_whole_ticks(path: Path) -> None:
    """A complete file (summary, metadata.yaml) holding whole ticks only."""
    assert is_complete(path) and (path.parent / "metadata.yaml").is_file()
    msgs = messages(path)
    counts = tick_counts(msgs)
    assert counts["displacements"] > 5
    assert len({counts[t] for t in EVERY_TICK}) == 1, counts
    assert whole(msgs)


@pytest.mark.parametrize("writer", WRITERS)
def test_riser_sim_on_a_disk_that_fills_exits_1_with_its_whole_ticks(tiny_disk, capsys, writer):
    rc = main(["sim", str(CONFIG), *SIM, "--name", "r", "--directory", str(tiny_disk),
               "--set", f"recording.writer={writer}"])
    out, err = capsys.readouterr()
    assert rc == 1
    summary = json.loads(out)
    assert "No space left" in summary["recording_error"]
    line = err.strip().splitlines()[-1]
    assert line.startswith("riser sim: error: the recording failed") and "whole tick" in line
    path = Path(summary["recording"])
    assert path == tiny_disk / "r" / "r_0.mcap"
    assert_whole_ticks(path)


@pytest.mark.parametrize("writer", WRITERS)
def test_riser_sim_on_a_full_disk_leaves_no_empty_file(tiny_disk, capsys, writer):
    fill(tiny_disk)
    rc = main(["sim", str(CONFIG), *SIM, "--duration", "1", "--name", "r",
               "--directory", str(tiny_disk), "--set", f"recording.writer={writer}"])
    out, err = capsys.readouterr()
    assert rc == 1
    assert json.loads(out)["recording"] is None
    assert "removed" in err.strip().splitlines()[-1]
    assert not (tiny_disk / "r").exists()        # neither a 0-byte file nor its directory


@pytest.mark.parametrize("writer", WRITERS)
def test_the_node_on_a_full_disk_keeps_running_and_answers_record(tiny_disk, tmp_path, writer):
    """The disk fills while the node records: ERROR, the file finished to its last whole
    tick. ``~/record true`` then (the disk still full) is answered at once, and the new
    recording fails the same way: reported, its empty file removed, the node still running."""
    domain = new_domain()
    node = NodeProcess(domain, {"solver.n_elements": 40, "node.diagnostics_rate": 5.0,
                                "recording.directory": str(tiny_disk),
                                "recording.chunk_size": 4096, "recording.writer": writer,
                                "node.realtime_factor": 4.0}, workdir=tmp_path)
    client = Client(domain)
    disp = client.subscribe(Float64MultiArray, "displacements")
    diag = client.subscribe(DiagnosticArray, "/diagnostics")
    client.service(SetBool, "/riser_node/record")
    try:
        def error_with(word: str):
            return lambda: (len(diag) and word in diag_values(diag.last)["recording"])
        assert client.spin_until(error_with("whole tick"), 60.0), node.log()
        assert diag.last.status[0].level == DiagnosticStatus.ERROR
        (first,) = sorted(tiny_disk.glob("*/*.mcap"))
        assert_whole_ticks(first)
        fill(tiny_disk)                  # finishing freed the broken chunk: full again
        res = client.call(SetBool, "/riser_node/record", SetBool.Request(data=True))
        assert res.success and res.message.startswith("starting"), res.message
        assert client.spin_until(error_with("removed"), 30.0), node.log()
        assert diag.last.status[0].level == DiagnosticStatus.ERROR
        assert sorted(tiny_disk.glob("*/*.mcap")) == [first]    # no empty file left
        n = len(disp)
        assert client.spin_until(lambda: len(disp) >= n + 20, 10.0)   # still publishing
        assert node.proc.poll() is None
    finally:
        client.close()
        assert node.stop(signal.SIGTERM, timeout=20.0) == 0, node.log()
