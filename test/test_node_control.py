"""riser_node over real DDS: parameters, services, signals and the default configuration."""

from __future__ import annotations

import math
import signal

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from test_node_harness import (CONFIG, PLAIN_PARAMS, STARTUP_TIMEOUT, Client, NodeProcess,
                               diag_values, new_domain)
from visualization_msgs.msg import Marker

from riser_ros.model import Riser, load_config
from riser_ros.model.loads.current_field import CurrentField

N_EL = 40
PARAMS = {**PLAIN_PARAMS, "solver.n_elements": N_EL, "node.realtime_factor": 4.0,
          "node.diagnostics_rate": 5.0}


def reshape(msg):
    return np.asarray(msg.data).reshape([d.size for d in msg.layout.dim])


def start(domain, params, workdir):
    node = NodeProcess(domain, params, workdir=workdir)
    client = Client(domain)
    inboxes = {"disp": client.subscribe(Float64MultiArray, "displacements"),
               "tension": client.subscribe(Float64MultiArray, "tension"),
               "marker": client.subscribe(Marker, "riser_marker"),
               "diag": client.subscribe(DiagnosticArray, "/diagnostics")}
    for name, srv in (("reset", Trigger), ("pause", SetBool), ("record", SetBool)):
        client.service(srv, f"/riser_node/{name}")
    ok = client.spin_until(lambda: all(len(i) for i in inboxes.values()), STARTUP_TIMEOUT)
    assert ok, f"no outputs from the node; its log:\n{node.log()}"
    return node, client, inboxes


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    node, client, inboxes = start(new_domain(), PARAMS, tmp_path_factory.mktemp("rig"))
    yield client, node, inboxes
    client.close()
    node.stop()


def static_displacement(**overrides):
    """The core's static displacement (n_nodes, 3) [m] for the module's config."""
    cfg = load_config(CONFIG, overrides=[f"{k}={v}" for k, v in {**PARAMS, **overrides}.items()])
    riser = Riser(cfg)
    return riser.static_state().displacement


def wait_sim_time(client, inboxes, seconds):
    """Spin until the node's simulated time has advanced by ``seconds`` [s]."""
    t0 = float(diag_values(inboxes["diag"].last)["simulated time [s]"])
    assert client.spin_until(lambda: float(diag_values(inboxes["diag"].last)[
        "simulated time [s]"]) > t0 + seconds, 4 * seconds + 5)
    client.spin_for(0.1)


def test_refused_parameters_give_reasons(rig):
    client, _, _ = rig
    cases = [
        (Parameter("hydro.drag_coefficient", value=20.0), "out of range"),
        (Parameter("riser.top_tension", value=100.0), "effective tension"),
        (Parameter("current.profile", value=[1.0, 2.0]), "triples"),
        (Parameter("current.profile", value=[5.0, 0.5, 0.0, 1.0, 0.5, 0.0]), "increase"),
        (Parameter("flow.rate", value=0.05), "divergence"),
        (Parameter("node.publish_rate", value=-5.0), "out of range"),
        (Parameter("solver.n_elements", value=50), "read-only"),
        (Parameter("riser.top_tension", value="strong"), "type"),
        (Parameter("marker.displacement_scale", value=math.nan), "marker.displacement_scale"),
    ]
    for param, fragment in cases:
        (res,) = client.set_parameters([param])
        assert not res.successful, param.name
        assert fragment in res.reason, (param.name, res.reason)
    values = client.get_parameters(["hydro.drag_coefficient", "riser.top_tension",
                                    "solver.n_elements"])
    assert [values[0].double_value, values[1].double_value, values[2].integer_value] == \
        [1.2, 1000.0, N_EL]


