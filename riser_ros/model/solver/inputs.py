"""Inputs of a simulation: validated numbers and linear ramps (currents: current_field.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np


class InputError(ValueError):
    """An input rejected before it reached the state; ``reason`` is the rejection reason
    (one of :data:`~riser_ros.model.solver.input_guard.REASONS`)."""

    def __init__(self, text: str, reason: str = "invalid") -> None:
        super().__init__(text)
        self.reason = reason


@dataclass
class Ramp:
    """A linear ramp of an input from ``start`` to ``end`` over [t0, t1] [s]."""

    t0: float
    t1: float
    start: np.ndarray | float
    end: np.ndarray | float

    def value(self, t: float):
        """The ramped value at time t [s] (held at the ends)."""
        s = min(max((t - self.t0) / (self.t1 - self.t0), 0.0), 1.0)
        return self.start + (self.end - self.start) * s

    def rate(self):
        """d(value)/dt during the ramp [unit/s]."""
        return (self.end - self.start) / (self.t1 - self.t0)


def finite_number(value: float, name: str,
                  error: Callable[[str], ValueError] = InputError) -> float:
    """``value`` as a finite float [unit of the value], or ``error(text)`` naming ``name``:
    for a value that is not a number (a bool or a string is not), or that is NaN or infinite
    (then the error's ``reason`` is ``non_finite``). The one finiteness check of the package's
    inputs, configuration and schedules."""
    if isinstance(value, (bool, str, bytes)):
        raise error(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise error(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        exc = error(f"{name} is not finite: {v!r}")
        exc.reason = "non_finite"  # type: ignore[attr-defined]
        raise exc
    return v
