"""Reading MCAP records from untrusted bytes without trusting their lengths.

Every length read from a file (a record length, a string or data length, a chunk's
uncompressed size) is checked against what is there before anything is allocated: a read
past the end of the file, a field past the end of its record, or a chunk declaring more
uncompressed bytes than its compressed data can hold raises :class:`DamagedRecordingError`
(a ValueError with a one-line message). The record classes are mcap's; only the framing is
ours. Used by :mod:`.salvage` (sequential reads) and :mod:`.reader` (indexed reads).
"""

from __future__ import annotations

import io
import struct
import zlib
from typing import Any, BinaryIO

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import (Attachment, AttachmentIndex, Channel, Chunk, ChunkIndex, DataEnd,
                          Footer, Header, Message, MessageIndex, Metadata, MetadataIndex,
                          Schema, Statistics, SummaryOffset)

__all__ = ["MAGIC", "MAX_CHUNK_BYTES", "DamagedRecordingError", "BoundedStream", "read_magic",
           "read_record", "chunk_records"]

MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])
#: The largest uncompressed chunk accepted [bytes] (writers use 1-4 MiB chunks).
MAX_CHUNK_BYTES = 1 << 30
#: zstd stores at most 128 KiB per block of at least 4 bytes (an RLE block): no honest frame
#: decompresses to more than this many times its size [-].
_ZSTD_MAX_RATIO = (128 * 1024) // 4
#: LZ4 encodes a run of n bytes in about n / 255 bytes: no honest frame decompresses to more
#: than this many times its size [-].
_LZ4_MAX_RATIO = 256
#: Log and publish times are ROS times, int64 [ns]: a larger uint64 is damage.
_MAX_TIME_NS = 1 << 63
_RECORD_HEADER = struct.Struct("<BQ")
_PARSERS = {Opcode.ATTACHMENT: Attachment, Opcode.ATTACHMENT_INDEX: AttachmentIndex,
            Opcode.CHANNEL: Channel, Opcode.CHUNK: Chunk, Opcode.CHUNK_INDEX: ChunkIndex,
            Opcode.DATA_END: DataEnd, Opcode.FOOTER: Footer, Opcode.HEADER: Header,
            Opcode.MESSAGE_INDEX: MessageIndex, Opcode.METADATA: Metadata,
            Opcode.METADATA_INDEX: MetadataIndex, Opcode.SCHEMA: Schema,
            Opcode.STATISTICS: Statistics, Opcode.SUMMARY_OFFSET: SummaryOffset}
_IN_CHUNK = (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE)


class DamagedRecordingError(ValueError):
    """The bytes of a recording contradict themselves (cut off, a bad length, a bad chunk)."""


class BoundedStream:
    """A seekable binary stream whose reads may not pass its end: ``read(n)`` with more than
    the bytes left raises DamagedRecordingError instead of allocating ``n`` bytes.
    ``size``: the stream's length when wrapped [bytes]."""

    def __init__(self, raw: BinaryIO) -> None:
        self._raw = raw
        raw.seek(0, io.SEEK_END)
        self.size = raw.tell()
        raw.seek(0)

    def read(self, n: int | None = -1) -> bytes:
        pos = self._raw.tell()
        left = max(self.size - pos, 0)
        if n is None or n < 0:
            n = left
        if n > left:
            raise DamagedRecordingError(f"cut off: {n} bytes wanted at byte {pos}, "
                                        f"{left} left in the file")
        return self._raw.read(n)

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        return self._raw.seek(offset, whence)

    def tell(self) -> int:
        return self._raw.tell()

    def seekable(self) -> bool:
        return True

    def readable(self) -> bool:
        return True


class _StrictData(ReadDataStream):
    """A ReadDataStream over one record's bytes: a field that runs past them raises."""

    def read(self, length: int) -> bytes:
        if length < 0:
            raise DamagedRecordingError(f"negative field length {length}")
        data = self._stream.read(length)
        self._count += len(data)
        if len(data) != length:
            raise DamagedRecordingError(f"a field of {length} bytes runs past the end of "
                                        "its record")
        return data


def read_magic(stream: BoundedStream | BinaryIO) -> None:
    """Read the 8-byte MCAP magic; DamagedRecordingError if it is not there."""
    data = stream.read(len(MAGIC))
    if data != MAGIC:
        raise DamagedRecordingError("not an MCAP file (no MCAP magic)")


