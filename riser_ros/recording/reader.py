"""Reading recordings back: messages, summary statistics, metadata records, attachments.

Finished files are read through their summary (chunk indexes, log-time order; every record
read by :mod:`.bounded_reader`, which trusts no length beyond the file: damage is a one-line
DamagedRecordingError, a summary that points outside the file counts as none). An unfinished
file (no footer) raises IncompleteRecordingError unless ``allow_incomplete=True``, which reads
it sequentially through :class:`~.salvage.Salvage`.

A split recording (``<name>_0.mcap``, ``<name>_1.mcap``, ...) given as its run directory or its
metadata.yaml reads as one run: every function here covers all its files
(:func:`~.sources.recording_files`), messages in log-time order across them. A single
``.mcap`` path reads that file alone.
"""

from __future__ import annotations

import heapq
import io
import itertools
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Any, BinaryIO

from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Attachment, Chunk, ChunkIndex, Header, Message, Metadata
from mcap.summary import Summary

from .bounded_reader import BoundedStream, DamagedRecordingError, chunk_records, read_record
from .decoding import Decoder, MessageDecoder, RecordedMessage
from .run_format import CONFIG_ATTACHMENT_NAME, RUN_METADATA_NAME
from .salvage import Salvage
from .sources import Source, open_source, recording_files

__all__ = ["IncompleteRecordingError", "RecordingSummary", "is_complete", "read_recording",
           "recording_files",
           "recording_summary", "read_metadata_records", "read_run_metadata",
           "read_attachment", "read_config_text"]

_MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])
_READ_ERRORS = (McapError, struct.error, ValueError, EOFError, KeyError, UnicodeDecodeError)


class IncompleteRecordingError(ValueError):
    """The MCAP was not finished (no footer/summary): read it with salvage instead."""


@dataclass(frozen=True)
class RecordingSummary:
    """From the summary section: topic -> ``pkg/msg/Type``, messages per topic, total, first
    and last log time [ns], chunk count, profile, metadata record names, attachment names."""

    topics: dict[str, str]
    topic_counts: dict[str, int]
    message_count: int
    start_ns: int
    end_ns: int
    chunk_count: int
    profile: str
    metadata_names: list[str]
    attachment_names: list[str]


def _summary(stream: BinaryIO) -> Summary | None:
    """The summary of a finished MCAP, or None if the file is unfinished."""
    stream.seek(0, io.SEEK_END)
    size = stream.tell()
    if size < 2 * len(_MAGIC):
        return None
    stream.seek(size - len(_MAGIC))
    if stream.read(len(_MAGIC)) != _MAGIC:
        return None
    stream.seek(0)
    try:
        summary = SeekingReader(BoundedStream(stream)).get_summary()
    except _READ_ERRORS:
        return None
    if summary is not None and any(
            c.chunk_start_offset + c.chunk_length > size for c in summary.chunk_indexes):
        return None     # an index past the end: not a summary of this file
    return summary


def _indexed_messages(stream: BinaryIO, summary: Summary, topics: list[str] | None
                      ) -> Iterator[tuple[Any, Any, Message]]:
    """(schema, channel, message) in log-time order through the chunk indexes, as mcap's
    SeekingReader.iter_messages, with every chunk read by :mod:`.bounded_reader`."""
    bounded = BoundedStream(stream)
    wanted = None if topics is None else set(topics)
    # a heap of (log time [ns], chunk offset, index in the chunk (-1: the chunk), tiebreak,
    # item): a chunk is opened when its first log time comes up
    serial = itertools.count()
    queue: list[tuple[int, int, int, int, Any]] = [
        (c.message_start_time, c.chunk_start_offset, -1, next(serial), c)
        for c in summary.chunk_indexes]
    heapq.heapify(queue)
    while queue:
        *_, item = heapq.heappop(queue)
        if not isinstance(item, ChunkIndex):
            yield item
            continue
        bounded.seek(item.chunk_start_offset)
        _, chunk = read_record(bounded)
        if not isinstance(chunk, Chunk):
            raise DamagedRecordingError(f"no chunk at the indexed byte {item.chunk_start_offset}")
        for k, record in enumerate(chunk_records(chunk, validate_crc=True)):
            if not isinstance(record, Message):
                continue
            channel = summary.channels.get(record.channel_id)
            if channel is None:
                raise DamagedRecordingError(f"message on unknown channel {record.channel_id}")
            if wanted is not None and channel.topic not in wanted:
                continue
            schema = summary.schemas.get(channel.schema_id)
            heapq.heappush(queue, (record.log_time, item.chunk_start_offset, k, next(serial),
                                   (schema, channel, record)))


