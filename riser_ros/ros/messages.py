"""Message <-> array conversion for the node: Float64MultiArray layouts and inputs (the
outputs are published as recording.output_messages encodes them).

Layouts and labels are the run format's
(:mod:`riser_ros.recording.run_format`): ``dim[0]`` is the outer dimension (label "node",
size n_nodes, stride = total size), ``dim[1]`` the inner one (size = stride = the number of
columns), ``data_offset`` 0, so a consumer reshapes without knowing the code.

Inputs are checked by :mod:`riser_ros.recording.inputs` (the path replay takes too) before
they reach the solver: a bad one raises :class:`RejectedInput` carrying a short ``reason``
(one of :data:`~riser_ros.model.solver.input_guard.REASONS`).
"""

from __future__ import annotations

import array

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ..recording import inputs
from ..recording.inputs import RejectedInput  # noqa: F401 (raised by the checks)
from ..recording.run_format import (DISPLACEMENT_LABEL, FATIGUE_LABEL, MOMENT_LABEL,  # noqa: F401
                                    NODE_LABEL, PROFILE_LABEL, TENSION_LABEL)


def layout_dims(n_rows: int, n_cols: int | None, col_label: str = "") -> list:
    """MultiArrayDimension list for an (n_rows,) or (n_rows, n_cols) row-major array."""
    if n_cols is None:
        return [MultiArrayDimension(label=NODE_LABEL, size=n_rows, stride=n_rows)]
    return [MultiArrayDimension(label=NODE_LABEL, size=n_rows, stride=n_rows * n_cols),
            MultiArrayDimension(label=col_label, size=n_cols, stride=n_cols)]


def multiarray(n_rows: int, n_cols: int | None = None, col_label: str = "") -> Float64MultiArray:
    """An empty Float64MultiArray whose layout describes (n_rows[, n_cols]); fill it with
    :func:`fill`."""
    msg = Float64MultiArray()
    msg.layout.dim = layout_dims(n_rows, n_cols, col_label)
    msg.layout.data_offset = 0
    return msg


def fill(msg: Float64MultiArray, values: np.ndarray) -> Float64MultiArray:
    """Copy ``values`` (any shape matching the layout, float64) into ``msg.data``."""
    msg.data = array.array("d", np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return msg


def to_array(msg: Float64MultiArray) -> np.ndarray:
    """A received Float64MultiArray as an array shaped by its layout (1-D without dims)."""
    data = np.asarray(msg.data, dtype=float)[msg.layout.data_offset:]
    shape = tuple(d.size for d in msg.layout.dim)
    return data.reshape(shape) if shape else data


def input_fields(topic: str, msg):
    """The fields of a received input message, as :mod:`riser_ros.recording.inputs` takes
    them."""
    if topic in ("current", "vessel_offset"):
        v = msg.vector
        return v.x, v.y, v.z
    if topic == "current_profile":
        off = msg.layout.data_offset
        return (msg.data[off:] if off else msg.data,
                tuple((d.size, d.stride) for d in msg.layout.dim))
    return msg.data


def current_vector(msg: Vector3Stamped) -> tuple[float, float]:
    """(c_x, c_y) [m/s] of a current message; z is ignored but must be finite."""
    return inputs.current_vector(*input_fields("current", msg))


def current_profile(msg: Float64MultiArray) -> np.ndarray:
    """The K x 3 (z [m], c_x [m/s], c_y [m/s]) table of a current_profile message."""
    return inputs.current_profile(*input_fields("current_profile", msg))


def all_finite(values: np.ndarray) -> bool:
    """True if every entry of ``values`` is finite."""
    return bool(np.isfinite(values).all())


def apply_input(sim, topic: str, msg, band: tuple[float, float] | None = None,
                flow_ramp_time: float | None = None, profile_interpolation: str | None = None,
                offset_ramp_time: float | None = None) -> None:
    """Apply one input message to a Simulator (:func:`riser_ros.recording.inputs.apply_input`
    on its fields, with the same options). Raises :class:`RejectedInput` or the core's
    ValueError; the simulator is then unchanged."""
    if topic not in inputs.INPUT_TOPICS:
        raise ValueError(f"{topic!r} is not an input topic")
    inputs.apply_input(sim, topic, input_fields(topic, msg), band, flow_ramp_time,
                       profile_interpolation, offset_ramp_time)
