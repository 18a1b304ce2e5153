"""Long recordings: split files (recording.max_file_size / max_duration), atomic run names and
the writer's chunk-index memory.

The same 20 s `riser sim` run (20 elements, 50 Hz samples, a current step at 2 s and a flow
step at 4 s) is recorded whole, split by size and split by duration; the split recordings must
read as the whole one does.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import threading
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import ChunkIndex
from mcap.writer import CompressionType, IndexType, Writer
from numpy.testing import assert_array_equal

from riser_ros.analysis.dataset import load_dataset
from riser_ros.analysis.replay import replay
from riser_ros.analysis.report import analyze_recording
from riser_ros.cli import main
from riser_ros.model import Config, Riser
from riser_ros.recording import read_recording, recording_files, recording_summary
from riser_ros.recording import run_recorder
from riser_ros.recording.chunk_index import ChunkIndexStore, install_chunk_index_store
from riser_ros.recording.run_recorder import RunRecorder, run_name

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
DURATION = 20.0          # simulated [s]
SAMPLE_RATE = 50.0       # [Hz]
MAX_SIZE = 200_000       # [bytes]
MAX_DURATION = 1.5       # [s]
RUN = ["--set", "solver.n_elements=20", "--set", "solver.dt=0.002",
       "--set", "recording.chunk_size=16384", "--duration", str(DURATION),
       "--sample-rate", str(SAMPLE_RATE), "--current", "0.8,30@2", "--flow", "0.0001@4",
       "--record", "--quiet", "--json"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """{whole, size, duration}: (the `riser sim --json` summary, the run directory)."""
    d = tmp_path_factory.mktemp("split")
    out = {}
    for key, extra in (("whole", ()),
                       ("size", ("--set", f"recording.max_file_size={MAX_SIZE}")),
                       ("duration", ("--set", f"recording.max_duration={MAX_DURATION}"))):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(["sim", str(CONFIG), *RUN, "--name", key, "--directory", str(d),
                         *extra]) == 0
        out[key] = (json.loads(buf.getvalue()), d / key)
    return out


def _metadata(run_dir: Path) -> dict:
    return yaml.safe_load((run_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def _chunk_ends(path: Path) -> list[int]:
    """Ends of the chunks with their message indexes [bytes], in file order."""
    with open(path, "rb") as f:
        index = make_reader(f).get_summary().chunk_indexes
    return sorted(c.chunk_start_offset + c.chunk_length + c.message_index_length for c in index)


def test_an_unsplit_run_is_one_file_named_as_before(runs):
    summary, run_dir = runs["whole"]
    assert sorted(p.name for p in run_dir.glob("*.mcap")) == ["whole_0.mcap"]
    assert summary["recording"] == str(run_dir / "whole_0.mcap")
    assert _metadata(run_dir)["relative_file_paths"] == ["whole_0.mcap"]


def test_split_by_duration_gives_one_file_per_interval(runs):
    """Files start at log times 0, 1.5, 3.0, ... s (a file takes the samples of
    [start, start + 1.5 s)), so 20 s of samples (t = 0 ... 20 s) make floor(20 / 1.5) + 1 = 14
    files; each spans at most 1.5 s - one sample interval. Exact (log times are integer ns)."""
    summary, run_dir = runs["duration"]
    files = recording_files(run_dir)
    expected = math.floor(DURATION / MAX_DURATION) + 1
    assert len(files) == expected == 14
    assert summary["recording"] == str(run_dir)
    meta = _metadata(run_dir)
    assert meta["relative_file_paths"] == [f"duration_{k}.mcap" for k in range(expected)]
    step_ns = int(round(1e9 / SAMPLE_RATE))
    for k, item in enumerate(meta["files"]):
        assert item["starting_time"]["nanoseconds_since_epoch"] == int(k * MAX_DURATION * 1e9)
        assert item["duration"]["nanoseconds"] <= MAX_DURATION * 1e9 - step_ns


def test_split_by_size_gives_the_expected_number_of_files(runs):
    """Each file but the last is split at the first batch after its flushed chunks reach
    max_file_size L: at most two chunks end at or beyond L (the one that crossed it and the
    partial one in progress, flushed when the file is finished), the crossing one before
    L + one chunk. With H the bytes before the first chunk (header, run
    metadata, config attachment, schemas, channels; repeated in every file) and D the chunk +
    message index bytes of the whole run, the files hold D / (L - H) data sections: N is that
    rounded up, +-1 (chunk granularity, partial chunks at file ends)."""
    whole = runs["whole"][1] / "whole_0.mcap"
    with open(whole, "rb") as f:
        index = make_reader(f).get_summary().chunk_indexes
    head = index[0].chunk_start_offset
    data = sum(c.chunk_length + c.message_index_length for c in index)
    largest = max(c.chunk_length + c.message_index_length for c in index)
    estimate = data / (MAX_SIZE - head)
    files = recording_files(runs["size"][1])
    assert abs(len(files) - math.ceil(estimate)) <= 1, (len(files), estimate)
    assert len(files) >= 3
    for path in files[:-1]:
        ends = _chunk_ends(path)
        assert ends[-3] < MAX_SIZE <= ends[-1] and ends[-2] < MAX_SIZE + largest, ends[-3:]


@pytest.mark.parametrize("kind", ["size", "duration"])
def test_every_file_reads_alone_with_a_plain_mcap_reader(runs, kind):
    """Summary, statistics, chunk indexes, every channel with its schema, the riser_ros record
    and the config attachment in every file; metadata.yaml counts per file = the file's
    statistics, and they sum to the whole run's message count."""
    run_dir = runs[kind][1]
    with open(runs["whole"][1] / "whole_0.mcap", "rb") as f:
        whole = make_reader(f).get_summary()
    topics = {c.topic for c in whole.channels.values()}
    meta = _metadata(run_dir)
    counts = []
    for item, path in zip(meta["files"], recording_files(run_dir), strict=True):
        assert item["path"] == path.name
        with open(path, "rb") as f:
            reader = make_reader(f)
            s = reader.get_summary()
            assert s is not None and s.statistics is not None and s.chunk_indexes
            assert {c.topic for c in s.channels.values()} == topics
            assert all(c.schema_id in s.schemas for c in s.channels.values())
            assert {"riser_ros", "rosbag2"} <= {m.name for m in s.metadata_indexes}
            assert [a.name for a in s.attachment_indexes] == ["config.yaml"]
            n = sum(1 for _ in reader.iter_messages())
        assert n == s.statistics.message_count == item["message_count"]
        counts.append(n)
    assert sum(counts) == meta["message_count"] == whole.statistics.message_count
    per_topic = {t["topic_metadata"]["name"]: t["message_count"]
                 for t in meta["topics_with_message_count"]}
    assert per_topic == recording_summary(runs["whole"][1]).topic_counts
    samples = int(DURATION * SAMPLE_RATE) + 1
    for topic in ("/clock", "/displacements", "/bending_moments", "/tension", "/riser_marker"):
        assert per_topic[topic] == samples
    assert (per_topic["/node_elevations"], per_topic["/current"], per_topic["/flow_rate"]) \
        == (1, 2, 2)


