"""Recording under failure: truncated files, SIGKILL, a full queue, disk errors, signals.

Expected recoveries are computed from the complete file with mcap's own reader (chunk index
offsets and the chunks' records), never from the salvage code under test.
"""

from __future__ import annotations

import errno
import io
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk
from mcap.data_stream import ReadDataStream
import numpy as np

from riser_ros.recording import (IncompleteRecordingError, Recorder, Salvage, is_complete,
                                 read_recording, salvage_report)
from riser_ros.recording.cdr import decode_multiarray, encode_multiarray
from tick_reference import without_last_tick

REPO = Path(__file__).resolve().parents[1]
T0 = 1_000_000_000_000                  # [ns]
DT = 20_000_000                          # [ns] 50 Hz
TYPE = "std_msgs/msg/Float64MultiArray"


def sample(i: int, rows: int = 101, cols: int = 3) -> bytes:
    """CDR of a rows x cols Float64MultiArray holding i + 1e-3 k (k = 0, 1, ...)."""
    values = float(i) + 1e-3 * np.arange(rows * cols, dtype=float).reshape(rows, cols)
    return encode_multiarray(values, ("node", "component"))


def record(path_dir: Path, name: str, n: int, chunk_size: int) -> Path:
    rec = Recorder(name, directory=path_dir, chunk_size=chunk_size)
    rec.add_topic("/displacements", TYPE)
    rec.add_topic("/bending_moments", TYPE)
    for i in range(n):
        assert rec.write("/displacements", sample(i), T0 + i * DT)
        assert rec.write("/bending_moments", sample(-i, 101, 2), T0 + i * DT + 1)
    status = rec.close()
    assert status.error is None and status.dropped == 0
    return rec.path


def chunk_messages(f, index) -> list[Message]:
    """The Message records of one chunk, read with mcap's primitives at the indexed offset."""
    f.seek(index.chunk_start_offset + 1 + 8)
    chunk = Chunk.read(ReadDataStream(f))
    return [r for r in breakup_chunk(chunk, validate_crc=True) if isinstance(r, Message)]


# ------------------------------------------------------------------ truncation
@pytest.mark.parametrize("cut_from_end", [2, 5])
def test_salvage_keeps_exactly_the_complete_chunks(tmp_path: Path, cut_from_end: int):
    full = record(tmp_path, "full", 120, chunk_size=16384)
    with open(full, "rb") as f:
        summary = make_reader(f).get_summary()
        indexes = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        channels = {cid: c.topic for cid, c in summary.channels.items()}
        assert len(indexes) > cut_from_end + 2
        victim = indexes[-cut_from_end]
        cut = victim.chunk_start_offset + victim.chunk_length // 2   # middle of a chunk
        kept = [c for c in indexes if c.chunk_start_offset + c.chunk_length <= cut]
        expected = [(channels[m.channel_id], m.log_time) for c in kept
                    for m in chunk_messages(f, c)]
        chunked = len(expected)
        expected = without_last_tick(expected)   # the tick the cut may have split
    truncated = tmp_path / "truncated.mcap"
    truncated.write_bytes(full.read_bytes()[:cut])

    salvage = Salvage(truncated)
    got = list(salvage.messages())
    report = salvage.report
    assert [(m.topic, m.log_time_ns) for m in got] == expected
    assert not report.complete and report.stop_reason
    assert report.chunks_recovered == len(kept)
    assert report.messages_recovered == len(expected)
    assert report.partial_tick_messages == chunked - len(expected) > 0
    assert report.bytes_total == cut
    assert report.bytes_recovered <= cut
    assert report.bytes_recovered >= kept[-1].chunk_start_offset + kept[-1].chunk_length
    for m in got:   # the payloads are what was written
        i = (m.log_time_ns - T0) // DT
        assert m.message == (sample(i) if m.topic == "/displacements" else sample(-i, 101, 2))
    assert len(salvage.schemas) == 1 and len(salvage.channels) == 2
    assert {r.name for r in salvage.metadata} == {"riser_ros"}

    assert not is_complete(truncated) and is_complete(full)
    with pytest.raises(IncompleteRecordingError, match="incomplete"):
        next(read_recording(truncated))
    tolerant = list(read_recording(truncated, allow_incomplete=True, decoder="raw"))
    assert [(m.topic, m.log_time_ns) for m in tolerant] == expected

    whole = salvage_report(full)
    assert whole.complete and whole.stop_reason == ""
    assert whole.messages_recovered == 240 and whole.chunks_recovered == len(indexes)
    assert whole.topic_counts == {"/displacements": 120, "/bending_moments": 120}