def _parse(opcode: int, body: bytes) -> Any:
    data = _StrictData(io.BytesIO(body))
    try:
        if opcode == Opcode.MESSAGE:
            if len(body) < 22:
                raise DamagedRecordingError(f"message record of {len(body)} bytes (< 22)")
            message = Message.read(data, len(body))
            if max(message.log_time, message.publish_time) >= _MAX_TIME_NS:
                raise DamagedRecordingError("a time beyond 2^63 ns (not a ROS time)")
            return message
        if opcode == Opcode.ATTACHMENT and len(body) >= 4:
            (crc,) = struct.unpack_from("<I", body, len(body) - 4)
            if crc != 0 and zlib.crc32(body[:-4]) != crc:
                raise DamagedRecordingError("CRC mismatch")
        parser = _PARSERS.get(opcode)
        return None if parser is None else parser.read(data)
    except DamagedRecordingError as exc:
        raise DamagedRecordingError(f"{_name(opcode)} record: {exc}") from None
    except (McapError, struct.error, UnicodeDecodeError, ValueError) as exc:
        raise DamagedRecordingError(f"{_name(opcode)} record: {type(exc).__name__} "
                                    f"{exc}") from None


def _name(opcode: int) -> str:
    try:
        return Opcode(opcode).name.lower()
    except ValueError:
        return f"unknown (opcode {opcode:#x})"


def read_record(stream: BoundedStream) -> tuple[int, Any]:
    """(opcode, record) of the record at the stream's position; record is None for an
    unknown opcode (skipped, as MCAP readers do). DamagedRecordingError if it is cut off or
    its fields contradict its length."""
    opcode, length = _RECORD_HEADER.unpack(stream.read(_RECORD_HEADER.size))
    return opcode, _parse(opcode, stream.read(length))


def _decompress(chunk: Chunk) -> bytes:
    size, compressed = int(chunk.uncompressed_size), chunk.data
    if size > MAX_CHUNK_BYTES:
        raise DamagedRecordingError(f"chunk declares {size} uncompressed bytes "
                                    f"(limit {MAX_CHUNK_BYTES})")
    if chunk.compression == "":
        data = bytes(compressed)
    elif chunk.compression == "zstd":
        if size > _ZSTD_MAX_RATIO * len(compressed):
            raise DamagedRecordingError(f"chunk declares {size} uncompressed bytes from "
                                        f"{len(compressed)} zstd bytes")
        try:
            content = zstandard.frame_content_size(compressed)
            if content not in (-1, size):
                raise DamagedRecordingError(f"chunk declares {size} uncompressed bytes, its "
                                            f"zstd frame {content}")
            data = zstandard.ZstdDecompressor().decompress(compressed, max_output_size=size)
        except zstandard.ZstdError as exc:
            raise DamagedRecordingError(f"damaged zstd chunk: {exc}") from None
    elif chunk.compression == "lz4":
        if size > _LZ4_MAX_RATIO * len(compressed):
            raise DamagedRecordingError(f"chunk declares {size} uncompressed bytes from "
                                        f"{len(compressed)} lz4 bytes")
        import lz4.frame   # (mcap's own dependency)
        try:
            data = lz4.frame.decompress(bytes(compressed))
        except RuntimeError as exc:
            raise DamagedRecordingError(f"damaged lz4 chunk: {exc}") from None
    else:
        raise DamagedRecordingError(f"unsupported chunk compression {chunk.compression!r}")
    if len(data) != size:
        raise DamagedRecordingError(f"chunk holds {len(data)} bytes, declares {size}")
    return data


def chunk_records(chunk: Chunk, validate_crc: bool = True) -> list[Any]:
    """The schema, channel and message records of a chunk (other opcodes skipped), with the
    chunk's size and (if ``validate_crc`` and recorded) CRC checked."""
    data = _decompress(chunk)
    if validate_crc and chunk.uncompressed_crc != 0 and zlib.crc32(data) != \
            chunk.uncompressed_crc:
        raise DamagedRecordingError("chunk CRC mismatch")
    stream = BoundedStream(io.BytesIO(data))
    records: list[Any] = []
    while stream.tell() < stream.size:
        try:
            opcode, record = read_record(stream)
        except struct.error:
            raise DamagedRecordingError("chunk ends inside a record header") from None
        if opcode in _IN_CHUNK:
            records.append(record)
    return records
