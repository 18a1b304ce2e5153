"""Solver health for /diagnostics: step-time statistics per period and the status message.

Per period (1 / node.diagnostics_rate): the achieved real-time factor (simulated time advanced
over wall time elapsed), the wall time per solver step [us] (mean, p50, p99, max over the
ticks, each tick's time divided by its steps), overrun steps, input ages, rejected inputs by
reason, solver resets and the recording state; with live fatigue, the worst node's damage rate
and predicted life; with the mode monitor, the dominant cross-flow and in-line mode, their
frequencies and the largest RMS A/D with its elevation. Level ERROR when the solver had to reset in the period, WARN on overruns or
rejections in the period, an achieved real-time factor below 0.9 x the target, or a predicted
fatigue life below ``fatigue.warn_life_years``, else OK.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..model.viv import ROWS

STATUS_NAME = "riser_node: solver"
HARDWARE_ID = "riser_ros"


class StepTimer:
    """Collects (wall time [s], steps) per tick and summarises a period."""

    def __init__(self) -> None:
        self._per_step: list[float] = []
        self._tick: list[float] = []
        self._gap_max = 0.0
        self._last_start: float | None = None
        self.steps = 0

    def started(self, now: float) -> None:
        """A tick starts at wall time ``now`` [s] (for the longest interval between ticks)."""
        if self._last_start is not None:
            self._gap_max = max(self._gap_max, now - self._last_start)
        self._last_start = now

    def resync(self) -> None:
        """Forget the previous tick start (after a pause or a timer change)."""
        self._last_start = None

    def add(self, seconds: float, steps: int) -> None:
        """One tick that ran ``steps`` solver steps in ``seconds`` [s] of wall time."""
        if steps > 0:
            self._per_step.append(seconds / steps)
            self._tick.append(seconds)
            self.steps += steps

    def take(self) -> dict[str, float]:
        """Per-step times [us] (mean, p50, p99, max), longest tick [ms], longest interval
        between tick starts [ms], steps and ticks of the period now ending; zeros when no step
        ran."""
        a = np.asarray(self._per_step) * 1e6
        out = {"ticks": float(a.size), "steps": float(self.steps),
               "tick_gap_max_ms": self._gap_max * 1e3}
        self._gap_max = 0.0
        if a.size:
            out.update(mean=float(a.mean()), p50=float(np.percentile(a, 50)),
                       p99=float(np.percentile(a, 99)), max=float(a.max()),
                       tick_max_ms=float(max(self._tick) * 1e3))
        else:
            out.update(mean=0.0, p50=0.0, p99=0.0, max=0.0, tick_max_ms=0.0)
        self._per_step, self._tick, self.steps = [], [], 0
        return out


@dataclass
class Period:
    """Bookkeeping between two diagnostics messages: wall [s] and simulated [s] time at the
    start of the period, overrun steps and solver resets counted so far [-]."""

    wall0: float = field(default_factory=time.monotonic)
    sim0: float = 0.0
    dropped0: int = 0
    resets0: int = 0
    first: bool = True   # the period from start-up (discovery, the first ticks): not paced


class PaceWindow:
    """The achieved real-time factor measured between tick starts, not diagnostics times.

    A tick steps the model up to the clock reading at its start, so the simulated time
    advanced between two tick starts over the wall time between them is the pace, exact up to
    one step; between two diagnostics times it would be off by the ticks that fall on either
    side (a diagnostics period shorter than a tick period holds no tick at all). A window
    runs from the last tick judged to the latest tick; when no tick has come for
    ``stall_after`` [s] the window ends now instead, so a stalled node still shows its pace.
    """

    def __init__(self) -> None:
        self._mark: tuple[float, float] | None = None    # (wall [s], simulated [s])
        self._last: tuple[float, float] | None = None

    def tick(self, wall: float, sim_time: float) -> None:
        """A tick that started at wall time ``wall`` [s] left the model at ``sim_time`` [s]."""
        self._last = (wall, sim_time)
        if self._mark is None:
            self._mark = self._last

    def restart(self) -> None:
        """Forget the window (a pause, a change of pace): the next tick starts a new one."""
        self._mark = self._last = None

    def take(self, now: float, sim_time: float, stall_after: float) -> float | None:
        """The real-time factor [-] of the window ending now (wall ``now`` [s], the model at
        ``sim_time`` [s]), or None when it spans no time yet; the next window starts there."""
        if self._mark is None or self._last is None:
            return None
        end = self._last if now - self._last[0] <= stall_after else (now, sim_time)
        span = end[0] - self._mark[0]
        if span <= 0.0:
            return None
        rtf = (end[1] - self._mark[1]) / span
        self._mark = end
        return rtf


def level_of(resets: int, overruns: int, rejections: int) -> bytes:
    """ERROR if the solver reset in the period, WARN on overruns or rejections, else OK."""
    if resets:
        return DiagnosticStatus.ERROR
    if overruns or rejections:
        return DiagnosticStatus.WARN
    return DiagnosticStatus.OK


#: /diagnostics goes WARN when the achieved real-time factor of a period is below this share of
#: the target (realtime_factor > 0).
PACE_TOLERANCE = 0.9


def check_pace(level: bytes, text: str, achieved: float, target: float) -> tuple[bytes, str]:
    """WARN (unless already ERROR) when the achieved real-time factor [-] of the period is below
    PACE_TOLERANCE x the target [-] (none for target 0, as fast as possible)."""
    if target <= 0.0 or achieved >= PACE_TOLERANCE * target:
        return level, text
    return _warn(level, text, f"real-time factor {achieved:.3g} below {PACE_TOLERANCE:g} x "
                              f"the target {target:g}")


def _warn(level: bytes, text: str, why: str) -> tuple[bytes, str]:
    """At least WARN (ERROR stays), with ``why`` added to the summary text."""
    if level != DiagnosticStatus.ERROR:
        level = DiagnosticStatus.WARN
    return level, why if text == "ok" else f"{text}; {why}"


def add_fatigue(values: dict, level: bytes, text: str, state, elevation: np.ndarray,
                warn_life_years: float) -> tuple[bytes, str]:
    """Add the worst node's fatigue (a :class:`~riser_ros.model.fatigue.monitor.FatigueState`)
    to ``values``; WARN (unless already ERROR) when its life [year] is below warn_life_years.
    Returns the level and the summary text."""
    j = state.worst_node
    life = state.worst_life_years
    values.update({"fatigue worst node": j, "fatigue worst elevation [m]": float(elevation[j]),
                   "fatigue worst hot spot [deg]": float(state.angle_deg[j]),
                   "fatigue damage rate [1/year]": float(state.rate_per_year[j]),
                   "fatigue damage since start": float(state.damage[j]),
                   "fatigue life [year]": life})
    if life >= warn_life_years:
        return level, text
    return _warn(level, text, f"fatigue life {life:.3g} years at z = {float(elevation[j]):.4g}"
                              f" m, below {warn_life_years:g}")


def add_viv(values: dict, state) -> None:
    """Add the mode monitor's last update (a :class:`~riser_ros.model.viv.monitor.VivState`)
    to ``values``: per direction the dominant mode, its frequency [Hz], the largest RMS A/D
    and that node's elevation [m]; and the simulated time the window spans [s]."""
    for name in ROWS:
        row = state.row(name)
        values.update({f"viv {name} mode": row["mode"],
                       f"viv {name} frequency [Hz]": row["frequency_hz"],
                       f"viv {name} max RMS A/D": row["rms_a_over_d"],
                       f"viv {name} max RMS elevation [m]": row["elevation_m"]})
    values["viv window [s]"] = state.span_s


