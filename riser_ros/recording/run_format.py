"""The run format: every topic the node publishes, subscribes to and records, as plain data.

One table for the node (its publishers and subscriptions are built from it in
:mod:`riser_ros.ros.interface`), the run recorder (channels, schemas, offered QoS) and the
readers (column labels, metadata keys). Nothing here imports ROS: QoS profiles are the values
rosbag2 Jazzy writes into ``offered_qos_profiles`` (rmw policy names such as ``keep_last``,
``best_effort``, ``transient_local``; durations [ns], 0 = the rmw default), which
:mod:`.qos` turns into the YAML text.

Float64MultiArray layouts: ``dim[0]`` is the outer dimension (label :data:`NODE_LABEL`, size
n_nodes, stride = total size; for ``viv_state`` label :data:`VIV_ROW_LABEL`, size 2),
``dim[1]`` the inner one (the topic's column label, size = stride = number of columns),
``data_offset`` 0.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Qos", "Topic", "INPUT_QOS", "OUTPUT_QOS", "LATCHED_QOS", "DEFAULT_QOS", "TOPICS",
           "INPUTS", "OUTPUTS", "TICK_TOPICS", "topic", "NODE_LABEL", "DISPLACEMENT_LABEL",
           "MOMENT_LABEL", "TENSION_LABEL", "PROFILE_LABEL", "FATIGUE_LABEL", "VIV_ROW_LABEL",
           "VIV_STATE_LABEL", "RUN_METADATA_NAME", "CONFIG_ATTACHMENT_NAME",
           "KEY_NAME", "KEY_PACKAGE_VERSION", "KEY_CONFIG", "KEY_NODE_ELEVATIONS",
           "KEY_RUN_NAME", "KEY_SOURCE", "KEY_SIM_EPOCH_NS", "SOURCE_OFFLINE", "SOURCE_NODE",
           "RISER_MARKER", "marker_width"]


@dataclass(frozen=True)
class Qos:
    """One QoS profile as rosbag2 Jazzy records it (``YAML::convert<rclcpp::QoS>`` v9).

    history ``keep_last``/``keep_all``; depth [messages]; reliability ``reliable``/
    ``best_effort``; durability ``volatile``/``transient_local``; liveliness
    ``system_default``/``automatic``/``manual_by_topic``; deadline, lifespan and liveliness
    lease duration [ns] (0: the rmw default, as rclpy's Duration() of a default QoSProfile).
    """

    history: str
    depth: int
    reliability: str
    durability: str
    liveliness: str = "system_default"
    deadline_ns: int = 0
    lifespan_ns: int = 0
    liveliness_lease_duration_ns: int = 0
    avoid_ros_namespace_conventions: bool = False


#: Inputs: best effort, keep last 1 (any publisher matches; the latest value wins).
INPUT_QOS = Qos("keep_last", 1, "best_effort", "volatile")
#: Outputs: reliable, keep last 10.
OUTPUT_QOS = Qos("keep_last", 10, "reliable", "volatile")
#: node_elevations: published once, kept for late subscribers.
LATCHED_QOS = Qos("keep_last", 1, "reliable", "transient_local")
#: Assumed for a topic recorded without a profile: rclpy's ``QoSProfile(depth=10)``.
DEFAULT_QOS = OUTPUT_QOS

#: Column labels (``dim[1].label``) of the arrays, with their units.
NODE_LABEL = "node"
DISPLACEMENT_LABEL = "u_v_w"          # [m]
MOMENT_LABEL = "mx_my"                # [N m]
TENSION_LABEL = "effective_wall"      # [N]
PROFILE_LABEL = "z_cx_cy"             # [m, m/s, m/s]
FATIGUE_LABEL = "rate_damage_angle"   # [1/year, -, deg]
#: viv_state, a 2 x 4 array: its rows (``dim[0].label``) and columns (``dim[1].label``).
VIV_ROW_LABEL = "crossflow_inline"
VIV_STATE_LABEL = "mode_frequency_rmsad_elevation"   # [-, Hz, -, m]


@dataclass(frozen=True)
class Topic:
    """One topic: name relative to the node's namespace ("/" first: absolute), ``pkg/msg/Type``,
    QoS, whether the node subscribes (input) or publishes (output), the Float64MultiArray
    labels per axis (() for other types) and the units; ``per_tick``: an output that is part
    of a tick's sample, written with the tick as one unit (every tick, or in some ticks as
    fatigue), which salvage and repair keep whole (:mod:`.whole_ticks`)."""

    name: str
    type_name: str
    qos: Qos
    is_input: bool
    labels: tuple[str, ...] = ()
    units: str = ""
    per_tick: bool = True


TOPICS = (
    Topic("current", "geometry_msgs/msg/Vector3Stamped", INPUT_QOS, True, (),
          "vector.x, vector.y: c_x, c_y [m/s] (z ignored)"),
    Topic("current_profile", "std_msgs/msg/Float64MultiArray", INPUT_QOS, True,
          (NODE_LABEL, PROFILE_LABEL), "K x 3: z [m], c_x, c_y [m/s]"),
    Topic("flow_rate", "std_msgs/msg/Float64", INPUT_QOS, True, (), "[m^3/s]"),
    Topic("top_tension", "std_msgs/msg/Float64", INPUT_QOS, True, (), "[N]"),
    Topic("vessel_offset", "geometry_msgs/msg/Vector3Stamped", INPUT_QOS, True, (),
          "vector.x, vector.y: mean offset of the top pin [m] (z ignored)"),
    Topic("displacements", "std_msgs/msg/Float64MultiArray", OUTPUT_QOS, False,
          (NODE_LABEL, DISPLACEMENT_LABEL), "n x 3: u, v, w [m]"),
    Topic("bending_moments", "std_msgs/msg/Float64MultiArray", OUTPUT_QOS, False,
          (NODE_LABEL, MOMENT_LABEL), "n x 2: M_x, M_y [N m]"),
    Topic("tension", "std_msgs/msg/Float64MultiArray", OUTPUT_QOS, False,
          (NODE_LABEL, TENSION_LABEL), "n x 2: effective, wall [N]"),
    Topic("fatigue", "std_msgs/msg/Float64MultiArray", OUTPUT_QOS, False,
          (NODE_LABEL, FATIGUE_LABEL), "n x 3: damage rate at the worst hot spot [1/year], "
          "damage there since the start [-], the hot spot's angle from x [deg]"),
    Topic("viv_state", "std_msgs/msg/Float64MultiArray", OUTPUT_QOS, False,
          (VIV_ROW_LABEL, VIV_STATE_LABEL), "2 x 4: rows crossflow, inline; dominant mode [-], "
          "its frequency [Hz], largest nodal RMS A/D [-], that node's elevation [m]"),
    Topic("node_elevations", "std_msgs/msg/Float64MultiArray", LATCHED_QOS, False,
          (NODE_LABEL,), "n: z [m]", per_tick=False),
    Topic("riser_marker", "visualization_msgs/msg/Marker", OUTPUT_QOS, False, (),
          "LINE_STRIP of the deflected shape [m]"),
    Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", OUTPUT_QOS, False,
          per_tick=False),
    Topic("/clock", "rosgraph_msgs/msg/Clock", OUTPUT_QOS, False, (), "simulated time [ns]"),
)
INPUTS = tuple(t for t in TOPICS if t.is_input)
OUTPUTS = tuple(t for t in TOPICS if not t.is_input)
#: The outputs of a tick's sample (/clock, displacements, ..., fatigue when due).
TICK_TOPICS = tuple(t for t in OUTPUTS if t.per_tick)
_BY_NAME = {t.name: t for t in TOPICS}


def topic(name: str) -> Topic:
    """The entry of ``name`` (``"displacements"``, ``"/clock"``); KeyError if unknown."""
    return _BY_NAME[name]


#: The riser marker's fixed fields (see :func:`marker_width` for scale.x); color r, g, b, a.
RISER_MARKER = {"ns": "riser", "id": 0, "type": 4, "action": 0,      # LINE_STRIP, ADD
                "orientation": (0.0, 0.0, 0.0, 1.0), "color": (0.95, 0.55, 0.1, 1.0)}


def marker_width(length: float, outer_diameter: float) -> float:
    """Line width of the riser marker [m]: max(D_o, L / 300), so that it stays visible."""
    return max(float(outer_diameter), float(length) / 300.0)


# The ``riser_ros`` MCAP metadata record and its keys (all values are strings).
RUN_METADATA_NAME = "riser_ros"
CONFIG_ATTACHMENT_NAME = "config.yaml"
KEY_NAME = "name"                          # the recording name
KEY_PACKAGE_VERSION = "package_version"
KEY_CONFIG = "config"                      # the run's config, YAML (a ROS 2 parameter file)
KEY_NODE_ELEVATIONS = "node_elevations_m"  # JSON list of the node elevations [m]
KEY_RUN_NAME = "run_name"
KEY_SOURCE = "source"                      # SOURCE_OFFLINE or SOURCE_NODE
KEY_SIM_EPOCH_NS = "sim_epoch_ns"          # log time of simulated time zero [ns], offline
#: ``source`` values: an offline run (inputs logged at the simulated time they apply) and the
#: live node (inputs logged at reception; each tick logs /clock).
SOURCE_OFFLINE = "riser sim"
SOURCE_NODE = "riser_node"
