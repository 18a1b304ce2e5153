"""Whole ticks: what salvage and repair keep of a run that was cut or damaged (no ROS).

A tick's sample (/clock, displacements, bending moments, tension, the marker, and the fatigue
update when one is due: the ``per_tick`` topics of :mod:`.run_format`) is written as one unit,
so in file order its messages are contiguous and share one log time. MCAP chunks close by
size, not by tick: the chunk a file was cut in, or a damaged chunk stepped over, can take
half a tick with it. :class:`WholeTicks` filters recovered messages in file order so that a
run holds whole ticks only:

- a group is a run of consecutive tick-topic messages of one log time, no topic twice; it is
  whole once any other message follows it;
- the group just before a discontinuity (the cut at the end of an unfinished file, a damaged
  chunk stepped over) is dropped, and so is the group just after a damaged chunk when it is
  the first thing there: either may have lost messages to the discontinuity (which messages
  a tick has is not known in advance: fatigue comes in some ticks only, and other per-tick
  topics may be added), so such a group is dropped even when it looks complete. That loses at
  most one whole tick on either side of a discontinuity, never keeps half of one.
"""

from __future__ import annotations

from typing import Any

from . import run_format as rf

__all__ = ["WholeTicks", "tick_topic"]

_RELATIVE = frozenset(t.name for t in rf.TICK_TOPICS if not t.name.startswith("/"))
_ABSOLUTE = frozenset(t.name for t in rf.TICK_TOPICS if t.name.startswith("/"))


def tick_topic(recorded: str) -> bool:
    """Whether a recorded (fully qualified) topic name is a per-tick topic of the table."""
    return recorded in _ABSOLUTE or recorded.rsplit("/", 1)[-1] in _RELATIVE


class WholeTicks:
    """Feed recovered items in file order (:meth:`feed`), mark discontinuities
    (:meth:`discontinuity`), then :meth:`end`; each returns the items to keep, in order.
    ``dropped`` counts the items dropped [-]."""

    def __init__(self) -> None:
        self._held: list[Any] = []
        self._topics: set[str] = set()
        self._time: int | None = None
        self._tainted = False          # the held group began right after a discontinuity
        self._after_break = False      # nothing seen since the last discontinuity
        self.dropped = 0

    def _release(self) -> list[Any]:
        held, tainted = self._held, self._tainted
        self._held, self._topics, self._time, self._tainted = [], set(), None, False
        if tainted:
            self.dropped += len(held)
            return []
        return held

    def feed(self, item: Any, topic: str, log_time: int) -> list[Any]:
        """One recovered message (``item``: whatever the caller keeps) on the recorded
        ``topic`` at ``log_time`` [ns]."""
        after_break, self._after_break = self._after_break, False
        if not tick_topic(topic):
            return self._release() + [item]
        if self._held and log_time == self._time and topic not in self._topics:
            self._held.append(item)
            self._topics.add(topic)
            return []
        out = self._release()
        self._held, self._topics, self._time = [item], {topic}, log_time
        self._tainted = after_break
        return out

    def discontinuity(self) -> None:
        """Messages may be missing here (a damaged chunk was stepped over)."""
        self.dropped += len(self._held)
        self._held, self._topics, self._time, self._tainted = [], set(), None, False
        self._after_break = True

    def end(self, cut: bool) -> list[Any]:
        """The end of the file: ``cut`` if it was not finished (the last group may be
        partial, and is dropped)."""
        if cut:
            self.discontinuity()
            return []
        return self._release()
