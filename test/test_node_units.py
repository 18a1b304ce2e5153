"""The node's ROS-side pieces without DDS: parameter descriptors, message conversion, input
rejection and the diagnostics statistics."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import ParameterType
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from riser_ros.model import Config, ConfigError, DivergenceError, TensionError
from riser_ros.model.config_fields import check_value, key_table
from riser_ros.model.solver.input_guard import REASONS, RejectionCounter, guarded, reason_of
from riser_ros.ros import messages as m
from riser_ros.ros.diagnostics import StepTimer, level_of
from riser_ros.ros.parameters import (NODE_ONLY, PARAMETERS, RUNTIME_KEYS, declarations,
                                      marker_from_values, plain_value)

REPO = Path(__file__).resolve().parents[1]


# -- parameters ---------------------------------------------------------------------------------
def test_every_config_key_is_declared_with_a_unit():
    decl = {d.name: d for d in declarations()}
    assert set(Config().flat()) | set(NODE_ONLY) == set(decl)
    for name, d in decl.items():
        assert re.search(r"\[[^\]]+\]", d.descriptor.description), name
    assert RUNTIME_KEYS <= set(Config().flat())


def test_read_only_exactly_where_a_rebuild_is_needed():
    decl = {d.name: d.descriptor for d in declarations()}
    for key in ("solver.n_elements", "solver.dt", "riser.length", "riser.bending_stiffness",
                "fluid.water_density", "viv.enabled"):
        assert decl[key].read_only, key
    for key in ("riser.top_tension", "hydro.drag_coefficient", "current.profile",
                "flow.rate", "node.publish_rate", "node.realtime_factor",
                "marker.displacement_scale"):
        assert not decl[key].read_only, key


class _RclpyRange:
    """rclpy's own range check (Node._apply_*_range), outside a node."""

    PARAM_REL_TOL = Node.PARAM_REL_TOL

    def admits(self, name, value, descriptor) -> bool:
        if isinstance(value, int):
            check = Node._apply_integer_range(self, Parameter(name, value=value),
                                              descriptor.integer_range[0])
        else:
            check = Node._apply_floating_point_range(self, Parameter(name, value=value),
                                                     descriptor.floating_point_range[0])
        return check.successful


def _core_accepts(name, value, default, spec) -> bool:
    """The core's check of one field (cross-field checks such as D_i < D_o aside)."""
    try:
        check_value(name, value, default, spec)
    except ConfigError:
        return False
    return True


def test_every_numeric_key_has_a_range_that_admits_what_the_core_accepts_at_both_ends():
    """At each end of every numeric key, by rclpy's own check (which admits a double within a
    relative 1e-6 of a bound): the first value the core refuses beyond the end (the next
    float or integer outward, or an open end itself) is refused by ROS too, and a closed end
    is admitted by both. The admitted sets are intervals, so ROS admits nothing the core
    refuses."""
    rclpy_range = _RclpyRange()
    decl = {d.name: d.descriptor for d in declarations()}
    numeric = [(n, dflt, s) for n, dflt, s in PARAMETERS
               if isinstance(dflt, (int, float)) and not isinstance(dflt, bool)]
    assert len(numeric) == 74   # riser 17, fluid 3, hydro 2, current 5, flow 2, top 7,
    #                             viv 16, solver 3, node 4, recording 3, analysis 1,
    #                             fatigue 9, live 1, marker 1
    for name, default, spec in numeric:
        d = decl[name]
        assert bool(d.integer_range) == isinstance(default, int), name
        assert bool(d.floating_point_range) == isinstance(default, float), name
        iv = spec.interval
        for end, is_open, outward in ((iv.low, iv.low_open, -1), (iv.high, iv.high_open, 1)):
            if isinstance(default, int):
                end = int(end)
                beyond = end if is_open else end + outward
            else:
                beyond = end if is_open else math.nextafter(end, outward * math.inf)
            assert not _core_accepts(name, beyond, default, spec), (name, beyond)
            assert not rclpy_range.admits(name, beyond, d), (name, beyond)
            if not is_open:
                assert _core_accepts(name, end, default, spec), (name, end)
                assert rclpy_range.admits(name, end, d), (name, end)
            rng = (d.integer_range or d.floating_point_range)[0]
            bound = rng.to_value if outward > 0 else rng.from_value
            assert rclpy_range.admits(name, bound, d), name
            assert _core_accepts(name, bound, default, spec), name


