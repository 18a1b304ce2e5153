"""`riser repair`: a real `riser sim` recording cut at several byte offsets and repaired.

What a cut file holds is computed from the complete file with mcap's own reader (its chunk
indexes and the chunks' records): the messages of every chunk that ends before the cut, less
the tick the cut may have split (a run holds whole ticks only: test/tick_reference.py). The
repaired file must hold exactly those (and exactly what salvage recovers), read back by a plain
mcap reader through its summary and indexes; analyze and replay must give the same results on
the repaired file as on the cut one.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk
from mcap.data_stream import ReadDataStream

from riser_ros.analysis.dataset import load_dataset
from riser_ros.analysis.replay import replay
from riser_ros.cli import main
from riser_ros.recording import Salvage, is_complete, read_run_metadata
from riser_ros.recording.repair import default_output, repair_recording
from tick_reference import without_first_tick, without_last_tick

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
SIM = ["--set", "viv.enabled=false", "--set", "solver.n_elements=10", "--set", "solver.dt=0.004",
       "--set", "recording.chunk_size=4096", "--duration", "3", "--sample-rate", "25",
       "--current", "0.8,30@1", "--flow", "0.0001@2", "--quiet", "--record", "--json"]
#: Where the file is cut, as fractions of its data section [-] (None: the complete file).
CUTS = (0.02, 0.2, 0.35, 0.5, 0.65, 0.8, 0.95, 1.0, None)


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("runs")
    assert main(["sim", str(CONFIG), *SIM, "--name", "full", "--directory", str(d)]) == 0
    path = d / "full" / "full_0.mcap"
    assert is_complete(path)
    return path


def file_order(path: Path) -> list[tuple[str, int, int, int, bytes]]:
    """(topic, log time, publish time, sequence, data) of every message, in file order, by
    mcap's reader through the summary."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        return [(c.topic, m.log_time, m.publish_time, m.sequence, m.data)
                for _, c, m in reader.iter_messages(log_time_order=False)]


def expected_at(full: Path, cut: int) -> list[tuple[str, int, int, int, bytes]]:
    """The messages of the chunks of ``full`` that end at or before byte ``cut`` (see
    :func:`chunk_messages`), less the last tick when the file is cut before its end."""
    out = chunk_messages(full, cut)
    return out if cut >= full.stat().st_size else without_last_tick(out)


def chunk_messages(full: Path, cut: int) -> list[tuple[str, int, int, int, bytes]]:
    """The messages of the chunks of ``full`` that end at or before byte ``cut``, read with
    mcap's primitives at the indexed offsets (independently of the salvage code)."""
    out = []
    with open(full, "rb") as f:
        summary = make_reader(f).get_summary()
        topics = {cid: c.topic for cid, c in summary.channels.items()}
        for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            if index.chunk_start_offset + index.chunk_length > cut:
                break
            f.seek(index.chunk_start_offset + 1 + 8)
            chunk = Chunk.read(ReadDataStream(f))
            out += [(topics[r.channel_id], r.log_time, r.publish_time, r.sequence, r.data)
                    for r in breakup_chunk(chunk, validate_crc=True) if isinstance(r, Message)]
    return out


