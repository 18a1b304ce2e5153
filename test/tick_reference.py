"""Test support (no tests here): the messages of a cut MCAP, and its whole ticks, computed
independently of riser_ros' salvage with mcap's own reader.

A tick's sample is /clock, displacements, bending_moments, tension, riser_marker and, when
one is due, fatigue and viv_state, written one after another with one log time
(docs/interfaces.md).
"""

from __future__ import annotations

import contextlib

from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

#: The topics of a tick (last name component), the ones of every tick first.
EVERY_TICK = ("clock", "displacements", "bending_moments", "tension", "riser_marker")
TICK = EVERY_TICK + ("fatigue", "viv_state")


def short(topic: str) -> str:
    return topic.rsplit("/", 1)[-1]


def complete_chunk_messages(path) -> list[tuple[str, int, bytes]]:
    """(topic, log time [ns], data) of every message in the complete chunks of a (possibly
    cut) MCAP (a path or a binary stream), in file order, by mcap's stream reader: records
    until the cut one."""
    out, topics = [], {}
    with (open(path, "rb") if not hasattr(path, "read") else contextlib.nullcontext(path)) as f:
        try:
            for record in StreamReader(f, skip_magic=False).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    out.append((topics[record.channel_id], record.log_time, record.data))
        except Exception:  # noqa: BLE001 - the cut: a short read in the last record
            pass
    return out


def without_last_tick(messages: list[tuple]) -> list[tuple]:
    """``messages`` (topic first, log time second) less the tick they end with, if they end
    with one: the trailing run of tick-topic messages of one log time, each topic once."""
    end = len(messages)
    seen: set[str] = set()
    while end and short(messages[end - 1][0]) in TICK \
            and messages[end - 1][1] == messages[-1][1] \
            and short(messages[end - 1][0]) not in seen:
        seen.add(short(messages[end - 1][0]))
        end -= 1
    return messages[:end]


def without_first_tick(messages: list[tuple]) -> list[tuple]:
    """``messages`` less the tick they begin with, if they begin with one (the leading run of
    tick-topic messages of one log time, each topic once)."""
    start = 0
    seen: set[str] = set()
    while start < len(messages) and short(messages[start][0]) in TICK \
            and messages[start][1] == messages[0][1] \
            and short(messages[start][0]) not in seen:
        seen.add(short(messages[start][0]))
        start += 1
    return messages[start:]


def tick_counts(messages: list[tuple]) -> dict[str, int]:
    """Messages per tick topic (short names)."""
    counts = dict.fromkeys(TICK, 0)
    for m in messages:
        if short(m[0]) in counts:
            counts[short(m[0])] += 1
    return counts


def whole(messages: list[tuple]) -> bool:
    """Every log time that has a tick message has all of EVERY_TICK, once each."""
    by_time: dict[int, list[str]] = {}
    for m in messages:
        if short(m[0]) in TICK:
            by_time.setdefault(m[1], []).append(short(m[0]))
    return all(sorted(t for t in v if t in EVERY_TICK) == sorted(EVERY_TICK)
               and len(v) == len(set(v)) for v in by_time.values())
