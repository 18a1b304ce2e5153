"""Malformed recordings: a few hundred mutations of a real `riser sim` recording (seeded: bit
flips, lengths overwritten with 0xFF.. or random values, truncation at random offsets, a
swapped schema name or encoding) through the functions behind `riser analyze`, `riser replay`
and `riser repair`, each call under a time bound set by the harness (SIGALRM), and a handful
through the real command in a process whose address space is capped.

A case passes if the call returns (salvage) or raises one of the errors the command reports
on one line (ValueError, OSError, ConfigError) with a one-line message. Anything else (another
exception type, a hang, a MemoryError) would be a traceback or worse. The count and the time
are printed (run with -s to see them).
"""

from __future__ import annotations

import io
import resource
import shutil
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from riser_ros.analysis import analyze
from riser_ros.analysis.replay import replay
from riser_ros.cli import main
from riser_ros.model import ConfigError
from riser_ros.recording.repair import repair_recording
from time_bound import Hung, time_bound

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
SIM = ["--set", "viv.enabled=false", "--set", "solver.n_elements=6", "--set", "solver.dt=0.005",
       "--set", "recording.chunk_size=2048", "--duration", "1", "--sample-rate", "10",
       "--current", "0.8,30@0.3", "--flow", "0.0001@0.6", "--quiet", "--record", "--json"]
SEED = 20261215
N_CASES = 240
#: Time bound of one call [s]: a clean run of the three takes well under 0.5 s here.
BOUND_S = 20
CLEAN = (ValueError, OSError, ConfigError)


@pytest.fixture(scope="module")
def original(tmp_path_factory) -> bytes:
    d = tmp_path_factory.mktemp("runs")
    assert main(["sim", str(CONFIG), *SIM, "--name", "seed", "--directory", str(d)]) == 0
    return (d / "seed" / "seed_0.mcap").read_bytes()


def record_starts(data: bytes) -> list[int]:
    """Byte offsets of the top-level records (after the 8-byte magic), from their framing."""
    starts, pos = [], 8
    while pos + 9 <= len(data) - 8:
        starts.append(pos)
        (length,) = struct.unpack_from("<Q", data, pos + 1)
        pos += 9 + length
    return starts


def rewritten(data: bytes, schema_name=None, schema_encoding=None, message_encoding=None,
              chunked: bool = True) -> bytes:
    """The recording written again by mcap's Writer with its schemas or channels changed, or
    without chunks (then no CRC protects the messages' times)."""
    out = io.BytesIO()
    reader = make_reader(io.BytesIO(data))
    writer = Writer(out, chunk_size=2048, use_chunking=chunked)
    writer.start(profile="ros2", library="fuzz")
    schemas, channels = {}, {}
    for schema, channel, message in reader.iter_messages(log_time_order=False):
        if channel.id not in channels:
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(
                    schema_name(schema.name) if schema_name else schema.name,
                    schema_encoding or schema.encoding, schema.data)
            channels[channel.id] = writer.register_channel(
                channel.topic, message_encoding or channel.message_encoding,
                schemas[schema.id], channel.metadata)
        writer.add_message(channels[channel.id], message.log_time, message.data,
                           message.publish_time, message.sequence)
    for record in reader.iter_metadata():
        writer.add_metadata(record.name, record.metadata)
    for att in reader.iter_attachments():
        writer.add_attachment(att.create_time, att.log_time, att.name, att.media_type, att.data)
    writer.finish()
    return out.getvalue()


