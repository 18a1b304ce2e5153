"""Scripted input schedules (steps and ramps of current, flow and vessel offset), from YAML; no ROS.

A channel is a list of events ``(t [s], target, ramp [s])``: from time t the value goes
linearly from where it was at t to the target over ``ramp`` seconds (0 = a step), then holds.
Before the first event a channel has no value (nothing is published; the node keeps its own
input). A ramp in the first event starts from zero. Currents ramp as vectors (c_x, c_y) [m/s],
as the simulator's own current ramps do. With ``loop``, the schedule restarts every ``period``
seconds (default: the end of the last event).

The YAML (config/scenario.yaml)::

    rate: 10.0                  # [Hz] publish rate
    loop: false
    period: 0.0                 # [s] loop period, 0 = end of the last event
    current:                    # speed [m/s], direction [deg from +x], t and ramp [s]
      - {t: 0.0, speed: 0.5, direction: 0.0}
      - {t: 20.0, speed: 0.8, direction: 30.0, ramp: 5.0}
    flow:                       # rate [m^3/s]
      - {t: 10.0, rate: 0.002, ramp: 5.0}
    vessel_offset:              # mean top offset x, y [m]
      - {t: 30.0, x: 0.5, y: 0.0, ramp: 10.0}
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..bounded_yaml import load_file
from ..config_fields import ConfigError
from ..loads.hydrodynamics import check_current_speed
from ..solver.inputs import finite_number


@dataclass(frozen=True)
class Event:
    """From time ``t`` [s], go to ``target`` (a tuple, unit of the channel) over ``ramp`` [s]."""

    t: float
    target: tuple[float, ...]
    ramp: float = 0.0


class Channel:
    """A piecewise-linear schedule of one input; :meth:`value` at a time [s]."""

    def __init__(self, events: Sequence[Event]) -> None:
        for ev in events:
            if finite_number(ev.t, "event time") < 0:
                raise ValueError(f"event time must be >= 0, got {ev.t!r}")
            if finite_number(ev.ramp, "ramp") < 0:
                raise ValueError(f"ramp must be >= 0, got {ev.ramp!r}")
        self.events = sorted(events, key=lambda e: e.t)
        if len({len(e.target) for e in self.events}) > 1:
            raise ValueError("all events of a channel need targets of the same size")
        self._starts: list[tuple[float, ...]] = []
        prev: tuple[float, ...] | None = None
        for i, ev in enumerate(self.events):
            if prev is None:
                start = tuple(0.0 for _ in ev.target) if ev.ramp > 0 else ev.target
            else:
                start = self._segment(i - 1, ev.t)
            self._starts.append(start)
            prev = start

    @property
    def end_time(self) -> float:
        """Time [s] at which the last event's ramp ends (0 for an empty channel)."""
        return max((e.t + e.ramp for e in self.events), default=0.0)

    def _segment(self, i: int, t: float) -> tuple[float, ...]:
        ev, start = self.events[i], self._starts[i]
        s = 1.0 if ev.ramp <= 0 else min(max((t - ev.t) / ev.ramp, 0.0), 1.0)
        return tuple(a + (b - a) * s for a, b in zip(start, ev.target))

    def value(self, t: float) -> tuple[float, ...] | None:
        """The value at time ``t`` [s], or None before the first event."""
        i = -1
        for k, ev in enumerate(self.events):
            if ev.t <= t:
                i = k
            else:
                break
        return None if i < 0 else self._segment(i, t)


def current_vector(speed: float, direction_deg: float) -> tuple[float, float]:
    """(c_x, c_y) [m/s] of ``speed`` [m/s] towards ``direction_deg`` [deg from +x]."""
    th = math.radians(direction_deg)
    return speed * math.cos(th), speed * math.sin(th)