def _parts(source: Source) -> list[Source]:
    """The files of a recording, in order (a stream is one file)."""
    if hasattr(source, "read"):
        return [source]
    return list(recording_files(source))  # type: ignore[arg-type]


def _span(source: Source) -> tuple[int, int] | None:
    """First and last log time [ns] of a finished file with messages, else None."""
    with open_source(source) as stream:
        summary = _summary(stream)
    stats = None if summary is None else summary.statistics
    if stats is None or not stats.message_count:
        return None
    return int(stats.message_start_time), int(stats.message_end_time)


def _overlapping_groups(parts: list[Source]) -> list[list[Source]]:
    """Consecutive files whose log times overlap (or are unknown), grouped for merging."""
    groups: list[list[Source]] = []
    group_end: int | None = None
    for part in parts:
        span = _span(part)
        if groups and (span is None or group_end is None or span[0] < group_end):
            groups[-1].append(part)
            group_end = None if span is None or group_end is None else max(group_end, span[1])
        else:
            groups.append([part])
            group_end = None if span is None else span[1]
    return groups


def is_complete(source: Source) -> bool:
    """True if the recording was finished (closing magic, footer and summary present; for a
    split recording: in every file)."""
    for part in _parts(source):
        with open_source(part) as stream:
            if _summary(stream) is None:
                return False
    return True


def read_recording(source: Source, topics: Iterable[str] | None = None, *,
                   decoder: Decoder = "raw", allow_incomplete: bool = False
                   ) -> Iterator[RecordedMessage]:
    """Iterate the messages of a recording as RecordedMessage(topic, log_time_ns, message,
    publish_time_ns, type_name), in log-time order (file order for an incomplete file).

    decoder: "raw" (the CDR bytes), "mcap_ros2" (objects built from the schema text) or a
    function ``(data, type_name) -> message`` (e.g. :func:`riser_ros.ros.codec.deserialize`).
    A split recording is read file after file; files whose log times overlap are merged
    (stable: equal log times keep file order).
    """
    parts = _parts(source)
    if len(parts) == 1:
        yield from _read_file(parts[0], topics, decoder=decoder,
                              allow_incomplete=allow_incomplete)
        return
    for group in _overlapping_groups(parts):
        streams = [_read_file(p, topics, decoder=decoder, allow_incomplete=allow_incomplete)
                   for p in group]
        yield from (streams[0] if len(streams) == 1
                    else heapq.merge(*streams, key=lambda m: m.log_time_ns))


def _read_file(source: Source, topics: Iterable[str] | None = None, *,
               decoder: Decoder = "raw", allow_incomplete: bool = False
               ) -> Iterator[RecordedMessage]:
    """:func:`read_recording` of one file."""
    wanted = None if topics is None else list(topics)
    decode = MessageDecoder(decoder)
    with open_source(source) as stream:
        summary = _summary(stream)
        if summary is not None and not summary.chunk_indexes:
            yield from Salvage(stream).messages(wanted, decoder=decoder)   # unchunked
            return
        if summary is None:
            if not allow_incomplete:
                raise IncompleteRecordingError(
                    "recording is incomplete (not finished: no footer/summary); read it with "
                    "allow_incomplete=True or riser_ros.recording.Salvage")
            yield from Salvage(stream).messages(wanted, decoder=decoder)
            return
        try:
            for schema, channel, message in _indexed_messages(stream, summary, wanted):
                yield decode(schema, channel, message)
        except _READ_ERRORS as exc:
            what = str(exc) if isinstance(exc, DamagedRecordingError) else \
                f"{type(exc).__name__} {exc}"
            raise DamagedRecordingError(
                f"{getattr(stream, 'name', 'recording')} is damaged ({what}); `riser repair` "
                "recovers the undamaged chunks") from None