def test_the_ranges_the_review_found():
    """damping_ratio 1.0 and dt 0 were advertised by ROS and refused by the core; top_tension
    had no range."""
    decl = {d.name: d.descriptor for d in declarations()}
    rclpy_range = _RclpyRange()
    assert not rclpy_range.admits("riser.damping_ratio", 1.0, decl["riser.damping_ratio"])
    assert rclpy_range.admits("riser.damping_ratio", 0.999, decl["riser.damping_ratio"])
    assert not rclpy_range.admits("solver.dt", 0.0, decl["solver.dt"])
    assert rclpy_range.admits("solver.dt", 1e-6, decl["solver.dt"])
    top = decl["riser.top_tension"].floating_point_range
    assert top and not rclpy_range.admits("riser.top_tension", 0.0, decl["riser.top_tension"])
    assert "in (0, 1e+08] [N]" in decl["riser.top_tension"].additional_constraints


def test_marker_parameters_are_validated_by_their_declaration():
    assert marker_from_values({"marker.frame_id": "map"}).frame_id == "map"
    with pytest.raises(ConfigError, match=r"marker\.frame_id: must not be empty"):
        marker_from_values({"marker.frame_id": ""})
    with pytest.raises(ConfigError, match=r"marker\.displacement_scale: must be in \[0, "):
        marker_from_values({"marker.displacement_scale": math.nan})


KEY_TABLE = re.compile(r"<!-- config-keys:begin -->\n(.*?)<!-- config-keys:end -->", re.S)
#: The page that holds the key table (the README points to it).
KEY_TABLE_PAGE = REPO / "docs" / "configuration.md"


def test_the_documented_key_table_is_the_declarations():
    """docs/configuration.md's key table is rendered from the declarations (regenerate it with
    ``riser_ros.model.config_fields.key_table(riser_ros.ros.parameters.PARAMETERS)``), once."""
    text = KEY_TABLE_PAGE.read_text()
    found = KEY_TABLE.findall(text)
    assert len(found) == 1, "docs/configuration.md needs one <!-- config-keys:begin/end --> block"
    assert found[0] == key_table(PARAMETERS)


PARAM_FILES = sorted(p for p in (REPO / "config").glob("*.yaml")
                     if "ros__parameters" in p.read_text())


@pytest.mark.parametrize("path", PARAM_FILES, ids=[p.name for p in PARAM_FILES])
def test_parameter_files_are_typed_as_the_node_declares(path):
    data = yaml.safe_load(path.read_text())
    defaults = Config().flat()
    for section, values in data["riser_node"]["ros__parameters"].items():
        for key, value in values.items():
            name = f"{section}.{key}"
            default = defaults[name]
            if isinstance(default, bool):
                assert isinstance(value, bool), name
            elif isinstance(default, float):
                assert isinstance(value, float), f"{name}: write {value!r} as a float"
            elif isinstance(default, int):
                assert isinstance(value, int) and not isinstance(value, bool), name


def test_plain_values_of_arrays():
    assert plain_value(ParameterType.PARAMETER_DOUBLE_ARRAY, [1.0, 2.5]) == [1.0, 2.5]
    assert plain_value(ParameterType.PARAMETER_INTEGER_ARRAY, [1, 2, 3]) == [1.0, 2.0, 3.0]
    assert plain_value(ParameterType.PARAMETER_BYTE_ARRAY, []) == []
    with pytest.raises(ValueError):
        plain_value(ParameterType.PARAMETER_STRING_ARRAY, ["a"])
    with pytest.raises(ValueError):
        plain_value(ParameterType.PARAMETER_NOT_SET, None)


# -- messages -------------------------------------------------------------------------------------
def test_output_layout_and_round_trip():
    a = np.arange(12.0).reshape(4, 3)
    msg = m.fill(m.multiarray(4, 3, m.DISPLACEMENT_LABEL), a)
    assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == [("node", 4, 12),
                                                                     ("u_v_w", 3, 3)]
    np.testing.assert_array_equal(m.to_array(msg), a)
    t = m.fill(m.multiarray(4, 2, m.TENSION_LABEL), np.column_stack([np.ones(4), np.zeros(4)]))
    np.testing.assert_array_equal(m.to_array(t), np.column_stack([np.ones(4), np.zeros(4)]))


def _profile(data, dims=(), offset=0):
    msg = Float64MultiArray()
    msg.data = [float(v) for v in data]
    msg.layout.dim = [MultiArrayDimension(label="x", size=s, stride=st) for s, st in dims]
    msg.layout.data_offset = offset
    return msg


