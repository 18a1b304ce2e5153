"""riser_scenario: publishes a scripted current, flow-rate and vessel-offset schedule to riser_node.

    ros2 run riser_ros riser_scenario --ros-args -p scenario_file:=config/scenario.yaml

At the schedule's ``rate`` [Hz] it publishes ``current`` (geometry_msgs/Vector3Stamped, x and y
[m/s]), ``flow_rate`` (std_msgs/Float64 [m^3/s]) and ``vessel_offset`` (geometry_msgs/
Vector3Stamped, x and y [m]) from :mod:`riser_ros.model.runs.schedule`, timed from
its first tick on the node's clock (so with ``use_sim_time`` the schedule runs in simulated
time), then holds the last values, or loops with ``loop: true``.
Parameters: ``scenario_file`` (default: the installed share/riser_ros/config/scenario.yaml),
``loop`` (overrides the file's when set true), ``frame_id`` of the current (default "riser").
"""

from __future__ import annotations

if __name__ == "__main__":  # run as a program: Ctrl-C during the imports ends it quietly
    from . import startup

import sys
from pathlib import Path

from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from std_msgs.msg import Float64

from ..model.runs import Scenario, load_scenario
from . import shutdown
from .interface import INPUT_QOS
from .security import quiet_teardown, security_failure


def default_scenario_file() -> str:
    """The installed share/riser_ros/config/scenario.yaml, else the source tree's."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = Path(get_package_share_directory("riser_ros")) / "config" / "scenario.yaml"
        if path.exists():
            return str(path)
    except (ImportError, LookupError, ValueError):
        pass
    return str(Path(__file__).resolve().parents[1] / "config" / "scenario.yaml")


class ScenarioNode(Node):
    """Publishes a :class:`~riser_ros.model.runs.schedule.Scenario` on ``current`` and
    ``flow_rate``."""

    def __init__(self) -> None:
        super().__init__("riser_scenario")
        path = self.declare_parameter("scenario_file", default_scenario_file()).value
        loop = bool(self.declare_parameter("loop", False).value)
        self._frame = str(self.declare_parameter("frame_id", "riser").value)
        sc = load_scenario(path)
        if loop and not sc.loop:
            sc = Scenario(sc.current, sc.flow, sc.rate, True, sc.period, sc.vessel_offset)
        self._scenario = sc
        self._t0: int | None = None
        self._pub_current = self.create_publisher(Vector3Stamped, "current", INPUT_QOS)
        self._pub_flow = self.create_publisher(Float64, "flow_rate", INPUT_QOS)
        self._pub_offset = self.create_publisher(Vector3Stamped, "vessel_offset", INPUT_QOS)
        self.create_timer(1.0 / sc.rate, self._on_tick)
        self.get_logger().info(f"scenario {path}: {len(sc.current.events)} current and "
                               f"{len(sc.flow.events)} flow and {len(sc.vessel_offset.events)} "
                               f"vessel offset events at {sc.rate:g} Hz"
                               + (f", looping every {sc.cycle:g} s" if sc.loop else ""))

    def _on_tick(self) -> None:
        now = self.get_clock().now()
        if now.nanoseconds == 0:
            return  # use_sim_time and no /clock yet
        if self._t0 is None:
            self._t0 = now.nanoseconds
        t = (now.nanoseconds - self._t0) * 1e-9
        current, flow = self._scenario.at(t)
        offset = self._scenario.offset_at(t)
        if current is not None:
            self._pub_current.publish(self._vector(now, current))
        if flow is not None:
            self._pub_flow.publish(Float64(data=flow))
        if offset is not None:
            self._pub_offset.publish(self._vector(now, offset))

    def _vector(self, now, xy: tuple[float, float]) -> Vector3Stamped:
        """A Vector3Stamped of (x, y) [m/s for a current, m for an offset] stamped now."""
        msg = Vector3Stamped()
        msg.header.stamp = now.to_msg()
        msg.header.frame_id = self._frame
        msg.vector.x, msg.vector.y = xy
        return msg


def main(args=None) -> int:
    """Entry point of ``riser_scenario``: 0 when Ctrl-C or SIGTERM stops it, 128 + signal when
    one came before it ran, 1 on a bad scenario or when ROS security is asked for but cannot
    be used (:mod:`.shutdown`, :mod:`.security`)."""
    quiet_teardown()
    try:
        stop = shutdown.init(args)
        node = ScenarioNode()
    except (OSError, ValueError, RuntimeError) as exc:
        text = security_failure(exc, "riser_scenario")
        if text is None and isinstance(exc, RuntimeError):
            raise
        print(text or f"riser_scenario: {exc}", file=sys.stderr)
        shutdown.finish(None)
        return 1
    try:
        return shutdown.spin(node, stop)
    finally:
        shutdown.finish(node)


if __name__ == "__main__":
    startup.exit_now(main())   # (Python's finalization skipped: nothing left for it)