def test_repaired_files_hold_exactly_what_was_cut_off(recording: Path, tmp_path: Path):
    data = recording.read_bytes()
    with open(recording, "rb") as f:
        full = make_reader(f).get_summary()
    n_chunks = len(full.chunk_indexes)
    with open(recording, "rb") as f:
        data_end = make_reader(f).get_summary().chunk_indexes[-1]
    data_end = data_end.chunk_start_offset + data_end.chunk_length   # the last chunk's end
    assert n_chunks >= 20                          # the cuts fall in different chunks
    counts = []
    for fraction in CUTS:
        cut_at = len(data) if fraction is None else int(fraction * data_end)
        run = tmp_path / f"cut{len(counts)}"
        run.mkdir()
        cut = run / "cut_0.mcap"
        cut.write_bytes(data[:cut_at])
        expected = expected_at(recording, cut_at)
        salvage = Salvage(cut)
        salvaged = [(c.topic, m.log_time, m.publish_time, m.sequence, m.data)
                    for _, c, m in salvage.records()]
        assert salvaged == expected

        result = repair_recording(run)
        assert result.directory == run.with_name(run.name + "_repaired")
        repaired = result.directory / "cut_0.mcap"
        assert cut.read_bytes() == data[:cut_at]            # the original is untouched
        assert file_order(repaired) == expected              # count and payload bytes
        with open(repaired, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            stats = summary.statistics
            assert stats.message_count == len(expected)
            in_time = [(c.topic, m.log_time, m.data) for _, c, m in reader.iter_messages()]
            assert sorted(in_time) == sorted((t, lt, d) for t, lt, _, _, d in expected)
            per_topic = {}
            for topic, *_ in expected:
                per_topic[topic] = per_topic.get(topic, 0) + 1
            assert {summary.channels[c].topic: n
                    for c, n in stats.channel_message_counts.items()} == per_topic
            assert len(summary.chunk_indexes) == stats.chunk_count >= (1 if expected else 0)
            assert all(ci.message_index_offsets for ci in summary.chunk_indexes)
            # the records that ended before the cut, and a new rosbag2 record
            assert [m.name for m in summary.metadata_indexes] == [
                m.name for m in full.metadata_indexes
                if m.offset + m.length <= cut_at and m.name != "rosbag2"] + ["rosbag2"]
            assert [a.name for a in summary.attachment_indexes] == [
                a.name for a in full.attachment_indexes if a.offset + a.length <= cut_at]
            if expected:
                assert stats.message_start_time == min(e[1] for e in expected)
                assert stats.message_end_time == max(e[1] for e in expected)
        if fraction is None or fraction > 0.1:
            assert read_run_metadata(repaired) == read_run_metadata(recording)
        info = yaml.safe_load(result.metadata_path.read_text())["rosbag2_bagfile_information"]
        assert info["relative_file_paths"] == ["cut_0.mcap"]
        assert info["message_count"] == len(expected)
        listed = {t["topic_metadata"]["name"]: t["message_count"]
                  for t in info["topics_with_message_count"]}
        assert {t: n for t, n in listed.items() if n} == per_topic
        # every channel salvaged is kept, with or without messages, as the recorder does
        assert set(listed) == {c.topic for c in summary.channels.values()} \
            == {c.topic for c in salvage.channels.values()}
        line = result.summary_line()
        assert "\n" not in line and f"{len(expected)} messages" in line
        assert ("nothing lost" in line) == (fraction is None)
        counts.append(len(expected))
    # grows with the cut, strictly inside the data section (>= 20 chunks, cuts >= 15 % apart);
    # a cut at the data section's end holds as much as one in its last chunk when that chunk
    # holds the last tick alone (closed with the file), which a cut run drops as unsure
    assert counts == sorted(counts) and len(set(counts[:-2])) == len(counts) - 2
    assert counts[-1] == len(file_order(recording))           # the complete file: all of it


def test_analyze_and_replay_agree_on_cut_and_repaired(recording: Path, tmp_path: Path):
    data = recording.read_bytes()
    run = tmp_path / "cut"
    run.mkdir()
    (run / "cut_0.mcap").write_bytes(data[:int(0.7 * len(data))])
    repaired = repair_recording(run).directory
    a, b = load_dataset(run, progress=False), load_dataset(repaired, progress=False)
    assert not a.recovery.complete and b.recovery.complete
    assert a.counts == b.counts and a.t0_ns == b.t0_ns and a.config == b.config
    assert set(a.outputs) == set(b.outputs) and set(a.inputs) == set(b.inputs)
    for key in a.outputs:
        np.testing.assert_array_equal(a.outputs[key].time, b.outputs[key].time)
        np.testing.assert_array_equal(a.outputs[key].values, b.outputs[key].values)
    for key in a.inputs:
        np.testing.assert_array_equal(a.inputs[key].values, b.inputs[key].values)
    ra, rb = replay(run).as_dict(), replay(repaired).as_dict()
    assert ra == rb and ra["samples_compared"] > 0
    # the replay of what was recovered is exact, as for a complete run
    assert max(ra["max_relative_difference"].values()) <= 1e-9


def test_cli_repair_in_place_keeps_a_backup(recording: Path, tmp_path: Path):
    data = recording.read_bytes()
    run = tmp_path / "victim"
    run.mkdir()
    cut = run / "victim_0.mcap"
    cut.write_bytes(data[:int(0.5 * len(data))])
    cmd = [sys.executable, "-m", "riser_ros.cli", "repair", str(run), "--in-place", "--json"]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert (run / "victim_0.mcap.bak").read_bytes() == data[:int(0.5 * len(data))]
    assert is_complete(cut) and (run / "metadata.yaml").is_file()
    assert out["files"][0]["messages"] == len(expected_at(recording, int(0.5 * len(data))))
    assert not out["complete"]
    again = subprocess.run(cmd[:-1], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert again.returncode == 2 and "exists" in again.stderr    # the backup is not replaced
    assert len(again.stderr.strip().splitlines()) == 1
    # default output: a sibling run directory; a second run refuses to overwrite it
    first = subprocess.run(cmd[:5], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert first.returncode == 0 and len(first.stdout.strip().splitlines()) == 1
    assert "nothing lost" in first.stdout and default_output(run).is_dir()
    second = subprocess.run(cmd[:5], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert second.returncode == 2 and "exists" in second.stderr
    shutil.rmtree(default_output(run))


def test_split_run_killed_in_its_last_file(tmp_path: Path):
    """A run split into several files whose last file was cut off and whose metadata.yaml
    was never written: every file is repaired, the complete ones whole, and the new
    metadata.yaml lists them in order."""
    from riser_ros.recording import Recorder
    from riser_ros.recording.cdr import encode_multiarray
    rec = Recorder("split", directory=tmp_path, chunk_size=2048, max_file_size=20_000)
    rec.add_topic("/x", "std_msgs/msg/Float64MultiArray")
    for i in range(400):
        values = np.random.default_rng(i).random(40)     # incompressible [-]
        assert rec.write("/x", encode_multiarray(values), 10**9 + i * 10**7)
    assert rec.close().error is None
    run = tmp_path / "split"
    files = sorted(run.glob("split_*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))
    assert len(files) >= 3
    (run / "metadata.yaml").unlink()                       # killed: never written
    last = files[-1].read_bytes()
    with open(files[-1], "rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    cut_at = chunks[-1].chunk_start_offset + chunks[-1].chunk_length // 2
    expected = [m for f in files[:-1] for m in file_order(f)] + expected_at(files[-1], cut_at)
    files[-1].write_bytes(last[:cut_at])
    result = repair_recording(run)
    names = [f.name for f in files]
    info = yaml.safe_load(result.metadata_path.read_text())["rosbag2_bagfile_information"]
    assert info["relative_file_paths"] == names
    assert info["message_count"] == len(expected) == sum(f["message_count"]
                                                         for f in info["files"])
    assert [m for name in names for m in file_order(result.directory / name)] == expected
    assert [f.report.complete for f in result.files] == [True] * (len(files) - 1) + [False]
    # the reader takes the repaired run as one recording
    from riser_ros.recording import read_recording
    got = [(m.topic, m.log_time_ns, m.message) for m in read_recording(result.directory)]
    assert got == [(t, lt, d) for t, lt, _, _, d in expected]


def test_a_bit_flip_costs_one_chunk(recording: Path, tmp_path: Path):
    """One flipped bit inside a chunk of a finished file: the indexed read refuses the file
    with a one-line error naming `riser repair`; repair steps over that chunk (its CRC fails)
    and keeps every other one, less the ticks on either side that it may have split."""
    data = bytearray(recording.read_bytes())
    with open(recording, "rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    victim = chunks[len(chunks) // 2]
    data[victim.chunk_start_offset + victim.chunk_length - 40] ^= 0x04   # in its zstd data
    run = tmp_path / "flip"
    run.mkdir()
    (run / "flip_0.mcap").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="riser repair") as err:
        load_dataset(run, progress=False)
    assert "\n" not in str(err.value)
    everything = file_order(recording)
    n_before = len(chunk_messages(recording, victim.chunk_start_offset))
    n_victim = len(chunk_messages(recording, victim.chunk_start_offset
                                  + victim.chunk_length)) - n_before
    assert n_victim                                         # the victim held messages
    kept = (without_last_tick(everything[:n_before])
            + without_first_tick(everything[n_before + n_victim:]))
    result = repair_recording(run)
    assert file_order(result.directory / "flip_0.mcap") == kept
    (f,) = result.files
    assert f.report.chunks_skipped == 1 and f.report.bytes_skipped == victim.chunk_length
    assert "skipped 1 damaged chunk" in result.summary_line()
