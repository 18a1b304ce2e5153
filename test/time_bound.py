"""A wall-time bound on a call in the test process (SIGALRM): the fuzzers' guard against a
hang. Not a timed assertion: the bound is far above the call's cost, and exceeding it means
the call never answered."""

from __future__ import annotations

import contextlib
import signal


class Hung(BaseException):
    """Raised by the alarm: the call exceeded its bound (a BaseException, so that no
    ``except Exception`` of the code under test swallows it)."""


@contextlib.contextmanager
def time_bound(seconds: float):
    """Raise :class:`Hung` in the main thread if the block runs longer than ``seconds`` [s]."""
    def alarm(signum, frame):
        raise Hung(f"no answer within {seconds} s")
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
