"""``recording.compression``: none, lz4 and zstd chunks, each read back whole by mcap's own
reader with mcap_ros2's decoder (independent of this package), by this package's reader, and
by its salvage after a cut (which decompresses the chunks itself, bounded). The recorded
displacements are the arrays handed over, bit for bit; a cut file keeps exactly the
messages of its complete chunks, as mcap's stream reader counts them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from riser_ros.model import ConfigError, load_config
from riser_ros.recording import read_recording
from riser_ros.recording.run_recorder import RunArrays, record_arrays
from riser_ros.recording.salvage import salvage_report
from tick_reference import complete_chunk_messages, without_last_tick

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "riser.yaml"
#: the MCAP chunk record's compression field for each setting (MCAP spec: "" is none)
FIELD = {"none": "", "lz4": "lz4", "zstd": "zstd"}


def _run(n_s: int = 400, n: int = 21) -> RunArrays:
    rng = np.random.default_rng(21)   # noisy doubles: the chunks do not compress to nothing
    return RunArrays(time=np.arange(n_s) * 0.02,
                     displacement=rng.standard_normal((n_s, n, 3)) * 1e-3,
                     elevation=np.linspace(0.0, 13.12, n),
                     bending_moment=rng.standard_normal((n_s, n, 2)),
                     tension=1000.0 + rng.standard_normal((n_s, n, 2)))


@pytest.mark.parametrize("compression", sorted(FIELD))
def test_each_compression_reads_back_exactly(tmp_path, compression):
    cfg = load_config(CONFIG, [f"recording.compression={compression}",
                               "recording.chunk_size=16384"])
    run = _run()
    path = record_arrays(run, cfg, "c", tmp_path, chunk_size=16384)
    with path.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        with path.open("rb") as raw:
            chunks = [r for r in StreamReader(raw, skip_magic=False, emit_chunks=True).records
                      if isinstance(r, Chunk)]
        assert chunks and {c.compression for c in chunks} == {FIELD[compression]}
        disp = [m for _, ch, _, m in reader.iter_decoded_messages()
                if ch.topic == "/displacements"]
    assert len(disp) == len(run.time)
    for k, msg in enumerate(disp):
        np.testing.assert_array_equal(np.asarray(msg.data), run.displacement[k].ravel())
    ours = [m for m in read_recording(path) if m.topic == "/displacements"]
    assert len(ours) == len(run.time)
    # a cut in the middle: salvage keeps exactly the messages of the complete chunks (mcap's
    # stream reader), less the tick the cut may have split (test/tick_reference.py)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    expected = without_last_tick(complete_chunk_messages(cut))
    report = salvage_report(cut)
    assert report.messages_recovered == len(expected) > 0


def test_an_unknown_compression_is_refused():
    with pytest.raises(ConfigError, match="recording.compression"):
        load_config(CONFIG, ["recording.compression=brotli"])