def test_current_profile_parsing():
    table = m.current_profile(_profile([0, 0.1, 0, 5, 0.5, 0.2], [(2, 6), (3, 3)]))
    np.testing.assert_array_equal(table, [[0, 0.1, 0], [5, 0.5, 0.2]])
    np.testing.assert_array_equal(m.current_profile(_profile([1, 2, 3])), [[1, 2, 3]])
    np.testing.assert_array_equal(m.current_profile(_profile([9, 1, 2, 3], offset=1)),
                                  [[1, 2, 3]])
    for bad, reason in ((_profile([1, 2]), "wrong_size"), (_profile([]), "wrong_size"),
                        (_profile([1, 2, 3], [(1, 3), (3, 4)]), "wrong_size"),
                        (_profile([1, 2, 3], [(3, 3)]), "wrong_size")):
        with pytest.raises(m.RejectedInput) as err:
            m.current_profile(bad)
        assert err.value.reason == reason


def test_input_values_are_refused_by_the_core_with_the_reason(delta_flume):
    """Non-finite values and speeds beyond 10 m/s are the core's checks (the same for every
    input path); the message path only adds the layout and the ignored z of a current."""
    from riser_ros.model import Simulator
    sim = Simulator(delta_flume.replace(**{"solver.n_elements": 10}))
    vec = Vector3Stamped()
    for (x, y, z), reason in (((0.5, 0.0, math.nan), "non_finite"),
                              ((math.inf, 0.0, 0.0), "non_finite"),
                              ((10.0, -0.4, 0.0), "absurd_current")):
        vec.vector.x, vec.vector.y, vec.vector.z = x, y, z
        with pytest.raises(ValueError) as err:
            m.apply_input(sim, "current", vec)
        assert reason_of(err.value) == reason
    for bad, reason in ((_profile([1, math.inf, 3]), "non_finite"),
                        (_profile([0, 10.0, 0.1]), "absurd_current")):
        with pytest.raises(ValueError) as err:
            m.apply_input(sim, "current_profile", bad)
        assert reason_of(err.value) == reason


def test_current_vector():
    msg = Vector3Stamped()
    msg.vector.x, msg.vector.y, msg.vector.z = 0.3, -0.4, 12.0
    assert m.current_vector(msg) == (0.3, -0.4)


def test_marker_points_follow_the_displacement():
    """The reference marker that the CDR encoder is checked against (test_recording_cdr)."""
    import ros_marker_reference as ref
    z = np.linspace(0.0, 10.0, 3)
    mk = ref.riser_marker("riser", z, 0.028)
    assert mk.scale.x == pytest.approx(10.0 / 300)
    ref.update_marker(mk, z, np.array([[0, 0, 0], [0.1, -0.2, 0.01], [0, 0, 0.02]]), 10.0)
    pts = np.array([(p.x, p.y, p.z) for p in mk.points])
    np.testing.assert_allclose(pts, [(0, 0, 0), (1.0, -2.0, 5.1), (0, 0, 10.2)], atol=1e-12)


# -- rejection and diagnostics --------------------------------------------------------------------
def test_rejection_reasons_and_counts():
    assert reason_of(DivergenceError("x")) == "divergence"
    assert reason_of(TensionError("x")) == "tension"
    assert reason_of(m.RejectedInput("wrong_size", "x")) == "wrong_size"
    assert reason_of(ValueError("x")) == "invalid"
    c = RejectionCounter()
    seen = []
    assert not guarded(lambda: (_ for _ in ()).throw(TensionError("low")),
                       lambda r, t: (c.count(r), seen.append(t)))
    assert guarded(lambda: None, lambda r, t: None)
    c.count("divergence")
    assert c.total["tension"] == 1 and c.total["divergence"] == 1 and seen == ["low"]
    assert c.take_period() == {**dict.fromkeys(REASONS, 0), "tension": 1, "divergence": 1}
    assert sum(c.take_period().values()) == 0 and c.total["tension"] == 1


def test_step_time_statistics_and_levels():
    st = StepTimer()
    st.add(0.002, 2)       # 1000 us per step
    st.add(0.001, 4)       # 250 us per step
    st.add(0.5, 0)         # a tick without steps does not count
    s = st.take()
    assert (s["mean"], s["max"], s["steps"], s["ticks"]) == pytest.approx((625.0, 1000.0, 6, 2))
    assert s["tick_max_ms"] == pytest.approx(2.0)
    assert st.take()["steps"] == 0
    assert level_of(1, 0, 0) == DiagnosticStatus.ERROR
    assert level_of(0, 5, 0) == DiagnosticStatus.WARN
    assert level_of(0, 0, 2) == DiagnosticStatus.WARN
    assert level_of(0, 0, 0) == DiagnosticStatus.OK
