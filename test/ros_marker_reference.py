"""The riser marker built from rclpy's own message classes: the independent reference the
CDR encoder (riser_ros.recording.cdr.MarkerEncoder, which the node publishes) is checked
against in test_recording_cdr.py. Fixed fields from run_format.RISER_MARKER."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from visualization_msgs.msg import Marker

from riser_ros.recording.run_format import RISER_MARKER, marker_width


def riser_marker(frame_id: str, z: np.ndarray, outer_diameter: float) -> Marker:
    """The riser marker (LINE_STRIP) for node elevations ``z`` (n,) [m]; update its points
    with :func:`update_marker`. Line width: run_format.marker_width."""
    f = RISER_MARKER
    m = Marker()
    m.header.frame_id = frame_id
    m.ns, m.id, m.type, m.action = f["ns"], f["id"], f["type"], f["action"]
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = f["orientation"]
    length = float(z[-1] - z[0]) if len(z) > 1 else 1.0
    m.scale.x = marker_width(length, outer_diameter)
    m.color.r, m.color.g, m.color.b, m.color.a = f["color"]
    m.points = [Point(x=0.0, y=0.0, z=float(zi)) for zi in z]
    return m


def update_marker(m: Marker, z: np.ndarray, displacement: np.ndarray, scale: float) -> None:
    """Set the marker points to (s u, s v, z + s w) [m] for displacements (n, 3) [m]."""
    d = displacement * scale
    for p, zi, (u, v, w) in zip(m.points, z, d.tolist()):
        p.x = u
        p.y = v
        p.z = float(zi) + w
