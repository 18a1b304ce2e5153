"""A compact store for the mcap writer's chunk indexes: the recorder's memory stays flat.

mcap's Python ``Writer`` keeps one ``ChunkIndex`` dataclass per finished chunk until
``finish()`` writes the summary: 500-800 bytes of Python objects per chunk (the dataclass, its
``message_index_offsets`` dict, boxed integers; tracemalloc). A 100-element run at 50 Hz
produces about 25 MB of uncompressed records, i.e. ~99 chunks of 256 KiB, per simulated minute,
so that list grew by 3-5 MiB per recorded hour. :class:`ChunkIndexStore` holds the same fields
in typed arrays (about 50 bytes per chunk for six channels: ~0.3 MiB per recorded hour) and
rebuilds the ``ChunkIndex`` records
when the summary is written; the file is byte-for-byte what the plain writer produces.
Splitting the recording (``recording.max_file_size`` / ``max_duration``) bounds it further:
each file's store is freed when that file is finished.
"""

from __future__ import annotations

from array import array
from collections.abc import Iterator
from typing import Any

from mcap.records import ChunkIndex

__all__ = ["ChunkIndexStore", "install_chunk_index_store"]

_U16 = 0xFFFF
_U32 = 0xFFFFFFFF
_ATTRIBUTE = "_Writer__chunk_indices"   # mcap.writer.Writer's private list (mcap 1.x)


class ChunkIndexStore:
    """An append-only sequence of ChunkIndex records stored in arrays.

    Per chunk: message start time [ns] and chunk start offset [bytes] as uint64; the time span
    (end - start) [ns], chunk length, message index length, compressed and uncompressed size
    [bytes] as uint32; the channel ids and compression of the chunk as one uint16 key into a
    table of distinct (compression, channel ids) tuples; the message index offsets as uint16
    distances [bytes] from the end of the chunk record. A chunk whose numbers do not fit is
    kept as the record itself.
    """

    def __init__(self) -> None:
        self._times = array("Q")      # message start time, chunk start offset
        self._sizes = array("I")      # span, chunk length, message index length, compressed, raw
        self._keys = array("H")
        self._offsets = array("H")    # message index offsets - (start + chunk_length)
        self._table: list[tuple[str, tuple[int, ...]]] = []
        self._lookup: dict[tuple[str, tuple[int, ...]], int] = {}
        self._whole: dict[int, ChunkIndex] = {}   # chunk number -> record that did not fit
        self._n = 0

    def __len__(self) -> int:
        return self._n

    def append(self, index: ChunkIndex) -> None:
        """Store one chunk index (the writer's only call besides iteration)."""
        ids = tuple(index.message_index_offsets)
        end = index.chunk_start_offset + index.chunk_length
        distances = [index.message_index_offsets[i] - end for i in ids]
        sizes = (index.message_end_time - index.message_start_time, index.chunk_length,
                 index.message_index_length, index.compressed_size, index.uncompressed_size)
        key = (index.compression, ids)
        code = self._lookup.get(key)
        if code is None and len(self._table) <= _U16:
            code = self._lookup[key] = len(self._table)
            self._table.append(key)
        fits = (code is not None and all(0 <= v <= _U32 for v in sizes)
                and all(0 <= d <= _U16 for d in distances)
                and 0 <= index.message_start_time < 1 << 64
                and 0 <= index.chunk_start_offset < 1 << 64)
        if not fits:
            self._whole[self._n] = index
            self._times.extend((0, 0))
            self._sizes.extend((0, 0, 0, 0, 0))
            self._keys.append(0)
        else:
            self._times.extend((index.message_start_time, index.chunk_start_offset))
            self._sizes.extend(sizes)
            self._keys.append(code)
            self._offsets.extend(distances)
        self._n += 1

    def __iter__(self) -> Iterator[ChunkIndex]:
        at = 0
        for k in range(self._n):
            whole = self._whole.get(k)
            if whole is not None:
                yield whole
                continue
            compression, ids = self._table[self._keys[k]]
            start, offset = self._times[2 * k:2 * k + 2]
            span, length, mi_length, compressed, raw = self._sizes[5 * k:5 * k + 5]
            base = offset + length
            offsets = {i: base + d for i, d in zip(ids, self._offsets[at:at + len(ids)])}
            at += len(ids)
            yield ChunkIndex(message_start_time=start, message_end_time=start + span,
                             chunk_start_offset=offset, chunk_length=length,
                             message_index_offsets=offsets, message_index_length=mi_length,
                             compression=compression, compressed_size=compressed,
                             uncompressed_size=raw)

    def nbytes(self) -> int:
        """Bytes held by the arrays [bytes] (excluding the small key table)."""
        return sum(a.itemsize * a.buffer_info()[1] for a in (self._times, self._sizes,
                                                             self._keys, self._offsets))


def install_chunk_index_store(writer: Any) -> bool:
    """Give a fresh mcap ``Writer`` a :class:`ChunkIndexStore` in place of its chunk index list.

    Returns False (and changes nothing) when the writer has no such empty list, e.g. a future
    mcap release that renamed it; the file is the same either way, only memory differs.
    """
    current = getattr(writer, _ATTRIBUTE, None)
    if not isinstance(current, list) or current:
        return False
    setattr(writer, _ATTRIBUTE, ChunkIndexStore())
    return True