def mutants(original: bytes, rng: np.random.Generator, n: int) -> list[tuple[str, bytes]]:
    """n seeded mutations (name, bytes): the swapped-schema rewrites, then mutations of the
    recording (two cases in three) or of its unchunked copy (one in three), whose message
    records have their log times (bytes 6-13 of the record body) overwritten as a kind."""
    data = original
    unchunked = rewritten(original, chunked=False)
    bases = {False: (original, record_starts(original)),
             True: (unchunked, record_starts(unchunked))}
    rotate = {"std_msgs/msg/Float64MultiArray": "geometry_msgs/msg/Vector3Stamped",
              "geometry_msgs/msg/Vector3Stamped": "std_msgs/msg/Float64",
              "std_msgs/msg/Float64": "std_msgs/msg/Float64MultiArray"}
    out = [("schema names rotated", rewritten(data, schema_name=lambda s: rotate.get(s, s))),
           ("schema encoding ros2idl", rewritten(data, schema_encoding="ros2idl")),
           ("message encoding json", rewritten(data, message_encoding="json")),
           ("schema name empty", rewritten(data, schema_name=lambda s: ""))]
    kinds = ("flip", "record length", "field length", "truncate", "overwrite", "log time")
    while len(out) < n:
        kind = kinds[len(out) % len(kinds)]
        plain = kind == "log time" or len(out) % 3 == 0
        data, starts = bases[plain]
        b = bytearray(data)
        if kind == "flip":
            for _ in range(int(rng.integers(1, 9))):
                i = int(rng.integers(0, len(b)))
                b[i] ^= 1 << int(rng.integers(0, 8))
        elif kind == "record length":
            at = starts[int(rng.integers(0, len(starts)))] + 1
            b[at:at + 8] = (b"\xff" * 8 if rng.random() < 0.5
                            else struct.pack("<Q", int(rng.integers(0, 1 << 62))))
        elif kind == "field length":       # somewhere inside a record: a string/data length
            at = int(rng.integers(8, len(b) - 8))
            width = 4 if rng.random() < 0.5 else 8
            b[at:at + width] = b"\xff" * width if rng.random() < 0.5 else \
                int(rng.integers(0, 1 << 31)).to_bytes(width, "little")
        elif kind == "truncate":
            del b[int(rng.integers(0, len(b))):]
        elif kind == "log time":
            messages = [p for p in starts if b[p] == 0x05]
            at = messages[int(rng.integers(0, len(messages)))] + 9 + 6
            b[at:at + 8] = struct.pack("<Q", int(rng.integers(0, 1 << 63)))
        else:                               # a run of random bytes
            at, k = int(rng.integers(0, len(b))), int(rng.integers(1, 64))
            b[at:at + k] = rng.integers(0, 256, size=len(b[at:at + k]), dtype=np.uint8).tobytes()
        out.append((f"{kind}{' (unchunked)' if plain else ''} #{len(out)}", bytes(b)))
    return out


def call(fn, *args, **kwargs):
    """'ok' or the name of the clean error; raises anything else (and Hung)."""
    try:
        with time_bound(BOUND_S):
            fn(*args, **kwargs)
        return "ok"
    except CLEAN as exc:
        assert "\n" not in str(exc).strip(), f"multi-line error: {exc!r}"
        return type(exc).__name__


def test_mutated_recordings_give_salvage_or_a_one_line_error(original, tmp_path, capsys):
    rng = np.random.default_rng(SEED)
    cases = mutants(original, rng, N_CASES)
    outcomes: dict[str, dict[str, int]] = {"analyze": {}, "replay": {}, "repair": {}}
    t0 = time.perf_counter()
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for k, (name, data) in enumerate(cases):
        run = tmp_path / f"case{k}"
        run.mkdir()
        (run / f"case{k}_0.mcap").write_bytes(data)
        for label, fn, args, kwargs in (
                ("analyze", analyze, (run, tmp_path / f"out{k}"), {"progress": False,
                                                                   "plots": False}),
                ("replay", replay, (run,), {}),
                ("repair", repair_recording, (run,), {"out": tmp_path / f"fixed{k}"})):
            try:
                result = call(fn, *args, **kwargs)
            except BaseException as exc:
                raise AssertionError(f"{name}: {label} raised {type(exc).__name__}: {exc}"
                                     ) from exc
            outcomes[label][result] = outcomes[label].get(result, 0) + 1
        shutil.rmtree(run)
        for extra in (tmp_path / f"out{k}", tmp_path / f"fixed{k}"):
            shutil.rmtree(extra, ignore_errors=True)
    elapsed = time.perf_counter() - t0
    grown_mib = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024
    with capsys.disabled():
        print(f"\nfuzz: {len(cases)} mutated recordings x 3 calls in {elapsed:.1f} s, "
              f"peak RSS grew {grown_mib:.0f} MiB; outcomes {outcomes}")
    # every call either salvaged or failed cleanly; both kinds occur
    assert sum(outcomes["repair"].values()) == len(cases)
    assert outcomes["repair"].get("ok", 0) > 0 and outcomes["analyze"].get("ok", 0) > 0
    assert len(outcomes["analyze"]) > 1
    assert grown_mib < 512          # no allocation from a length read in a damaged file


