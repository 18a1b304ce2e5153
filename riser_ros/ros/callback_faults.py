"""Exceptions raised in callbacks: logged, counted by kind, never the end of the node.

Anyone on the ROS domain can send the node a message, a service request or a parameter
request; none of them may end it. Every callback the node registers (parameter callbacks,
services, subscriptions, timers) runs through :meth:`CallbackFaults.guard`: an exception is
logged (one line, throttled per kind), counted by the callback's kind and turned into a
refusal where the callback owes an answer (a service response with ``success`` false, a
parameter result with ``successful`` false). What still escapes an executor's ``spin_once``
(rclpy's own callbacks) is counted as ``executor`` by the spin loop (:mod:`.shutdown`).
/diagnostics reports the counts (:mod:`.diagnostics`).

An exception while the context is shutting down (a signal in the middle of a callback) is
not a fault: it is raised on, and the spin ends as before.
"""

from __future__ import annotations

import time
from typing import Any, Callable

__all__ = ["KINDS", "CallbackFaults"]

#: Kinds of callback whose exceptions are counted: the parameter service and the node's
#: parameter callbacks, its services, subscriptions and timers, and whatever else escapes an
#: executor's spin_once.
KINDS = ("parameter", "service", "subscription", "timer", "executor")

#: Shortest interval [s] between two logged faults of one kind.
LOG_THROTTLE = 2.0


def describe(exc: BaseException) -> str:
    """``Type: message`` of an exception on one line [-]."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class CallbackFaults:
    """Counts of callback exceptions per kind (``total`` since start, ``period`` since the
    last :meth:`take_period`) and the last one's text; ``logger`` (an rclpy logger, or any
    object with ``error(text)``) gets one line per fault, at most one per kind every
    :data:`LOG_THROTTLE` seconds; ``context_ok`` tells whether the context still runs."""

    def __init__(self, logger: Any, context_ok: Callable[[], bool] = lambda: True) -> None:
        self._logger = logger
        self._context_ok = context_ok
        self.total = dict.fromkeys(KINDS, 0)
        self.period = dict.fromkeys(KINDS, 0)
        self.last: str | None = None
        self._logged: dict[str, float] = {}

    def record(self, kind: str, exc: BaseException, where: str = "") -> None:
        """Count one exception of a ``kind`` callback (one of :data:`KINDS`) and log it."""
        kind = kind if kind in KINDS else "executor"
        self.total[kind] += 1
        self.period[kind] += 1
        self.last = f"{kind}{' ' + where if where else ''}: {describe(exc)}"
        now = time.monotonic()
        if now - self._logged.get(kind, -LOG_THROTTLE) >= LOG_THROTTLE:
            self._logged[kind] = now
            self._logger.error(f"callback error ({self.last}); the node keeps running "
                               f"({self.total[kind]} {kind} errors so far)")

    def take_period(self) -> dict[str, int]:
        """The counts of the period now ending (and start a new period)."""
        out = dict(self.period)
        self.period = dict.fromkeys(KINDS, 0)
        return out

    def guard(self, kind: str, fn: Callable[..., Any], where: str = "",
              refuse: Callable[..., Any] | None = None) -> Callable[..., Any]:
        """``fn`` wrapped so that an exception (but not one during shutdown) is recorded
        under ``kind``; the wrapper then returns ``refuse(exc, *args)`` (None without)."""
        def guarded(*args: Any) -> Any:
            try:
                return fn(*args)
            except Exception as exc:  # noqa: BLE001 - no callback may end the node
                if not self._context_ok():
                    raise
                self.record(kind, exc, where)
                return None if refuse is None else refuse(exc, *args)
        guarded.__name__ = getattr(fn, "__name__", "callback")
        guarded.__doc__ = getattr(fn, "__doc__", None)
        return guarded


def refuse_service(exc: BaseException, request: Any, response: Any) -> Any:
    """A std_srvs Trigger/SetBool response refusing the request for ``exc``."""
    response.success = False
    response.message = f"refused: {describe(exc)}"
    return response
