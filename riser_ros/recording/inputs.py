"""The run format's input messages as solver inputs: checks and application (no ROS).

One path for the live node (fields of a received rclpy message, :mod:`riser_ros.ros.messages`)
and for replay (fields decoded from the recorded CDR bytes, :func:`decode_input`), so a
recording replays with the decisions the node took. An input is a tuple of message fields:

- ``current`` (geometry_msgs/Vector3Stamped): (x, y, z) [m/s]; z is ignored but must be finite;
- ``current_profile`` (std_msgs/Float64MultiArray): (data from ``data_offset`` on, ((size,
  stride), ...) of ``layout.dim``), a K x 3 table z [m], c_x, c_y [m/s];
- ``flow_rate`` [m^3/s] and ``top_tension`` [N] (std_msgs/Float64): the ``data`` value;
- ``vessel_offset`` (geometry_msgs/Vector3Stamped): (x, y, z) [m], the mean offset of the top
  pin, reached over ``top.ramp_time``; z is ignored but must be finite.

A bad input raises :class:`RejectedInput` (a layout that is not K x 3) or the core's error
(non-finite values, a current beyond the speed limit, divergence, slack tension, an offset
beyond ``top.max_offset``); each maps
to a reason of :data:`riser_ros.model.solver.input_guard.REASONS` by ``reason_of``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..model.loads import CurrentField
from ..model.solver import finite_number
from .cdr import decode_float64, decode_multiarray, decode_vector3_stamped

__all__ = ["RejectedInput", "INPUT_TOPICS", "current_vector", "current_profile",
           "apply_input", "decode_input"]

INPUT_TOPICS = ("current", "current_profile", "flow_rate", "top_tension", "vessel_offset")


class RejectedInput(ValueError):
    """An input message refused before the solver; ``reason`` is a short key."""

    def __init__(self, reason: str, text: str) -> None:
        super().__init__(text)
        self.reason = reason


def current_vector(x: float, y: float, z: float) -> tuple[float, float]:
    """(c_x, c_y) [m/s] of a current vector; z is ignored but must be finite (the core checks
    c_x, c_y and the speed limit when the current is applied)."""
    finite_number(z, "current z")
    return float(x), float(y)


def current_profile(data: Sequence[float], dims: Sequence[tuple[int, int]],
                    max_points: int | None = None) -> np.ndarray:
    """The K x 3 (z [m], c_x [m/s], c_y [m/s]) table of a current_profile. With dims (size,
    stride) it must be two dimensions (K, 3) matching the data; without, the data length must
    be a positive multiple of 3 (the core checks the values when the profile is applied). More
    than ``max_points`` rows (``current.max_profile_points``) is refused, reason
    ``too_many_points``, before anything is converted."""
    n = len(data)
    if max_points is not None and n > 3 * max_points:
        raise RejectedInput("too_many_points", f"current_profile of {n} values ({n / 3:.0f} "
                            f"points) beyond current.max_profile_points = {max_points}")
    if dims:
        if len(dims) != 2 or dims[1][0] != 3:
            shape = "x".join(str(size) for size, _ in dims)
            raise RejectedInput("wrong_size", f"current_profile layout {shape}: expected K x 3")
        (k, stride0), (_, stride1) = dims
        if k * 3 != n or stride0 not in (0, 3 * k) or stride1 not in (0, 3):
            raise RejectedInput("wrong_size", f"current_profile layout {k} x 3 (strides "
                                f"{stride0}, {stride1}) does not match {n} values")
    if n == 0 or n % 3:
        raise RejectedInput("wrong_size", f"current_profile of {n} values is not K x 3")
    return np.asarray(data, dtype=float).reshape(-1, 3)


def apply_input(sim, topic: str, value: Any, band: tuple[float, float] | None = None,
                flow_ramp_time: float | None = None, profile_interpolation: str | None = None,
                offset_ramp_time: float | None = None) -> None:
    """Apply one input (fields as in the module docstring) to a Simulator as the node does:
    ``current`` over the band (z_min, z_max) [m], ``current_profile`` read by
    ``profile_interpolation`` (linear | bins), ``flow_rate`` reached over ``flow_ramp_time``
    [s], ``top_tension``, ``vessel_offset`` reached over ``offset_ramp_time`` [s] (each None:
    the simulator's config, current.z_min/z_max, current.profile_interpolation,
    flow.ramp_time, top.ramp_time; the node passes its live runtime parameters). Raises
    :class:`RejectedInput` or the core's ValueError; the simulator is then unchanged."""
    length = float(sim.riser.z[-1])
    c = sim.config.current
    if topic == "current":
        cx, cy = current_vector(*value)
        z_min, z_max = band if band is not None else (c.z_min, c.z_max)
        sim.set_current(CurrentField.band(length, cx, cy, z_min, z_max))
    elif topic == "current_profile":
        how = c.profile_interpolation if profile_interpolation is None else profile_interpolation
        table = current_profile(*value, max_points=c.max_profile_points)
        sim.set_current(CurrentField.profile(length, table, how))
    elif topic == "flow_rate":
        sim.set_flow_rate(value, ramp_time=flow_ramp_time)
    elif topic == "top_tension":
        sim.set_top_tension(value)
    elif topic == "vessel_offset":
        x, y, z = value
        finite_number(z, "vessel_offset z")
        sim.set_top_offset(x, y, offset_ramp_time)
    else:
        raise ValueError(f"{topic!r} is not an input topic")


def decode_input(topic: str, data: bytes) -> Any:
    """The fields of a recorded input payload (CDR bytes of ``topic``'s type); CdrError (a
    ValueError) for a malformed payload."""
    if topic in ("current", "vessel_offset"):
        return decode_vector3_stamped(data)[:3]
    if topic == "current_profile":
        decoded = decode_multiarray(data, reshape=False)
        return decoded.values, tuple(zip(decoded.sizes, decoded.strides))
    if topic in ("flow_rate", "top_tension"):
        return decode_float64(data)
    raise ValueError(f"{topic!r} is not an input topic")
