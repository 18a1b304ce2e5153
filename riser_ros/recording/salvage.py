"""Recovery of a truncated MCAP (a run killed with SIGKILL: no summary, no footer, maybe half a
chunk).

The file is read record by record by :mod:`.bounded_reader` (no length is trusted beyond the
file); reading stops at the first record that is cut off or damaged (end of data, a bad
length, a chunk whose size, CRC or zstd frame fails).
Every message of every complete chunk before that point is kept, together with the schemas,
channels, metadata records and attachments seen so far. A chunk whose framing is intact but
whose contents are damaged (CRC or zstd failure: a bit flip) is stepped over and counted, and
reading goes on after it. A complete file is read the same way and reported as complete.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from mcap.opcode import Opcode
from mcap.records import (Attachment, Channel, Chunk, Footer, Header, Message, Metadata,
                          Schema)

from .bounded_reader import (BoundedStream, DamagedRecordingError, chunk_records, read_magic,
                             read_record)
from .decoding import Decoder, MessageDecoder, RecordedMessage
from .sources import open_source
from .whole_ticks import WholeTicks

__all__ = ["SalvageReport", "Salvage", "salvage_report"]

@dataclass(frozen=True)
class SalvageReport:
    """What a sequential read recovered.

    complete: the file ends with a footer and the closing magic; chunks_recovered /
    messages_recovered: complete chunks and the messages they (and any unchunked message
    records) hold; topic_counts: recovered messages per topic; bytes_total: file size [bytes];
    bytes_recovered: end of the last complete record [bytes]; stop_reason: why reading stopped
    ("" if complete); chunks_skipped / bytes_skipped: damaged chunks (CRC or zstd failure,
    framing intact) that were stepped over and their size [bytes] (included in
    bytes_recovered, which counts how far reading got); partial_tick_messages: messages of
    ticks that the cut or a damaged chunk may have left incomplete, dropped so that the run
    holds whole ticks only (:mod:`.whole_ticks`; counted in neither messages_recovered nor
    topic_counts).
    """

    complete: bool
    chunks_recovered: int
    messages_recovered: int
    topic_counts: dict[str, int]
    bytes_total: int
    bytes_recovered: int
    stop_reason: str
    chunks_skipped: int = 0
    bytes_skipped: int = 0
    partial_tick_messages: int = 0


#: Yielded by the record reader where a damaged chunk was stepped over.
_BREAK = object()


@dataclass
class _State:
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    chunks: int = 0
    messages: int = 0
    topic_counts: dict[str, int] = field(default_factory=dict)
    header: Header | None = None
    end: int = 0
    complete: bool = False
    reason: str = ""
    skipped: int = 0
    skipped_bytes: int = 0
    first_skip: str = ""


class Salvage:
    """Sequential, truncation-tolerant reader of one MCAP (path, run directory or stream).

    Iterate :meth:`messages` (or call :meth:`scan`); afterwards :attr:`report` describes what
    was recovered and :attr:`schemas`, :attr:`channels`, :attr:`metadata`,
    :attr:`attachments` hold the records seen.
    """

    def __init__(self, source: str | Path | BinaryIO) -> None:
        self._source = source
        self._state = _State()
        self.report: SalvageReport | None = None

    @property
    def schemas(self) -> dict[int, Schema]:
        return self._state.schemas

    @property
    def channels(self) -> dict[int, Channel]:
        return self._state.channels

    @property
    def header(self) -> Header | None:
        """The file's Header record (profile, library), or None if it was not read."""
        return self._state.header

    @property
    def metadata(self) -> list[Metadata]:
        return self._state.metadata

    @property
    def attachments(self) -> list[Attachment]:
        return self._state.attachments

    def _message_records(self, stream: BinaryIO) -> Iterator[Message]:
        state = self._state
        bounded = BoundedStream(stream)
        try:
            read_magic(bounded)
        except DamagedRecordingError as exc:
            state.reason = str(exc)
            return
        state.end = bounded.tell()
        while True:
            start = state.end
            if start == bounded.size:
                state.reason = f"cut off at byte {start}: no footer"
                return
            opcode = record = None
            try:
                opcode, record = read_record(bounded)
                if isinstance(record, Chunk):
                    inner = chunk_records(record, validate_crc=True)
                elif isinstance(record, Footer):
                    read_magic(bounded)
            except (DamagedRecordingError, struct.error) as exc:
                if isinstance(record, Chunk):   # framing intact, contents not: step over it
                    state.skipped += 1
                    state.skipped_bytes += bounded.tell() - start
                    state.first_skip = state.first_skip or f"at byte {start}: {exc}"
                    state.end = bounded.tell()
                    yield _BREAK
                    continue
                what = "damaged chunk" if opcode == Opcode.CHUNK else "record"
                state.reason = f"{what} at byte {start}: {exc}"
                return
            state.end = bounded.tell()
            if isinstance(record, Chunk):
                state.chunks += 1
                for item in inner:
                    if isinstance(item, Message):
                        yield item
                    else:
                        self._keep(item)
            elif isinstance(record, Message):
                yield record
            elif isinstance(record, Footer):
                state.complete = True
                return
            elif isinstance(record, Header):
                state.header = record
            else:
                self._keep(record)

    def _keep(self, record: Any) -> None:
        state = self._state
        if isinstance(record, Schema):
            state.schemas[record.id] = record
        elif isinstance(record, Channel):
            state.channels[record.id] = record
        elif isinstance(record, Metadata):
            state.metadata.append(record)
        elif isinstance(record, Attachment):
            state.attachments.append(record)

    def records(self) -> Iterator[tuple[Schema | None, Channel, Message]]:
        """Recovered (schema, channel, Message record) in file order, undecoded, whole ticks
        only (:mod:`.whole_ticks`); :attr:`report` is set once the iteration ends."""
        self._state = _State()
        state = self._state
        ticks = WholeTicks()

        def counted(items):
            for item in items:
                state.messages += 1
                topic = item[1].topic
                state.topic_counts[topic] = state.topic_counts.get(topic, 0) + 1
                yield item
        with open_source(self._source) as stream:
            stream.seek(0, 2)
            total = stream.tell()
            stream.seek(0)
            for message in self._message_records(stream):
                if message is _BREAK:
                    ticks.discontinuity()
                    continue
                channel = state.channels.get(message.channel_id)
                if channel is None:
                    state.reason = f"message on unknown channel {message.channel_id}"
                    break
                item = (state.schemas.get(channel.schema_id), channel, message)
                yield from counted(ticks.feed(item, channel.topic, message.log_time))
        yield from counted(ticks.end(cut=not state.complete or bool(state.reason)))
        reason = state.reason
        if state.skipped:
            reason = "; ".join(filter(None, (
                reason, f"skipped {state.skipped} damaged chunk(s) of {state.skipped_bytes} "
                        f"bytes (the first {state.first_skip})")))
        self.report = SalvageReport(state.complete and not reason, state.chunks,
                                    state.messages, dict(state.topic_counts), total,
                                    state.end, reason, state.skipped, state.skipped_bytes,
                                    ticks.dropped)

    def messages(self, topics: Iterable[str] | None = None, *, decoder: Decoder = "raw"
                 ) -> Iterator[RecordedMessage]:
        """Recovered messages in file order, decoded with ``decoder`` (see DECODERS)."""
        wanted = None if topics is None else set(topics)
        decode = MessageDecoder(decoder)
        for schema, channel, message in self.records():
            if wanted is None or channel.topic in wanted:
                yield decode(schema, channel, message)

    def scan(self) -> SalvageReport:
        """Read the whole file without decoding; returns (and stores) the report."""
        for _ in self.messages(decoder="raw"):
            pass
        assert self.report is not None
        return self.report


def salvage_report(source: str | Path | BinaryIO) -> SalvageReport:
    """The SalvageReport of a recording (complete or truncated)."""
    return Salvage(source).scan()
