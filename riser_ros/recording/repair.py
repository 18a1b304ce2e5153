"""``riser repair``: rewrite a cut-off or damaged recording as a complete one (the equivalent of
``ros2 bag reindex``); no ROS imports.

Each MCAP file of a recording is read by :class:`~.salvage.Salvage` (everything up to the
first cut-off or damaged record, stepping over chunks whose contents are damaged) and written
again as a complete MCAP: the header's profile,
the schemas and channels, every recovered message (log time, publish time, sequence and CDR
bytes unchanged, in file order), the run's metadata records and attachments, zstd chunks, and
a summary with chunk, message, metadata and attachment indexes and statistics; the stale
``rosbag2`` metadata record is replaced by one describing the repaired file. A rosbag2
``metadata.yaml`` listing the repaired files is written beside them.

Where the result goes (the originals are never overwritten by default):

- default: a new run directory ``<run>_repaired`` beside the run directory (for a bare
  ``.mcap`` file, beside the directory holding it: ``<dir>_repaired``), the files keeping
  their names;
- ``out``: that run directory instead (it must not exist);
- ``in_place``: each file is replaced by its repaired version, the original kept as
  ``<file>.bak`` (and an existing ``metadata.yaml`` as ``metadata.yaml.bak``).
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

import yaml
from mcap.writer import CompressionType, IndexType, Writer

from .. import __version__
from .bag_metadata import (TopicEntry, bag_information, metadata_file_yaml,
                           serialized_metadata)
from .salvage import Salvage, SalvageReport
from .sources import recording_files

__all__ = ["FileRepair", "RepairResult", "repair_stream", "repair_recording",
           "default_output", "CHUNK_SIZE"]

#: Chunk size of the repaired files [bytes] (the recorder's default).
CHUNK_SIZE = 1 << 20
_ROSBAG2_RECORD = "rosbag2"
_LIBRARY = f"riser_ros {__version__} (riser repair)"


@dataclass
class FileRepair:
    """One repaired file: source and target paths, the salvage report of the source, the
    recovered messages per topic, first and last log time [ns] (None, None if empty), and the
    topics' rosbag2 entries."""

    source: Path | None
    target: Path | None
    report: SalvageReport
    topic_counts: dict[str, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    topics: list[TopicEntry] = field(default_factory=list)

    @property
    def message_count(self) -> int:
        return sum(self.topic_counts.values())


def _qos_profiles(text: str) -> list[dict[str, Any]]:
    """The offered QoS list of a channel's ``offered_qos_profiles`` YAML ([] if unreadable)."""
    try:
        value = yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        return []
    return [dict(q) for q in value if isinstance(q, dict)] if isinstance(value, list) else []


def repair_stream(source: str | os.PathLike[str] | BinaryIO, output: BinaryIO, *,
                  chunk_size: int = CHUNK_SIZE, relative_path: str = "") -> FileRepair:
    """Write a complete MCAP of what Salvage recovers from ``source`` to ``output``
    (``relative_path``: the file's name in its bag, for the ``rosbag2`` record).

    ValueError if ``source`` is not an MCAP file at all.
    """
    salvage = Salvage(source)
    writer: Writer | None = None
    channel_ids: dict[int, int] = {}
    schema_ids: dict[int, int] = {}
    result = FileRepair(None, None, SalvageReport(False, 0, 0, {}, 0, 0, ""))
    entries: dict[str, TopicEntry] = {}

    def start() -> Writer:
        header = salvage.header
        w = Writer(output, chunk_size=chunk_size, compression=CompressionType.ZSTD,
                   index_types=IndexType.ALL, repeat_channels=True, repeat_schemas=True,
                   use_chunking=True, use_statistics=True, use_summary_offsets=True,
                   enable_crcs=True)
        w.start(profile="ros2" if header is None else header.profile, library=_LIBRARY)
        return w

    def register(w: Writer, schema: Any, channel: Any) -> int:
        new_schema = 0
        if schema is not None:
            new_schema = schema_ids.get(schema.id, 0)
            if new_schema == 0:
                new_schema = w.register_schema(schema.name, schema.encoding, schema.data)
                schema_ids[schema.id] = new_schema
        channel_ids[channel.id] = w.register_channel(channel.topic, channel.message_encoding,
                                                     new_schema, dict(channel.metadata))
        entries.setdefault(channel.topic, TopicEntry(
            channel.topic, "" if schema is None else schema.name,
            _qos_profiles(channel.metadata.get("offered_qos_profiles", "")),
            channel.metadata.get("topic_type_hash", "")))
        return channel_ids[channel.id]

    for schema, channel, message in salvage.records():
        if writer is None:
            writer = start()
        new_channel = channel_ids.get(channel.id)
        if new_channel is None:
            new_channel = register(writer, schema, channel)
        writer.add_message(new_channel, message.log_time, message.data, message.publish_time,
                           message.sequence)
        entries[channel.topic].message_count += 1
        t = message.log_time
        result.start_ns = t if result.start_ns is None else min(result.start_ns, t)
        result.end_ns = t if result.end_ns is None else max(result.end_ns, t)
    report = salvage.report
    assert report is not None
    if salvage.header is None and report.bytes_recovered == 0:
        raise ValueError(f"not a recording: {report.stop_reason}")
    if writer is None:
        writer = start()
    for cid, channel in salvage.channels.items():   # channels without a recovered message
        if cid not in channel_ids:
            register(writer, salvage.schemas.get(channel.schema_id), channel)
    for record in salvage.metadata:
        if record.name != _ROSBAG2_RECORD:
            writer.add_metadata(record.name, dict(record.metadata))
    for att in salvage.attachments:
        writer.add_attachment(create_time=att.create_time, log_time=att.log_time,
                              name=att.name, media_type=att.media_type, data=bytes(att.data))
    result.report = report
    result.topics = list(entries.values())
    result.topic_counts = {e.name: e.message_count for e in result.topics}
    writer.add_metadata(_ROSBAG2_RECORD, {"serialized_metadata": serialized_metadata(
        _information([(relative_path, result)]))})
    writer.finish()
    return result


def _information(files: list[tuple[str, FileRepair]]) -> dict[str, Any]:
    """rosbag2 bag information of repaired files [(relative path, repair)]."""
    merged: dict[str, TopicEntry] = {}
    for _, f in files:
        for e in f.topics:
            m = merged.setdefault(e.name, TopicEntry(e.name, e.type_name, e.qos_profiles,
                                                     e.type_hash))
            m.message_count += e.message_count
    starts = [f.start_ns for _, f in files if f.start_ns is not None]
    ends = [f.end_ns for _, f in files if f.end_ns is not None]
    start, end = (min(starts), max(ends)) if starts else (0, 0)
    return bag_information(
        topics=list(merged.values()), message_count=sum(f.message_count for _, f in files),
        start_ns=start, end_ns=end,
        files=[(name, f.start_ns or 0, f.end_ns or 0, f.message_count) for name, f in files])


def default_output(recording: str | os.PathLike[str]) -> Path:
    """``<run>_repaired`` beside the run directory of ``recording`` (see the module doc)."""
    p = Path(recording)
    run = p if p.is_dir() else p.parent
    run = run.resolve()
    return run.with_name(run.name + "_repaired")


@dataclass
class RepairResult:
    """A repaired recording: its run directory, metadata.yaml and the repaired files."""

    directory: Path
    metadata_path: Path
    files: list[FileRepair]

    @property
    def complete(self) -> bool:
        """True if every source file was complete (nothing lost)."""
        return all(f.report.complete for f in self.files)

    def summary_line(self) -> str:
        """One line: where, messages per topic, time span [s], what was lost."""
        counts: dict[str, int] = {}
        for f in self.files:
            for topic, n in f.topic_counts.items():
                counts[topic] = counts.get(topic, 0) + n
        total = sum(counts.values())
        starts = [f.start_ns for f in self.files if f.start_ns is not None]
        ends = [f.end_ns for f in self.files if f.end_ns is not None]
        span = (f"log time {min(starts) * 1e-9:.3f} .. {max(ends) * 1e-9:.3f} s "
                f"({(max(ends) - min(starts)) * 1e-9:.3f} s)" if starts else "no time span")
        lost = [f"{f.source.name if f.source else '?'}: "
                f"{f.report.bytes_total - f.report.bytes_recovered + f.report.bytes_skipped} "
                f"of {f.report.bytes_total} bytes ({f.report.stop_reason})"
                + (f", {f.report.partial_tick_messages} messages of a cut tick dropped"
                   if f.report.partial_tick_messages else "")
                for f in self.files if not f.report.complete]
        topics = ", ".join(f"{t} {n}" for t, n in sorted(counts.items())) or "none"
        return (f"riser repair: {self.directory}: {total} messages in {len(self.files)} "
                f"file(s) ({topics}), {span}; "
                + ("lost " + "; ".join(lost) if lost else "nothing lost (complete)"))

    def as_dict(self) -> dict[str, Any]:
        return {"directory": str(self.directory), "metadata": str(self.metadata_path),
                "complete": self.complete,
                "files": [{"source": str(f.source), "target": str(f.target),
                           "messages": f.message_count, "topic_counts": f.topic_counts,
                           "start_ns": f.start_ns, "end_ns": f.end_ns,
                           "source_complete": f.report.complete,
                           "bytes_total": f.report.bytes_total,
                           "bytes_recovered": f.report.bytes_recovered,
                           "chunks_skipped": f.report.chunks_skipped,
                           "partial_tick_messages": f.report.partial_tick_messages,
                           "stop_reason": f.report.stop_reason} for f in self.files]}


def _write_atomically(path: Path, text: str) -> None:
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(text, encoding="utf-8")
    os.replace(temporary, path)


def _repair_file(src: Path, target: Path, in_place: bool, chunk_size: int) -> FileRepair:
    temporary = target.with_name(f".{target.name}.repairing")
    try:
        with open(temporary, "wb") as output:
            repaired = repair_stream(src, output, chunk_size=chunk_size,
                                     relative_path=target.name)
        if in_place:
            os.replace(src, src.with_name(src.name + ".bak"))
        os.replace(temporary, target)
    finally:
        temporary.unlink(missing_ok=True)
    repaired.source, repaired.target = src, target
    return repaired


def repair_recording(recording: str | os.PathLike[str], *, out: str | os.PathLike[str] |
                     None = None, in_place: bool = False,
                     chunk_size: int = CHUNK_SIZE) -> RepairResult:
    """Repair every file of ``recording`` (an ``.mcap`` or a run directory); see the module
    doc for where the result goes. ValueError / FileExistsError on bad requests."""
    if in_place and out is not None:
        raise ValueError("--in-place and --out exclude each other")
    sources = recording_files(recording)
    if in_place:
        directory = sources[0].parent
        if Path(recording).is_file() and len(sorted(directory.glob("*.mcap"))) > 1:
            raise ValueError(f"{recording} is one file of a split run: repair its run "
                             f"directory {directory} in place")
        for src in sources:
            backup = src.with_name(src.name + ".bak")
            if backup.exists():
                raise FileExistsError(f"backup {backup} exists; move it away first")
    else:
        directory = Path(out) if out is not None else default_output(recording)
        if directory.exists():
            raise FileExistsError(f"{directory} exists; choose another with --out")
        directory.mkdir(parents=True)
    files: list[tuple[str, FileRepair]] = []
    try:
        for src in sources:
            files.append((src.name, _repair_file(src, directory / src.name, in_place,
                                                 chunk_size)))
    except BaseException:
        if not in_place:
            shutil.rmtree(directory, ignore_errors=True)
        raise
    meta = directory / "metadata.yaml"
    if in_place and meta.exists():
        os.replace(meta, meta.with_name("metadata.yaml.bak"))
    _write_atomically(meta, metadata_file_yaml(_information(files)))
    return RepairResult(directory, meta, [f for _, f in files])