@pytest.mark.parametrize("kind", ["size", "duration"])
def test_a_split_run_reads_as_the_whole_run(runs, kind):
    """Messages (order, times, payloads), the dataset arrays and the analysis summary of the
    split run equal those of the whole run exactly, given the directory or its metadata.yaml."""
    run_dir, whole = runs[kind][1], runs["whole"][1]
    reference = [(m.topic, m.log_time_ns, m.message) for m in read_recording(whole)]
    for source in (run_dir, run_dir / "metadata.yaml"):
        assert [(m.topic, m.log_time_ns, m.message)
                for m in read_recording(source)] == reference
    a = load_dataset(whole, progress=False)
    b = load_dataset(run_dir, progress=False)
    assert b.warnings == [] and b.recovery.complete and b.counts == a.counts
    for key, series in a.outputs.items():
        assert_array_equal(b.outputs[key].time, series.time)
        assert_array_equal(b.outputs[key].values, series.values)
    for key, series in a.inputs.items():
        assert_array_equal(b.inputs[key].values, series.values)
    _, sa = analyze_recording(whole, progress=False)
    _, sb = analyze_recording(run_dir, progress=False)
    sa.summary.pop("read_s")
    sb.summary.pop("read_s")
    assert sb.summary.pop("recording") == str(run_dir)
    assert sa.summary.pop("recording") == str(whole / "whole_0.mcap")
    assert json.dumps(sb.summary, sort_keys=True, default=str) == \
        json.dumps(sa.summary, sort_keys=True, default=str)


