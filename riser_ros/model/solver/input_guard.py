"""Input rejection: reasons, counters, and the mapping from the core's errors (no ROS).

A rejected input never reaches the state: the node keeps its last good input, counts the
rejection under a reason and reports the counts in /diagnostics (totals and the last period).
"""

from __future__ import annotations

from typing import Callable

from ..structure.effective_tension import TensionError
from ..structure.riser import DivergenceError

#: Rejection reasons: NaN/inf; wrong size or layout; current speed beyond the largest accepted;
#: internal flow at or beyond divergence; effective tension not positive somewhere; a top
#: (vessel) offset beyond top.max_offset; a top tension beyond the wall's limit; any other
#: input the core refuses; a static state under the input that is itself implausible (beyond
#: yield, or a displacement beyond the riser's length: :mod:`.static_admission`); a current
#: profile of more than current.max_profile_points rows.
REASONS = ("non_finite", "wrong_size", "absurd_current", "divergence", "tension",
           "absurd_offset", "absurd_tension", "invalid", "implausible_static_state",
           "too_many_points")


def reason_of(exc: BaseException) -> str:
    """The rejection reason for an exception raised on an input [-]."""
    explicit = getattr(exc, "reason", None)
    if explicit in REASONS:
        return explicit
    if isinstance(exc, DivergenceError):
        return "divergence"
    if isinstance(exc, TensionError):
        return "tension"
    return "invalid"


class RejectionCounter:
    """Counts of rejected inputs per reason: ``total`` since start, ``period`` since the last
    :meth:`take_period`."""

    def __init__(self) -> None:
        self.total = dict.fromkeys(REASONS, 0)
        self.period = dict.fromkeys(REASONS, 0)

    def count(self, reason: str) -> None:
        """Count one rejection for ``reason`` (one of :data:`REASONS`, else "invalid")."""
        reason = reason if reason in REASONS else "invalid"
        self.total[reason] += 1
        self.period[reason] += 1

    def take_period(self) -> dict[str, int]:
        """The counts of the period now ending (and start a new period)."""
        out = dict(self.period)
        self.period = dict.fromkeys(REASONS, 0)
        return out


def guarded(apply: Callable[[], None], on_reject: Callable[[str, str], None]) -> bool:
    """Run ``apply``; a ValueError becomes ``on_reject(reason, text)``. True if applied."""
    try:
        apply()
    except ValueError as exc:
        on_reject(reason_of(exc), str(exc))
        return False
    return True
