"""Issue 20, defect 4: a repaired or salvaged run holds whole ticks only.

MCAP chunks close by size, not by tick, so the chunk a file is cut in (a SIGKILL with the
writer thread, a full disk, a copy cut short) or a damaged chunk stepped over can take half a
tick with it: 86 of 135 repaired runs of the probe had unequal counts across the tick topics.
Salvage (and with it repair, analyze and replay) now drops the tick next to a cut or a damaged
chunk. Checked on the issue's deterministic reproduction, at many cut offsets and around a
flipped bit, against the messages mcap's own reader finds in the complete chunks
(test/tick_reference.py).
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import pytest
from mcap.reader import make_reader

from riser_ros.cli import main
from riser_ros.recording import Salvage
from riser_ros.recording.repair import repair_recording, repair_stream
from tick_reference import (EVERY_TICK, complete_chunk_messages, short, tick_counts, whole,
                            without_last_tick)

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
#: Cut offsets per file [-] (spread over the data, so they fall in every part of a tick).
N_CUTS = 48


@pytest.fixture(scope="module")
def run20(tmp_path_factory) -> Path:
    """The issue's recording: riser sim config/riser.yaml --duration 20 --name t."""
    d = tmp_path_factory.mktemp("runs")
    assert main(["sim", str(CONFIG), "--duration", "20", "--name", "t", "--directory", str(d),
                 "--quiet"]) == 0
    return d / "t"


def test_the_issues_reproduction_repairs_to_equal_tick_counts(run20, tmp_path):
    """truncate -s 300000 t_0.mcap; rm metadata.yaml; riser repair: clock and displacements
    had 209 messages, moments, tension and the marker 208."""
    run = tmp_path / "t"
    shutil.copytree(run20, run)
    with open(run / "t_0.mcap", "r+b") as f:
        f.truncate(300000)
    (run / "metadata.yaml").unlink()
    assert main(["repair", str(run)]) == 0
    repaired = tmp_path / "t_repaired" / "t_0.mcap"
    with open(repaired, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        counts = {short(summary.channels[c].topic): n
                  for c, n in summary.statistics.channel_message_counts.items()}
        msgs = [(c.topic, m.log_time) for _, c, m in reader.iter_messages(log_time_order=False)]
    assert len({counts[t] for t in EVERY_TICK}) == 1, counts
    # the first 300 kB hold 27 ticks of the default riser in VIV (209 of the riser without:
    # a moving riser's doubles compress less)
    assert counts["clock"] > 20
    assert whole(msgs)
    # what mcap's reader finds in the complete chunks of the cut file, less the cut tick
    expected = without_last_tick(complete_chunk_messages(run / "t_0.mcap"))
    assert tick_counts(msgs) == tick_counts(expected)


def test_salvage_at_many_cut_offsets_keeps_exactly_the_whole_ticks(run20):
    """At each cut: the salvaged messages are those of the complete chunks (mcap's reader),
    less the tick the cut may have split; equal counts over the tick topics, every tick
    whole, every input kept."""
    data = (run20 / "t_0.mcap").read_bytes()
    uneven = 0
    for k in range(1, N_CUTS + 1):
        cut = int(len(data) * k / (N_CUTS + 1))
        chunked = complete_chunk_messages(io.BytesIO(data[:cut]))
        expected = without_last_tick(chunked)
        uneven += len({n for t, n in tick_counts(chunked).items() if t in EVERY_TICK}) > 1
        salvage = Salvage(io.BytesIO(data[:cut]))
        got = [(c.topic, m.log_time, m.data) for _, c, m in salvage.records()]
        assert got == expected, f"cut at {cut}"
        counts = tick_counts(got)
        assert len({counts[t] for t in EVERY_TICK}) == 1, (cut, counts)
        assert whole(got)
        assert salvage.report.partial_tick_messages == len(chunked) - len(got)
    assert uneven >= N_CUTS // 4     # the cuts did split ticks (the defect's case)


def _flip_in_chunk(data: bytes, which: int) -> bytes:
    """``data`` with one bit flipped in the middle of its ``which``-th chunk's records."""
    with io.BytesIO(data) as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    c = chunks[which]
    at = c.chunk_start_offset + c.chunk_length // 2
    out = bytearray(data)
    out[at] ^= 0x10
    return bytes(out)


@pytest.mark.parametrize("which", [3, 10, -4])
def test_a_damaged_chunk_leaves_whole_ticks_on_both_sides(run20, tmp_path, which):
    """A flipped bit fails a chunk's CRC: repair steps over it and drops the ticks it may
    have split on either side; the repaired file has equal counts and whole ticks."""
    data = _flip_in_chunk((run20 / "t_0.mcap").read_bytes(), which)
    out = io.BytesIO()
    result = repair_stream(io.BytesIO(data), out)
    assert result.report.chunks_skipped == 1
    out.seek(0)
    reader = make_reader(out)
    msgs = [(c.topic, m.log_time) for _, c, m in reader.iter_messages(log_time_order=False)]
    counts = tick_counts(msgs)
    assert len({counts[t] for t in EVERY_TICK}) == 1, counts
    assert whole(msgs)
    assert result.report.partial_tick_messages <= 2 * (len(EVERY_TICK) + 1)


def test_a_complete_file_loses_nothing(run20, tmp_path):
    """Nothing is dropped from a finished file: repair keeps every message."""
    result = repair_recording(run20, out=tmp_path / "again")
    with open(run20 / "t_0.mcap", "rb") as f:
        total = make_reader(f).get_summary().statistics.message_count
    assert result.files[0].message_count == total
    assert result.files[0].report.partial_tick_messages == 0