def test_valid_parameters_take_effect(rig):
    client, _, inboxes = rig
    (res,) = client.set_parameters([Parameter("riser.top_tension", value=1200.0)])
    assert res.successful, res.reason
    client.spin_for(0.3)
    t = reshape(inboxes["tension"].last)
    # zero gauge pressures: T_e,top = T_top; bottom: minus the submerged weight w_s L
    cfg = load_config(CONFIG)
    a_o = math.pi * cfg.riser.outer_diameter ** 2 / 4
    w_s = (cfg.riser.mass_per_length - cfg.fluid.water_density * a_o) * cfg.fluid.gravity
    assert t[-1, 0] == pytest.approx(1200.0, abs=1e-9)
    assert t[0, 0] == pytest.approx(1200.0 - w_s * cfg.riser.length, abs=1e-9)
    # a new current and drag coefficient in one set: the riser settles at the core's static
    # state for them
    results = client.set_parameters([Parameter("current.speed", value=0.3),
                                     Parameter("hydro.drag_coefficient", value=2.4),
                                     Parameter("marker.displacement_scale", value=10.0)])
    assert all(r.successful for r in results), [r.reason for r in results]
    wait_sim_time(client, inboxes, 6.0)
    ref = static_displacement(**{"current.speed": 0.3, "hydro.drag_coefficient": 2.4,
                                 "riser.top_tension": 1200.0})
    last = reshape(inboxes["disp"].last)
    assert np.abs(last - ref).max() < 0.02 * np.abs(ref[:, 0]).max()
    marker = inboxes["marker"].last
    xs = np.array([p.x for p in marker.points])
    np.testing.assert_allclose(xs, 10.0 * last[:, 0], rtol=1e-3, atol=1e-6)
    results = client.set_parameters([Parameter("riser.top_tension", value=1000.0),
                                     Parameter("hydro.drag_coefficient", value=1.2),
                                     Parameter("current.speed", value=0.5),
                                     Parameter("marker.displacement_scale", value=1.0)])
    assert all(r.successful for r in results)


def test_pause_stops_and_resume_restarts_the_simulation(rig):
    client, _, inboxes = rig
    resp = client.call(SetBool, "/riser_node/pause", SetBool.Request(data=True))
    assert resp.success and "paused" in resp.message
    t_paused = float(resp.message.split("simulated time")[1].split()[0])
    client.spin_for(0.3)
    k = len(inboxes["disp"])
    n = len(inboxes["diag"])
    assert client.spin_until(lambda: len(inboxes["diag"]) >= n + 3, 5.0)
    assert len(inboxes["disp"]) == k, "outputs published while paused"
    d = diag_values(inboxes["diag"].last)
    assert float(d["simulated time [s]"]) == pytest.approx(t_paused, abs=1e-9)
    assert d["paused"] == "True"
    resp = client.call(SetBool, "/riser_node/pause", SetBool.Request(data=False))
    assert resp.success and "running" in resp.message
    assert client.spin_until(lambda: len(inboxes["disp"]) > k + 5, 5.0)
    assert client.spin_until(lambda: float(diag_values(inboxes["diag"].last)[
        "simulated time [s]"]) > t_paused + 0.1, 5.0)


def test_reset_returns_to_the_static_state(rig):
    client, _, inboxes = rig
    (res,) = client.set_parameters([Parameter("current.speed", value=0.8)])
    assert res.successful
    client.spin_for(0.15)                      # in the transient towards the 0.8 m/s state
    ref = static_displacement(**{"current.speed": 0.8})
    scale = np.abs(ref[:, 0]).max()
    before = reshape(inboxes["disp"].last)
    assert np.abs(before - ref).max() > 0.05 * scale, "not in a transient"
    resp = client.call(Trigger, "/riser_node/reset", Trigger.Request())
    assert resp.success and "static" in resp.message
    k = len(inboxes["disp"])
    assert client.spin_until(lambda: len(inboxes["disp"]) > k + 10, 5.0)
    after = [reshape(m) for _, m in inboxes["disp"].items[k:]]
    # a static state is an equilibrium: it stays there
    assert np.abs(after[-1] - ref).max() < 1e-6 * scale
    (res,) = client.set_parameters([Parameter("current.speed", value=0.5)])
    assert res.successful