def test_salvage_of_a_file_cut_inside_the_first_chunk(tmp_path: Path):
    full = record(tmp_path, "short", 10, chunk_size=1 << 20)     # a single chunk
    with open(full, "rb") as f:
        (only,) = make_reader(f).get_summary().chunk_indexes
    truncated = tmp_path / "cut.mcap"
    truncated.write_bytes(full.read_bytes()[:only.chunk_start_offset + 100])
    report = salvage_report(truncated)
    assert (report.complete, report.chunks_recovered, report.messages_recovered) == (False, 0, 0)
    assert salvage_report(io.BytesIO(full.read_bytes()[:5])).stop_reason   # not even a magic


# ------------------------------------------------------------------ real processes
SCRIPT = """
import itertools, sys, time
import numpy as np
from riser_ros.recording import Recorder
from riser_ros.recording.cdr import encode_multiarray
mode, directory = sys.argv[1], sys.argv[2]
rec = Recorder("victim", directory=directory, chunk_size=4096, queue_size=1_000_000)
rec.add_topic("/x", "std_msgs/msg/Float64MultiArray")
count = itertools.count() if mode == "kill" else range(500)
for i in count:
    rec.write("/x", encode_multiarray(np.full(64, float(i))), 1_000_000_000 + i * 1_000_000)
    if mode == "kill":
        time.sleep(0.0002)
# mode "exit": leave without close(); the writer thread finishes the file by itself
"""


