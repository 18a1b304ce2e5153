"""Wall-clock pacing of an offline run or a replay, so that a person can watch it live."""

from __future__ import annotations

import math
import time

__all__ = ["WallPace"]


class WallPace:
    """Hold a caller to ``factor`` x the wall clock: :meth:`wait` ``(t)`` returns once the
    wall time since the first call is (t - t_first) / factor [s]. ``factor`` [-] > 0, or 0 for
    no pacing (as fast as possible, as ``node.realtime_factor`` 0). The schedule is fixed at
    the first call: a call that comes late does not wait, so a caller that fell behind (a slow
    step, a loaded machine) runs unpaced until it is back on schedule."""

    def __init__(self, factor: float) -> None:
        factor = float(factor)
        if not (math.isfinite(factor) and factor >= 0):
            raise ValueError(f"real-time factor must be finite and >= 0, got {factor}")
        self.factor = factor
        self._t0: float | None = None
        self._wall0 = 0.0

    def wait(self, t: float) -> float:
        """Sleep until simulated (or log) time ``t`` [s] is due; the time slept [s]."""
        if self.factor == 0:
            return 0.0
        now = time.monotonic()
        if self._t0 is None:
            self._t0, self._wall0 = float(t), now
            return 0.0
        delay = self._wall0 + (float(t) - self._t0) / self.factor - now
        if delay > 0:
            time.sleep(delay)
            return delay
        return 0.0