def test_record_service_stops_and_starts_recordings(rig):
    """The node records by default; ~/record false finishes the file, true starts a new one,
    and a second start is refused with the running file's path. The service answers at once
    ("stopping ...", "starting ..."; issue 20) and the recording worker does the work: the
    outcome shows in /diagnostics' recording state."""
    client, node, inboxes = rig
    diag = inboxes["diag"]

    def recording_state() -> str:
        return diag_values(diag.last)["recording"]
    stop = client.call(SetBool, "/riser_node/record", SetBool.Request(data=False))
    assert stop.success, stop.message
    assert stop.message.startswith("stopping the recording ")
    assert client.spin_until(lambda: recording_state() == "off", 30.0), node.log()
    first = sorted(node.runs.glob("*/*.mcap"))
    assert len(first) == 1 and (first[0].parent / "metadata.yaml").exists(), node.log()
    again = client.call(SetBool, "/riser_node/record", SetBool.Request(data=False))
    assert not again.success and again.message == "no recording is running"
    start_ = client.call(SetBool, "/riser_node/record", SetBool.Request(data=True))
    assert start_.success and start_.message.startswith("starting a recording")
    assert client.spin_until(lambda: recording_state().startswith("recording "), 20.0)
    twice = client.call(SetBool, "/riser_node/record", SetBool.Request(data=True))
    assert not twice.success and twice.message.startswith("already recording to ")


def test_sigint_ends_the_node_with_exit_code_0(tmp_path):
    node, client, _ = start(new_domain(), PARAMS, tmp_path)
    client.close()
    assert node.stop(signal.SIGINT, timeout=5.0) == 0, node.log()


def test_default_config_publishes_the_static_state_and_ends_on_sigterm(tmp_path):
    """config/riser.yaml with VIV off (VIV moves the riser from the first tick on): the
    static state with the top spring's tension, kept."""
    node, client, inboxes = start(new_domain(), {"node.diagnostics_rate": 5.0,
                                                 "viv.enabled": False}, tmp_path)
    cfg = load_config(CONFIG, ["viv.enabled=false"])
    riser = Riser(cfg)
    n = cfg.solver.n_elements + 1
    msg = inboxes["disp"].last
    assert [(d.label, d.size) for d in msg.layout.dim] == [("node", n), ("u_v_w", 3)]
    # the run starts at the static state under the configured current (0.5 m/s over the
    # lower 45 %, the band as given: its edge sharp, not smeared over an element), an
    # equilibrium it keeps
    c = cfg.current
    band = CurrentField.band(cfg.riser.length, c.speed, 0.0, c.z_min, c.z_max)
    ref = riser.static_state(current=band).displacement
    np.testing.assert_allclose(reshape(msg), ref, rtol=0, atol=1e-6 * np.abs(ref).max())
    d = diag_values(inboxes["diag"].last)
    assert d["recording"].startswith(f"recording {node.runs}/riser_node_")
    client.close()
    assert node.stop(signal.SIGTERM, timeout=5.0) == 0, node.log()


def test_use_sim_time_follows_an_external_clock(tmp_path):
    domain = new_domain()
    node = NodeProcess(domain, {**PARAMS, "node.realtime_factor": 1.0, "use_sim_time": True},
                       workdir=tmp_path)
    client = Client(domain)
    try:
        diag = client.subscribe(DiagnosticArray, "/diagnostics")
        clock_pub = client.node.create_publisher(Clock, "/clock", 10)
        t_ns = 100 * 1_000_000_000

        def tick(ns):
            clock_pub.publish(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))
            client.spin_for(0.002)
        # run the external clock until the node reports from it (diagnostics tick on it too)
        while not len(diag):
            t_ns += 10_000_000
            tick(t_ns)
            assert t_ns < 200 * 10**9, node.log()
        start_sim = float(diag_values(diag.last)["simulated time [s]"])
        # 2 s of /clock in about 0.4 s of wall time
        for _ in range(200):
            t_ns += 10_000_000
            tick(t_ns)
        client.spin_for(0.2)
        d = diag_values(diag.last)
        advanced = float(d["simulated time [s]"]) - start_sim
        assert 1.5 < advanced <= 2.0 + 1e-9, advanced
        assert d["overrun steps total"] == "0"
        # the node takes its time from /clock: it does not publish one itself
        assert client.node.count_publishers("/clock") == 1
    finally:
        client.close()
        assert node.stop() == 0, node.log()