#: Mutations run through the real command: (kind, byte offset as a fraction of the file).
CLI_CASES = [("truncate", 0.5), ("ffff length", None), ("garbage", None)]


@pytest.mark.parametrize("kind, where", CLI_CASES)
def test_cli_on_malformed_files_prints_one_line(original, tmp_path, kind, where):
    b = bytearray(original)
    if kind == "truncate":
        del b[int(where * len(b)):]
    elif kind == "ffff length":
        at = record_starts(original)[3] + 1
        b[at:at + 8] = b"\xff" * 8
    else:
        b = bytearray(b"not an mcap file at all\n" * 40)
    path = tmp_path / "bad.mcap"
    path.write_bytes(bytes(b))

    def cap_memory():                       # 3 GiB of address space: no 4 GiB allocation
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))

    for argv in (["analyze", str(path), "--no-plots", "--quiet", "--out",
                  str(tmp_path / "a")],
                 ["replay", str(path)],
                 ["repair", str(path), "--out", str(tmp_path / "r")]):
        res = subprocess.run([sys.executable, "-m", "riser_ros.cli", *argv],
                             capture_output=True, text=True, cwd=ROOT, timeout=120,
                             preexec_fn=cap_memory)
        assert "Traceback" not in res.stderr, res.stderr
        if res.returncode != 0:
            assert res.returncode == 2
            assert len(res.stderr.strip().splitlines()) == 1, res.stderr
            assert res.stderr.startswith(f"riser {argv[0]}: error: ")
        shutil.rmtree(tmp_path / "r", ignore_errors=True)


def test_a_damaged_time_stamp_is_refused_not_simulated(original, tmp_path):
    """An unchunked copy (no CRC over the messages) with one output sample moved 1e8 s
    ahead: replay would step the solver 2e10 times and analyze would resample onto 1e9 grid
    points; both refuse it at once instead."""
    b = bytearray(rewritten(original, chunked=False))
    channels = make_reader(io.BytesIO(bytes(b))).get_summary().channels
    (disp,) = [c for c, ch in channels.items() if ch.topic == "/displacements"]
    starts = [p for p in record_starts(bytes(b))
              if b[p] == 0x05 and struct.unpack_from("<H", b, p + 9)[0] == disp]
    at = starts[len(starts) // 2] + 9 + 6                  # its log time
    b[at:at + 8] = struct.pack("<Q", 10**17)
    run = tmp_path / "jump"
    run.mkdir()
    (run / "jump_0.mcap").write_bytes(bytes(b))
    with time_bound(BOUND_S), pytest.raises(ValueError, match="damaged time stamp"):
        replay(run)
    with time_bound(BOUND_S), pytest.raises(ValueError, match="damaged time stamp"):
        analyze(run, tmp_path / "out", progress=False, plots=False)


def test_a_damaged_message_count_sizes_no_buffer(original, tmp_path):
    """The summary's statistics (no CRC) claim 2^40 messages on every channel: the loader,
    which preallocates from those counts, still reads the file with a bounded buffer."""
    b = bytearray(original)
    (at,) = [p for p in record_starts(original) if b[p] == 0x0B]     # the Statistics record
    body = at + 9
    (entries,) = struct.unpack_from("<I", b, body + 42)     # after 42 bytes of counts, times
    for k in range(entries // 10):                        # (channel id u16, count u64) pairs
        struct.pack_into("<Q", b, body + 46 + 10 * k + 2, 1 << 40)
    run = tmp_path / "count"
    run.mkdir()
    (run / "count_0.mcap").write_bytes(bytes(b))
    from riser_ros.analysis.dataset import load_dataset
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with time_bound(BOUND_S):
        ds = load_dataset(run, progress=False)
    assert ds.recovery.complete and ds.output("displacements").values.shape[0] == 11
    assert (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024 < 256   # [MiB]