def add_callback_faults(values: dict, level: bytes, text: str, period: dict[str, int],
                        total: dict[str, int], last: str | None) -> tuple[bytes, str]:
    """Add the callback exceptions (:mod:`.callback_faults`) to ``values``: in the period,
    totals per kind and the last one; WARN (unless already ERROR) when any came in the
    period. Returns the level and the summary text."""
    n = sum(period.values())
    values["callback errors in period"] = n
    for kind, count in total.items():
        values[f"callback errors {kind}"] = count
    values["last callback error"] = last or "none"
    if not n:
        return level, text
    return _warn(level, text, f"{n} callback errors (the last: {last})")


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def status_array(stamp, level: bytes, message: str, values: dict) -> DiagnosticArray:
    """A DiagnosticArray holding one status with ``values`` as key/value strings."""
    st = DiagnosticStatus(level=level, name=STATUS_NAME, message=message,
                          hardware_id=HARDWARE_ID)
    st.values = [KeyValue(key=k, value=_fmt(v)) for k, v in values.items()]
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    arr.status = [st]
    return arr


def summary_message(level: bytes, resets: int, overruns: int, rejections: int,
                    reset_cause: str | None = None) -> str:
    """A one-line summary for the status message; ``reset_cause``: why the solver was last
    reset (a non-finite or an implausible state)."""
    if level == DiagnosticStatus.ERROR:
        cause = reset_cause or "solver state became non-finite"
        return f"{cause}: reset to static ({resets}x in the period)"
    parts = []
    if overruns:
        parts.append(f"{overruns} overrun steps dropped")
    if rejections:
        parts.append(f"{rejections} inputs rejected")
    return "; ".join(parts) if parts else "ok"
