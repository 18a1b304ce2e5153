"""One output sample's messages as CDR bytes: what the node publishes is what is recorded.

:class:`OutputEncoder` turns the arrays of one sample into the serialized messages of the
output topics of :mod:`.run_format` (/clock, displacements, bending_moments, tension,
riser_marker, fatigue, viv_state), with the layouts the node publishes. The node publishes these bytes
as they are (rclpy publishes serialized messages) and hands the same bytes to its recorder;
:class:`~.run_recorder.RunRecorder` encodes offline runs with it. No ROS needed.
"""

from __future__ import annotations

import numpy as np

from . import run_format as rf
from .cdr import MarkerEncoder, encode_clock, encode_multiarray

__all__ = ["OutputEncoder", "messages_of_outputs"]


def messages_of_outputs(with_clock: bool, with_fatigue: bool, with_viv: bool = False) -> int:
    """Messages :meth:`OutputEncoder.encode` makes of one sample [-]: displacements,
    moments, tension and the marker, with /clock, the fatigue update and the VIV state when
    given."""
    return 4 + int(with_clock) + int(with_fatigue) + int(with_viv)


class OutputEncoder:
    """The CDR of one output sample.

    elevation: node elevations (n,) [m]; outer_diameter [m] (the marker's line width);
    frame_id: the marker's frame (may be changed between samples).
    """

    def __init__(self, elevation: np.ndarray, outer_diameter: float,
                 frame_id: str = "riser") -> None:
        self.elevation = np.asarray(elevation, float).ravel()
        z = self.elevation
        length = float(z[-1] - z[0]) if z.size > 1 else 1.0
        m = rf.RISER_MARKER
        self.frame_id = frame_id
        self._marker = MarkerEncoder(
            ns=m["ns"], id=m["id"], type=m["type"], action=m["action"],
            orientation=m["orientation"], color=m["color"],
            scale=(rf.marker_width(length, outer_diameter), 0.0, 0.0))
        self._labels = {t.name: t.labels for t in rf.TOPICS}

    def array(self, topic: str, values: np.ndarray) -> bytes:
        """A Float64MultiArray of ``topic`` (its labels) holding ``values``."""
        return encode_multiarray(values, self._labels[topic])

    def encode(self, displacement: np.ndarray, moments: np.ndarray, effective: np.ndarray,
               wall: np.ndarray, stamp_ns: int, marker_scale: float = 1.0,
               sim_time_ns: int | None = None,
               fatigue: np.ndarray | None = None,
               viv_state: np.ndarray | None = None) -> list[tuple[str, bytes]]:
        """(topic, bytes) in publishing order: /clock at ``sim_time_ns`` [ns] when given;
        displacements (n, 3) [m], bending moments (n, 2) [N m], tension (n, 2) from the
        effective and wall tension (n,) [N]; the marker stamped ``stamp_ns`` [ns] with points
        (s u, s v, z + s w) [m], s = ``marker_scale``; the fatigue update (n, 3) (rate
        [1/year], damage [-], angle [deg]) when given; the VIV state (2, 4) (rows crossflow,
        inline; mode [-], frequency [Hz], RMS A/D [-], elevation [m]) when given. Topic names
        as in run_format."""
        d = np.asarray(displacement, float)
        points = d * marker_scale
        points[:, 2] += self.elevation
        out = [] if sim_time_ns is None else [("/clock", encode_clock(sim_time_ns))]
        out.append(("displacements", self.array("displacements", d)))
        out.append(("bending_moments", self.array("bending_moments",
                                                   np.asarray(moments, float))))
        out.append(("tension", self.array("tension", np.column_stack((effective, wall)))))
        out.append(("riser_marker", self._marker.encode(stamp_ns, self.frame_id, points)))
        if fatigue is not None:
            out.append(("fatigue", self.array("fatigue", np.asarray(fatigue, float))))
        if viv_state is not None:
            out.append(("viv_state", self.array("viv_state", np.asarray(viv_state, float))))
        return out
