"""What a recorder leaves when writing fails (a full disk, ...): whole ticks, or nothing.

The file of a recorder whose write failed ends in a half-written chunk. :func:`finish_failed`
replaces it by the complete MCAP that repair makes of it (:func:`~.repair.repair_stream`:
every whole tick of its complete chunks, summary and indexes; :mod:`.whole_ticks`), written
over the file in place, so that a full disk needs no room for a second copy (the finished file
is about as large as what it keeps, the broken chunk and the unfinished tick gone). A file that
holds no whole tick (the disk was full from the start) is removed, with its run directory when
that is left empty. If even the finished file does not fit, the original bytes are put back:
the file stays cut, salvageable as any killed run's (``riser repair`` when there is room).
The work is done in memory, for files up to :data:`MEMORY_LIMIT`; a larger one is left cut.
Then ``metadata.yaml`` is written for the run's files when there is room for it.

No ROS here; the recorder calls it on its writer thread (in the run's process or in the
recorder's own process).
"""

from __future__ import annotations

import io
import os
from pathlib import Path

from mcap.reader import make_reader

from .bag_metadata import TopicEntry, bag_information, metadata_file_yaml
from .repair import _qos_profiles, repair_stream

__all__ = ["finish_failed", "MEMORY_LIMIT"]

#: Largest failed file finished in place (read and rewritten in memory) [bytes].
MEMORY_LIMIT = 512 << 20


def finish_failed(path: Path, earlier: list[Path] = ()) -> str:
    """Finish or remove the failed recording file ``path`` (see the module doc); ``earlier``:
    the complete files of the same run before it (a split run), listed in metadata.yaml with
    it. Returns what became of it, for the error text (e.g. "t_0.mcap finished to its last
    whole tick (1040 messages)")."""
    try:
        size = path.stat().st_size
    except OSError:
        return f"{path.name} is gone"
    if size > MEMORY_LIMIT:
        return f"{path.name} left cut ({size} bytes; `riser repair` it)"
    original = path.read_bytes()
    out = io.BytesIO()
    try:
        result = repair_stream(io.BytesIO(original), out, relative_path=path.name)
    except (ValueError, OSError, EOFError):
        result = None
    if result is None or result.message_count == 0:
        _remove(path, earlier)
        return f"{path.name} removed (it held no whole tick)"
    data = out.getvalue()
    if not _overwrite(path, data, original):
        return f"{path.name} left cut (no room to finish it; `riser repair` it)"
    noted = _write_metadata(path.parent, [*earlier, path])
    return (f"{path.name} finished to its last whole tick ({result.message_count} messages"
            f"{'' if noted else '; no room for metadata.yaml'})")


def _remove(path: Path, earlier: list[Path]) -> None:
    path.unlink(missing_ok=True)
    if not earlier:
        for name in ("metadata.yaml", ".metadata.yaml.tmp"):
            (path.parent / name).unlink(missing_ok=True)
        try:
            path.parent.rmdir()          # the run directory, if nothing else is in it
        except OSError:
            pass
    else:
        _write_metadata(path.parent, list(earlier))


def _overwrite(path: Path, data: bytes, original: bytes) -> bool:
    """Write ``data`` over ``path`` from byte 0 and cut the file there; if that fails, put
    ``original`` back (it fits: its blocks are there) and return False."""
    with open(path, "r+b") as f:
        try:
            f.write(data)
            f.truncate(len(data))
            f.flush()
            os.fsync(f.fileno())
            return True
        except OSError:
            f.seek(0)
            f.write(original)
            f.truncate(len(original))
            f.flush()
            return False


def _write_metadata(directory: Path, files: list[Path]) -> bool:
    """metadata.yaml of the complete ``files`` (read through their summaries); False if it
    could not be written."""
    topics: dict[str, TopicEntry] = {}
    rows, start, end, total = [], None, None, 0
    try:
        for p in files:
            with open(p, "rb") as f:
                summary = make_reader(f).get_summary()
            stats = summary.statistics
            for cid, n in stats.channel_message_counts.items():
                ch = summary.channels[cid]
                schema = summary.schemas.get(ch.schema_id)
                entry = topics.setdefault(ch.topic, TopicEntry(
                    ch.topic, "" if schema is None else schema.name,
                    _qos_profiles(ch.metadata.get("offered_qos_profiles", "")),
                    ch.metadata.get("topic_type_hash", "")))
                entry.message_count += n
            first, last = (stats.message_start_time, stats.message_end_time) \
                if stats.message_count else (0, 0)
            rows.append((p.name, first, last, stats.message_count))
            if stats.message_count:
                start = first if start is None else min(start, first)
                end = last if end is None else max(end, last)
            total += stats.message_count
        text = metadata_file_yaml(bag_information(
            topics=list(topics.values()), message_count=total, start_ns=start or 0,
            end_ns=end or 0, files=rows))
        temporary = directory / ".metadata.yaml.tmp"
        temporary.write_text(text, encoding="utf-8")
        os.replace(temporary, directory / "metadata.yaml")
        return True
    except Exception:  # noqa: BLE001 - no room, or an unreadable file: the files still read
        (directory / ".metadata.yaml.tmp").unlink(missing_ok=True)
        return False
