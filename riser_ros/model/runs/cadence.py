"""The cadence of a live monitor: an update every ``period`` of simulated time.

The live monitors (fatigue, VIV state) are fed every output sample and update on the first
sample at or after each multiple of their period from the start; ``riser replay`` recomputes
their updates at the recorded ticks, so the rule is one object. No ROS here.
"""

from __future__ import annotations

__all__ = ["TIME_SLACK", "Cadence"]

#: Slack when comparing a simulated time with the next update time [s] (well below a step).
TIME_SLACK = 1e-9


class Cadence:
    """Updates every ``period`` [s] of simulated time from ``start`` [s] on."""

    def __init__(self, period: float, start: float = 0.0) -> None:
        self.period = float(period)
        self._next = float(start)

    def due(self, time: float) -> bool:
        """Whether an update is due at simulated time ``time`` [s]."""
        return time >= self._next - TIME_SLACK

    def advance(self, time: float) -> None:
        """An update was made at ``time`` [s]: the next is the first multiple of the period
        after it."""
        while self._next <= time + TIME_SLACK:
            self._next += self.period
