"""A tick's work bounded in wall time: the steps of one timer tick run in slices (no ROS).

A tick owes the model some whole steps (:mod:`.pacing`); with a large real-time factor and
catch-up limit that can be seconds of work, during which the node answers nothing (not even
the request that would undo it). :func:`run_within` runs the owed steps in slices and stops
once the tick has used its wall-time budget (one timer period); the caller counts the steps it
did not run as overrun (:meth:`~.pacing.Pacer.unrun`). The first slice is small; each next one
is sized from the time per step measured so far to take half of the budget left, so a tick
ends within about one step of its budget plus one slice.
"""

from __future__ import annotations

import time
from typing import Callable

__all__ = ["run_within", "FIRST_SLICE"]

#: Steps of the first slice of a tick [-] (then sized from the measured time per step).
FIRST_SLICE = 64


def run_within(step: Callable[[int], None], n: int, budget_s: float,
               clock: Callable[[], float] = time.perf_counter) -> int:
    """Run ``step(k)`` for ``n`` steps in all, in slices, until they are done or ``budget_s``
    [s] of wall time (``clock`` [s]) has passed; returns the steps run [-] (at least one slice
    when n > 0). Exceptions of ``step`` propagate."""
    n = int(n)
    if n <= 0:
        return 0
    t0 = clock()
    done = 0
    chunk = min(n, FIRST_SLICE)
    while True:
        step(chunk)
        done += chunk
        elapsed = clock() - t0
        if done >= n or elapsed >= budget_s:
            return done
        per_step = elapsed / done
        left = budget_s - elapsed
        chunk = min(n - done, max(1, int(0.5 * left / per_step) if per_step > 0 else n - done))