@dataclass(frozen=True)
class Scenario:
    """A current channel (c_x, c_y) [m/s], a flow channel (rate,) [m^3/s] and a vessel offset
    channel (x, y) [m], published at ``rate`` [Hz]; with ``loop`` repeated every ``period``
    [s]."""

    current: Channel
    flow: Channel
    rate: float = 10.0
    loop: bool = False
    period: float = 0.0
    vessel_offset: Channel = field(default_factory=lambda: Channel([]))

    @property
    def cycle(self) -> float:
        """Loop period [s]: ``period`` if set, else the end of the last event."""
        return self.period if self.period > 0 else max(self.current.end_time,
                                                       self.flow.end_time,
                                                       self.vessel_offset.end_time)

    def _local(self, t: float) -> float:
        return math.fmod(t, self.cycle) if self.loop and self.cycle > 0 else t

    def offset_at(self, t: float) -> tuple[float, float] | None:
        """The vessel offset (x, y) [m] at time ``t`` [s], or None before its first event."""
        o = self.vessel_offset.value(self._local(t))
        return None if o is None else (o[0], o[1])

    def at(self, t: float) -> tuple[tuple[float, float] | None, float | None]:
        """(current (c_x, c_y) [m/s] or None, flow rate [m^3/s] or None) at time ``t`` [s]."""
        t = self._local(t)
        c = self.current.value(t)
        q = self.flow.value(t)
        return (None if c is None else (c[0], c[1])), (None if q is None else q[0])


def _events(items: Any, keys: tuple[str, ...], name: str) -> list[Event]:
    if items is None:
        return []
    if not isinstance(items, list):
        raise ValueError(f"{name}: expected a list of events")
    out = []
    for i, item in enumerate(items):
        where = f"{name}[{i}]"
        if not isinstance(item, Mapping):
            raise ValueError(f"{where}: expected a mapping such as {{t: 0.0, ...}}")
        unknown = set(item) - {"t", "ramp", *keys}
        if unknown:
            raise ValueError(f"{where}: unknown keys {sorted(unknown)}")
        t = finite_number(item.get("t", 0.0), f"{where}.t")
        ramp = finite_number(item.get("ramp", 0.0), f"{where}.ramp")
        if keys == ("speed", "direction"):
            speed = finite_number(item.get("speed"), f"{where}.speed")
            check_current_speed(speed, where)
            target = current_vector(speed, finite_number(item.get("direction", 0.0),
                                                         f"{where}.direction"))
        elif keys == ("x", "y"):
            target = (finite_number(item.get("x", 0.0), f"{where}.x"),
                      finite_number(item.get("y", 0.0), f"{where}.y"))
        else:
            target = (finite_number(item.get("rate"), f"{where}.rate"),)
        if t < 0 or ramp < 0:
            raise ValueError(f"{where}: t and ramp must be >= 0")
        out.append(Event(t, target, ramp))
    return out


def scenario_from_dict(data: Mapping[str, Any]) -> Scenario:
    """A :class:`Scenario` from the parsed YAML; ValueError naming the bad entry."""
    if not isinstance(data, Mapping):
        raise ValueError("scenario: expected a mapping")
    unknown = set(data) - {"rate", "loop", "period", "current", "flow", "vessel_offset"}
    if unknown:
        raise ValueError(f"scenario: unknown keys {sorted(unknown)}")
    rate = finite_number(data.get("rate", 10.0), "rate")
    period = finite_number(data.get("period", 0.0), "period")
    if rate <= 0 or period < 0:
        raise ValueError("scenario: rate must be > 0 Hz and period >= 0 s")
    loop = data.get("loop", False)
    if not isinstance(loop, bool):
        raise ValueError(f"loop must be true or false, got {loop!r}")
    return Scenario(Channel(_events(data.get("current"), ("speed", "direction"), "current")),
                    Channel(_events(data.get("flow"), ("rate",), "flow")), rate, loop, period,
                    Channel(_events(data.get("vessel_offset"), ("x", "y"), "vessel_offset")))


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario YAML file (see the module docstring)."""
    data = load_file(path, "scenario file")
    if data is None:
        raise ConfigError(f"{path}: empty scenario file")
    return scenario_from_dict(data)