def recording_summary(source: Source) -> RecordingSummary:
    """Summary of a finished recording (for a split one, of all its files: counts and chunks
    summed, earliest start, latest end, names once); IncompleteRecordingError if it (any of
    its files) is unfinished."""
    parts = [_file_summary(p) for p in _parts(source)]
    if len(parts) == 1:
        return parts[0]
    topics: dict[str, str] = {}
    counts: dict[str, int] = {}
    for part in parts:
        topics.update(part.topics)
        for topic, n in part.topic_counts.items():
            counts[topic] = counts.get(topic, 0) + n
    timed = [p for p in parts if p.message_count] or parts
    return RecordingSummary(
        topics=topics, topic_counts=counts, message_count=sum(p.message_count for p in parts),
        start_ns=min(p.start_ns for p in timed), end_ns=max(p.end_ns for p in timed),
        chunk_count=sum(p.chunk_count for p in parts), profile=parts[0].profile,
        metadata_names=list(dict.fromkeys(n for p in parts for n in p.metadata_names)),
        attachment_names=list(dict.fromkeys(n for p in parts for n in p.attachment_names)))


def _file_summary(source: Source) -> RecordingSummary:
    """:func:`recording_summary` of one file."""
    with open_source(source) as stream:
        summary = _summary(stream)
        if summary is None or summary.statistics is None:
            raise IncompleteRecordingError("recording is incomplete: it has no summary section")
        bounded = BoundedStream(stream)
        bounded.seek(len(_MAGIC))
        try:
            _, header = read_record(bounded)
        except (DamagedRecordingError, struct.error) as exc:
            raise DamagedRecordingError(f"damaged header: {exc}") from None
        if not isinstance(header, Header):
            raise DamagedRecordingError("damaged header: the file does not start with one")
        stats = summary.statistics
        topics: dict[str, str] = {}
        counts: dict[str, int] = {}
        for channel_id, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            topics[channel.topic] = "" if schema is None else schema.name
            counts[channel.topic] = int(stats.channel_message_counts.get(channel_id, 0))
        return RecordingSummary(
            topics=topics, topic_counts=counts, message_count=int(stats.message_count),
            start_ns=int(stats.message_start_time), end_ns=int(stats.message_end_time),
            chunk_count=int(stats.chunk_count), profile=header.profile,
            metadata_names=[m.name for m in summary.metadata_indexes],
            attachment_names=[a.name for a in summary.attachment_indexes])


def _records(stream: BinaryIO, kind: str) -> list[Any]:
    """All metadata or attachment records, through the index if finished, else sequentially."""
    summary = _summary(stream)
    if summary is not None:
        bounded, found = BoundedStream(stream), []
        wanted = Metadata if kind == "metadata" else Attachment
        for index in (summary.metadata_indexes if kind == "metadata"
                      else summary.attachment_indexes):
            bounded.seek(index.offset)
            try:
                _, record = read_record(bounded)
            except (DamagedRecordingError, struct.error):
                continue    # a damaged record (or index) is left out
            if isinstance(record, wanted):
                found.append(record)
        return found
    salvage = Salvage(stream)
    salvage.scan()
    return list(salvage.metadata if kind == "metadata" else salvage.attachments)


def read_metadata_records(source: Source) -> dict[str, dict[str, str]]:
    """Metadata records by name; records sharing a name are merged in file order (over every
    file of a split recording)."""
    merged: dict[str, dict[str, str]] = {}
    for part in _parts(source):
        with open_source(part) as stream:
            for record in _records(stream, "metadata"):
                merged.setdefault(record.name, {}).update(record.metadata)
    return merged


def read_run_metadata(source: Source) -> dict[str, str]:
    """Our ``riser_ros`` record: name, package_version, config (YAML text) and extra items."""
    return read_metadata_records(source).get(RUN_METADATA_NAME, {})


def read_attachment(source: Source, name: str) -> bytes | None:
    """Data of the first attachment called ``name`` (in file order), or None."""
    for part in _parts(source):
        with open_source(part) as stream:
            for record in _records(stream, "attachment"):
                if record.name == name:
                    return bytes(record.data)
    return None


def read_config_text(source: Source) -> str | None:
    """The run's config.yaml attachment as text, or None."""
    data = read_attachment(source, CONFIG_ATTACHMENT_NAME)
    return None if data is None else data.decode("utf-8")
