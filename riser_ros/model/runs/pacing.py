"""Step pacing: how many whole solver steps a timer tick runs, and when it publishes (no ROS).

Real-time mode (``realtime_factor`` k > 0): each tick owes the simulator k times the elapsed
clock time [s]; the debt is paid in whole steps of ``dt`` [s] and the fractional remainder is
carried to the next tick, so the simulated time follows the clock exactly on average and never
by wall-clock jitter. At most ``max_catchup_steps`` run per tick; the rest of the debt is dropped
and counted as overrun steps. Every tick publishes.

As-fast-as-possible mode (k = 0): each tick runs the steps up to the next publish boundary
(every ``round(1 / (publish_rate dt))`` steps, at most ``max_catchup_steps`` per tick) and
publishes only on a boundary, so the outputs are the simulator's state at whole multiples of the
publish period of *simulated* time, whatever the wall clock does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Slack [steps] when rounding the owed step count down, against float round-off.
ROUND_SLACK = 1e-6


@dataclass(frozen=True)
class TickPlan:
    """What one tick does: ``steps`` to run [-], ``dropped`` steps of overrun [-], and whether
    it ``publish``-es afterwards."""

    steps: int
    dropped: int
    publish: bool


def steps_per_publish(publish_rate: float, dt: float) -> int:
    """Solver steps in one publish period: round(1 / (publish_rate [Hz] dt [s])), at least 1."""
    if not (math.isfinite(publish_rate) and publish_rate > 0):
        raise ValueError(f"publish rate must be > 0 Hz, got {publish_rate!r}")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be > 0 s, got {dt!r}")
    return max(1, int(round(1.0 / (publish_rate * dt))))


class Pacer:
    """Turns clock readings [ns] into whole solver steps of ``dt`` [s].

    ``realtime_factor`` [-] (0 = as fast as possible), ``max_catchup_steps`` [-] per tick,
    ``publish_rate`` [Hz]. Counters: ``steps`` run since the last :meth:`restart` [-],
    ``dropped_total`` overrun steps [-] since construction.
    """

    def __init__(self, dt: float, realtime_factor: float, max_catchup_steps: int,
                 publish_rate: float) -> None:
        self.dt = float(dt)
        self.configure(realtime_factor, max_catchup_steps, publish_rate)
        self.steps = 0
        self.dropped_total = 0
        self._last_ns: int | None = None
        self._owed = 0.0

    def configure(self, realtime_factor: float, max_catchup_steps: int,
                  publish_rate: float) -> None:
        """Change the pace; the clock reference restarts, so no debt accrues across a change."""
        if not (math.isfinite(realtime_factor) and realtime_factor >= 0):
            raise ValueError(f"realtime factor must be >= 0, got {realtime_factor!r}")
        if int(max_catchup_steps) < 1:
            raise ValueError(f"max_catchup_steps must be >= 1, got {max_catchup_steps!r}")
        self.realtime_factor = float(realtime_factor)
        self.max_catchup_steps = int(max_catchup_steps)
        self.publish_rate = float(publish_rate)
        self.publish_every = steps_per_publish(publish_rate, self.dt)
        self.resync()

    @property
    def as_fast_as_possible(self) -> bool:
        """True when ``realtime_factor`` is 0."""
        return self.realtime_factor == 0.0

    def resync(self) -> None:
        """Forget the clock reference and the carried fraction (after a pause or a change)."""
        self._last_ns = None
        self._owed = 0.0

    def restart(self) -> None:
        """Start counting steps from 0 again (the simulator was reset). The clock reference
        stays: the time a reset takes is owed as any other (bounded by the catch-up limit),
        so that resets, however many, never stop the simulated time."""
        self.steps = 0

    def plan(self, now_ns: int) -> TickPlan:
        """The plan for a tick at clock time ``now_ns`` [ns]; the caller runs ``steps`` steps."""
        if self.as_fast_as_possible:
            to_boundary = self.publish_every - self.steps % self.publish_every
            n = min(to_boundary, self.max_catchup_steps)
            self.steps += n
            return TickPlan(n, 0, self.steps % self.publish_every == 0)
        if self._last_ns is None or now_ns < self._last_ns:
            # first tick, or the clock went backwards (a sim-time source restarted)
            self._last_ns = now_ns
            return TickPlan(0, 0, True)
        elapsed = (now_ns - self._last_ns) * 1e-9
        self._last_ns = now_ns
        self._owed += elapsed * self.realtime_factor / self.dt
        owed = int(math.floor(self._owed + ROUND_SLACK))
        self._owed -= owed
        n = min(owed, self.max_catchup_steps)
        dropped = owed - n
        self.dropped_total += dropped
        self.steps += n
        return TickPlan(n, dropped, True)

    def unrun(self, steps: int) -> None:
        """``steps`` [-] of the last plan were not run (the tick ran out of wall time,
        :mod:`.tick_budget`): taken back from the step count; in real-time mode they are
        dropped and counted as overrun, as the catch-up limit's are; as fast as possible they
        are simply run by the next ticks."""
        steps = int(steps)
        if steps <= 0:
            return
        self.steps -= steps
        if not self.as_fast_as_possible:
            self.dropped_total += steps

    def timer_period(self) -> float:
        """Timer period [s]: 0 (fire as fast as possible) when ``realtime_factor`` is 0, else
        one publish period 1 / publish_rate."""
        return 0.0 if self.as_fast_as_possible else 1.0 / self.publish_rate