def test_replay_of_a_split_run_equals_the_whole_run(runs):
    """Replay difference between split and whole: 0 (same report, same sample count, 1001)."""
    reference = replay(runs["whole"][1]).as_dict()
    assert reference["samples_compared"] == 1001
    for kind in ("size", "duration"):
        assert replay(runs[kind][1]).as_dict() == reference


def test_a_single_part_reads_alone_and_says_so(runs):
    run_dir = runs["duration"][1]
    part = run_dir / "duration_3.mcap"
    assert recording_files(part) == [part]
    ds = load_dataset(part, progress=False)
    assert ds.outputs["displacements"].values.shape[0] == 75     # 1.5 s at 50 Hz
    assert any("split recording" in w for w in ds.warnings)


def test_without_metadata_yaml_the_parts_are_ordered_by_number(runs, tmp_path):
    """A killed split run has no metadata.yaml: the *_N.mcap files in numeric order (the
    lexical order would put _10 before _2)."""
    src = runs["duration"][1]
    copy = tmp_path / "duration"
    copy.mkdir()
    for p in src.glob("*.mcap"):
        (copy / p.name).write_bytes(p.read_bytes())
    assert [p.name for p in recording_files(copy)] == [f"duration_{k}.mcap" for k in range(14)]
    # the last file cut off mid-chunk (SIGKILL): the earlier files whole, the last salvaged
    last = copy / "duration_13.mcap"
    data = last.read_bytes()
    last.write_bytes(data[:len(data) // 2])
    ds = load_dataset(copy, progress=False)
    whole = runs["whole"][1] / "whole_0.mcap"
    full = load_dataset(whole, progress=False).outputs["displacements"]
    got = ds.outputs["displacements"]
    assert not ds.recovery.complete and "duration_13.mcap" in ds.recovery.stop_reason
    assert 13 * 75 <= got.values.shape[0] < full.values.shape[0]     # 13 files of 1.5 s
    assert_array_equal(got.values, full.values[:got.values.shape[0]])
    (copy / "other.mcap").write_bytes(b"")
    with pytest.raises(ValueError, match="not one split recording"):
        recording_files(copy)


def test_overwriting_a_split_run_removes_its_old_parts(runs, tmp_path):
    """record_arrays (overwrite) into a directory holding a longer split run of the same name:
    the old later parts and metadata.yaml go; the new run returns its only file."""
    src = runs["duration"][1]
    copy = tmp_path / "duration"
    copy.mkdir()
    for p in src.iterdir():
        (copy / p.name).write_bytes(p.read_bytes())
    cfg = Config()
    z = Riser(cfg).z
    n = z.size
    arrays = run_recorder.RunArrays(np.arange(3) * 0.02, np.zeros((3, n, 3)), z,
                                    np.zeros((3, n, 2)), np.ones((3, n, 2)))
    path = run_recorder.record_arrays(arrays, cfg, "duration", tmp_path)
    assert path == copy / "duration_0.mcap"
    assert sorted(p.name for p in copy.iterdir()) == ["duration_0.mcap", "metadata.yaml"]
    assert recording_summary(copy).topic_counts["/displacements"] == 3


def test_run_names_are_reserved_atomically(tmp_path, monkeypatch):
    """Names picked in the same second (the clock frozen here) by racing threads are distinct
    directories, and every thread records into its own."""
    monkeypatch.setattr(run_recorder.time, "strftime", lambda fmt: "20261215_120000")
    assert run_name("riser_node", tmp_path) != run_name("riser_node", tmp_path)
    cfg = Config()
    z = Riser(cfg).z
    barrier = threading.Barrier(6)
    names: list[str] = []
    errors: list[str] = []

    def start() -> None:
        barrier.wait()
        name = run_name("race", tmp_path)
        names.append(name)
        rec = RunRecorder(cfg, z, name=name, directory=tmp_path)
        rec.write_elevations(0)
        status = rec.close()
        if status.error or status.message_count != 1:
            errors.append(f"{name}: {status}")

    threads = [threading.Thread(target=start) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert sorted(names) == ["race_20261215_120000"] + [f"race_20261215_120000_{k}"
                                                        for k in range(2, 7)]
    for name in names:
        assert (tmp_path / name / f"{name}_0.mcap").is_file()


class _Discard:
    """A stream that counts and drops what is written (the file does not sit in memory)."""

    def __init__(self) -> None:
        self.n = 0

    def write(self, data: bytes) -> int:
        self.n += len(data)
        return len(data)

    def tell(self) -> int:
        return self.n


def _write(stream, store: bool, chunks: int) -> Writer:
    w = Writer(stream, chunk_size=4096, compression=CompressionType.ZSTD,
               index_types=IndexType.ALL, use_statistics=True, use_summary_offsets=True)
    if store:
        assert install_chunk_index_store(w)
    w.start(profile="ros2", library="test")
    sid = w.register_schema("std_msgs/msg/Float64", "ros2msg", b"float64 data")
    channels = [w.register_channel(f"/t{k}", "cdr", sid) for k in range(6)]
    rng = np.random.default_rng(1)
    payload = rng.bytes(700)
    for i in range(chunks * 6):
        w.add_message(channels[i % 6], i * 1000, payload, i * 1000, i)
    return w


def test_the_chunk_index_store_writes_the_same_file_in_less_memory():
    """The writer with the compact store writes byte for byte the file of the plain writer;
    its chunk indexes cost < 100 bytes per chunk (tracemalloc, six channels: measured 51)
    where the plain writer's list costs > 400 (measured 827)."""
    files = {}
    for store in (False, True):
        buf = io.BytesIO()
        _write(buf, store, 300).finish()
        files[store] = buf.getvalue()
    assert files[True] == files[False]
    per_chunk = {}
    for store in (False, True):
        tracemalloc.start()
        w = _write(_Discard(), store, 10)
        before = tracemalloc.get_traced_memory()[0]
        for i in range(6 * 2000):
            w.add_message(1 + i % 6, 10**9 + i, b"\x00" * 700, 10**9 + i, i)
        per_chunk[store] = (tracemalloc.get_traced_memory()[0] - before) / 2000
        tracemalloc.stop()
    assert per_chunk[True] < 100 < 400 < per_chunk[False], per_chunk


def test_the_chunk_index_store_gives_back_what_does_not_fit_its_arrays():
    """Records with numbers beyond the packed widths (a message index 70 kB past its chunk, a
    5 GB chunk, a span over 2^32 ns) come back unchanged, in order, between packed ones."""
    def index(start, offset, length, offsets, span=1000, size=100):
        return ChunkIndex(message_start_time=start, message_end_time=start + span,
                          chunk_start_offset=offset, chunk_length=length,
                          message_index_offsets=offsets, message_index_length=50,
                          compression="zstd", compressed_size=size, uncompressed_size=2 * size)
    records = [index(0, 10, 100, {1: 110, 2: 140}),
               index(5, 300, 100, {1: 400 + 70_000}),
               index(9, 10**6, 5 * 10**9, {3: 10**6 + 5 * 10**9}, size=5 * 10**9),
               index(2**40, 2**40, 100, {1: 2**40 + 100}, span=2**33),
               index(20, 500, 100, {2: 600, 1: 620})]
    store = ChunkIndexStore()
    assert len(store) == 0 and list(store) == []
    for r in records:
        store.append(r)
    assert len(store) == 5 and list(store) == records