def run_script(mode: str, directory: Path) -> subprocess.Popen:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    return subprocess.Popen([sys.executable, "-c", SCRIPT, mode, str(directory)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def test_sigkill_mid_run_is_salvageable(tmp_path: Path):
    proc = run_script("kill", tmp_path)
    path = tmp_path / "victim" / "victim_0.mcap"
    deadline = time.monotonic() + 60.0
    try:
        while not (path.exists() and path.stat().st_size > 64 * 1024):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "the recording did not grow"
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
    assert proc.returncode == -signal.SIGKILL
    assert not (tmp_path / "victim" / "metadata.yaml").exists()
    salvage = Salvage(path)
    got = list(salvage.messages())
    report = salvage.report
    assert not report.complete and report.chunks_recovered > 10
    values = [decode_multiarray(m.message).values for m in got]
    indices = [int(v[0]) for v in values]
    assert indices == list(range(len(got)))              # a gap-free prefix of what was sent
    for i, m, v in zip(indices, got, values):
        assert m.log_time_ns == 1_000_000_000 + i * 1_000_000
        assert v.tolist() == [float(i)] * 64


def test_main_thread_exit_without_close_finishes_the_file(tmp_path: Path):
    proc = run_script("exit", tmp_path)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err.decode()
    path = tmp_path / "victim" / "victim_0.mcap"
    assert is_complete(path)
    info = yaml.safe_load((tmp_path / "victim" / "metadata.yaml").read_text())
    assert info["rosbag2_bagfile_information"]["message_count"] == 500
    assert [int(decode_multiarray(m.message).values[0]) for m in read_recording(path)] == \
        list(range(500))


# ------------------------------------------------------------------ a writer that cannot keep up
class GatedSink(io.BytesIO):
    """A stream whose writes wait until ``gate`` is set: a writer thread stalled on the disk."""

    def __init__(self) -> None:
        super().__init__()
        self.gate = threading.Event()

    def write(self, data) -> int:
        assert self.gate.wait(60), "gate never opened"
        return super().write(data)


class SlowSink(io.BytesIO):
    """A stream that takes ``delay`` [s] per write."""

    def __init__(self, delay: float) -> None:
        super().__init__()
        self.delay = delay

    def write(self, data) -> int:
        time.sleep(self.delay)
        return super().write(data)


def test_full_queue_drops_and_counts_exactly():
    sink = GatedSink()
    rec = Recorder("gated", stream=sink, queue_size=5)
    rec.add_topic("/x", TYPE)
    accepted = [rec.write("/x", sample(i, 11, 2), T0 + i * DT) for i in range(50)]
    # the writer thread is stuck in its first write (the file header): it has taken nothing
    assert accepted == [True] * 5 + [False] * 45
    assert rec.dropped == 45 and rec.status.queued == 5
    sink.gate.set()
    status = rec.close()
    assert status.error is None and (status.message_count, status.dropped) == (5, 45)
    back = list(read_recording(io.BytesIO(sink.getvalue())))
    assert [m.log_time_ns for m in back] == [T0 + i * DT for i in range(5)]


def test_slow_sink_drop_count_plus_written_is_offered():
    sink = SlowSink(0.02)
    rec = Recorder("slow", stream=sink, queue_size=3, chunk_size=1)   # one chunk per message
    rec.add_topic("/x", TYPE)
    offered = 200
    accepted = [i for i in range(offered) if rec.write("/x", sample(i, 11, 2), T0 + i * DT)]
    status = rec.close()
    assert status.error is None and status.dropped > 0
    assert status.dropped + status.message_count == offered
    assert status.message_count == len(accepted)
    back = [m.log_time_ns for m in read_recording(io.BytesIO(sink.getvalue()), decoder="raw")]
    assert back == [T0 + i * DT for i in accepted]


# ------------------------------------------------------------------ disk errors
class FullDisk(io.BytesIO):
    """A stream that fails with ENOSPC once more than ``limit`` bytes would be stored."""

    def __init__(self, limit: int) -> None:
        super().__init__()
        self.limit = limit

    def write(self, data) -> int:
        if self.tell() + len(data) > self.limit:
            raise OSError(errno.ENOSPC, "No space left on device")
        return super().write(data)


def test_disk_full_stops_the_recording_without_raising():
    rec = Recorder("full", stream=FullDisk(4000), chunk_size=1024, queue_size=1000)
    rec.add_topic("/x", TYPE)
    offered = 40
    results = [rec.write("/x", sample(i), T0 + i * DT) for i in range(offered)]
    status = rec.close()
    assert isinstance(rec.error, OSError) and rec.error.errno == errno.ENOSPC
    assert status.error.startswith("OSError") and not status.is_open
    assert status.dropped + status.message_count == offered
    assert status.message_count < offered and sum(results) >= status.message_count
    assert rec.write("/x", sample(0), T0) is False            # closed: refused, no exception
    assert rec.close() == status                               # idempotent


def test_unwritable_directory_sets_error(tmp_path: Path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    rec = Recorder("run", directory=blocker / "sub")
    rec.add_topic("/x", TYPE)
    rec.write("/x", sample(0), T0)                              # must not raise
    status = rec.close()
    assert isinstance(rec.error, OSError)
    assert status.error and not status.is_open and status.message_count == 0
    assert status.dropped == 1 and rec.write("/x", sample(1), T0) is False


def test_existing_recording_is_not_overwritten(tmp_path: Path):
    first = record(tmp_path, "same", 3, 4096)
    before = first.read_bytes()
    rec = Recorder("same", directory=tmp_path)
    status = rec.close()
    assert isinstance(rec.error, FileExistsError) and status.error
    assert first.read_bytes() == before
    again = Recorder("same", directory=tmp_path, overwrite=True)
    assert again.close().error is None and is_complete(first)
    shutil.rmtree(tmp_path / "same")


# ------------------------------------------------------------------ signals
def test_close_from_a_signal_handler_while_writing(tmp_path: Path):
    rec = Recorder("sig", directory=tmp_path, chunk_size=8192)
    rec.add_topic("/x", TYPE)
    statuses = []

    def handler(signum, frame):
        statuses.append(rec.close(timeout=60))

    previous = signal.signal(signal.SIGALRM, handler)
    accepted = 0
    try:
        signal.setitimer(signal.ITIMER_REAL, 0.3)
        deadline = time.monotonic() + 60.0
        i = 0
        while not statuses and time.monotonic() < deadline:
            accepted += rec.write("/x", sample(i, 11, 2), T0 + i * DT)
            i += 1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert statuses, "the signal handler never ran"
    (status,) = statuses
    assert not status.is_open and status.error is None
    assert status.message_count == accepted > 0
    assert rec.write("/x", sample(0, 11, 2), T0) is False
    with open(rec.path, "rb") as f:
        assert make_reader(f).get_summary().statistics.message_count == accepted
