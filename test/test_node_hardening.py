"""Issue 20 over real DDS: one packet must not kill the node, no admitted input may stall it.

One node (a subprocess on its own ROS domain) takes, one after another: malformed parameter
requests (``ParameterValue(type=42)``, defect 1), inputs whose static state is implausible
(defect 2), a 10,000-point profile (defect 6), a storm of resets (defect 7), pacing that asked
for 14 s ticks and a diagnostics rate above the publish rate (defect 8), and the two probe
classes of the issue in small form: a fuzzer over every declared parameter and one over every
input topic. Throughout, the node runs, answers and publishes finite outputs. Separate nodes
check the control.* keys and the one-line error when ROS security is asked for.
"""

from __future__ import annotations

import math
import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterValue
from rcl_interfaces.srv import SetParameters, SetParametersAtomically
from rclpy.parameter import Parameter
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension
from std_srvs.srv import SetBool, Trigger

from riser_ros.model import Riser, Simulator, load_config
from riser_ros.ros.parameters import PARAMETERS
from test_node_harness import (CONFIG, PLAIN_PARAMS, REPO, STARTUP_TIMEOUT, Client, NodeProcess,
                               diag_values, new_domain, ros_env, warm_up)

N_EL = 40
#: the riser as a structure (no VIV, whose fatigue life WARNs; no top spring, with which the
#: 5 m/s band is plausible)
PARAMS = {**PLAIN_PARAMS, "solver.n_elements": N_EL, "node.diagnostics_rate": 5.0,
          "recording.enabled": False}
INPUT_TYPES = {"current": Vector3Stamped, "current_profile": Float64MultiArray,
               "flow_rate": Float64, "top_tension": Float64, "vessel_offset": Vector3Stamped}


def vector(x: float, y: float = 0.0, z: float = 0.0) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.vector.x, msg.vector.y, msg.vector.z = x, y, z
    return msg


def profile(rows, dims=None) -> Float64MultiArray:
    msg = Float64MultiArray()
    msg.data = [float(v) for v in np.ravel(rows)]
    if dims is not None:
        msg.layout.dim = [MultiArrayDimension(label=lab, size=s, stride=st)
                          for lab, s, st in dims]
    return msg


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    domain = new_domain()
    node = NodeProcess(domain, PARAMS, workdir=tmp_path_factory.mktemp("hardening"))
    client = Client(domain)
    inboxes = {"disp": client.subscribe(Float64MultiArray, "displacements"),
               "diag": client.subscribe(DiagnosticArray, "/diagnostics")}
    pubs = {t: client.publisher(m, t) for t, m in INPUT_TYPES.items()}
    for name, srv in (("reset", Trigger), ("pause", SetBool),
                      ("set_parameters", SetParameters),
                      ("set_parameters_atomically", SetParametersAtomically)):
        client.service(srv, f"/riser_node/{name}")
    ok = client.spin_until(lambda: len(inboxes["disp"]) and len(inboxes["diag"]),
                           STARTUP_TIMEOUT)
    assert ok, f"no outputs from the node; its log:\n{node.log()}"
    # the configured inputs first, so that the best-effort path is matched on both sides
    warm_up(client, inboxes["diag"], {"current": (pubs["current"], vector(0.5)),
                                      "flow_rate": (pubs["flow_rate"], Float64(data=0.0))})
    yield client, node, inboxes, pubs
    client.close()
    assert node.stop(signal.SIGINT, timeout=20.0) == 0, node.log()


def fresh_diag(client, inboxes, n: int = 2) -> dict[str, str]:
    """The /diagnostics values of the n-th message from now (the periods in between done)."""
    diag = inboxes["diag"]
    k = len(diag)
    assert client.spin_until(lambda: len(diag) >= k + n, 10.0), "no /diagnostics"
    return diag_values(diag.last)


def alive(client, node, inboxes) -> None:
    """The node process runs, publishes and answers a service."""
    assert node.proc.poll() is None, f"the node exited; its log:\n{node.log()}"
    k = len(inboxes["disp"])
    assert client.spin_until(lambda: len(inboxes["disp"]) >= k + 5, 10.0), node.log()
    assert client.call(SetBool, "/riser_node/pause", SetBool.Request(data=False)).success


def send_until_counted(client, inboxes, pub, msg, key: str, tries: int = 10) -> dict:
    """Publish ``msg`` (best effort) until /diagnostics' ``key`` grows; the values then."""
    before = int(fresh_diag(client, inboxes, 1).get(key, 0))
    for _ in range(tries):
        pub.publish(msg)
        now = fresh_diag(client, inboxes, 2)
        if int(now.get(key, 0)) > before:
            return now
    raise AssertionError(f"{key} never grew")


# -- defect 1 ----------------------------------------------------------------------------------
def bad_parameter(name: str = "riser.top_tension") -> ParameterMsg:
    return ParameterMsg(name=name, value=ParameterValue(type=42))


def test_a_parameter_of_type_42_is_refused_and_the_node_keeps_running(rig):
    """rclpy's parameter service raised ValueError on a type it does not know, the spin loop
    did not catch it and the node exited 1. Now each such parameter is refused with a
    reason, the others of the request are still set, and the fault is counted."""
    client, node, inboxes, _ = rig
    before = int(fresh_diag(client, inboxes, 1).get("callback errors parameter", 0))
    req = SetParameters.Request(parameters=[
        bad_parameter(), ParameterMsg(name="marker.displacement_scale",
                                      value=ParameterValue(type=3, double_value=2.0))])
    res = client.call(SetParameters, "/riser_node/set_parameters", req)
    assert [r.successful for r in res.results] == [False, True]
    assert "type 42" in res.results[0].reason
    req = SetParametersAtomically.Request(parameters=[bad_parameter("node.publish_rate")])
    res = client.call(SetParametersAtomically, "/riser_node/set_parameters_atomically", req)
    assert not res.result.successful and "type 42" in res.result.reason
    d = fresh_diag(client, inboxes)
    assert int(d["callback errors parameter"]) == before + 2
    assert "type 42" in d["last callback error"]
    alive(client, node, inboxes)
    assert client.get_parameters(["marker.displacement_scale"])[0].double_value == 2.0
    assert client.set_parameters([Parameter("marker.displacement_scale",
                                            value=1.0)])[0].successful


# -- defect 2 ----------------------------------------------------------------------------------
def test_inputs_with_an_implausible_static_state_are_rejected_not_reset_into(rig):
    """A 5 m/s band current (static 443 MPa against a 355 MPa yield) and 0.999 U_cd (a
    static deflection beyond the riser's length) gave 40-50 resets a second; now both are
    refused with reason implausible_static_state, no reset happens, and the node stays on its
    last good input: its state is the static state of config/riser.yaml's 0.5 m/s."""
    client, node, inboxes, pubs = rig
    key = "rejected implausible_static_state"
    resets = fresh_diag(client, inboxes, 1)["solver resets total"]
    send_until_counted(client, inboxes, pubs["current"], vector(5.0), key)
    cfg = load_config(CONFIG, overrides=[f"solver.n_elements={N_EL}",
                                         *(f"{k}={v}" for k, v in PLAIN_PARAMS.items())])
    sim = Simulator(cfg)
    q = 0.999 * sim.riser.critical_flow_speed() * sim.riser.props.inner_area
    send_until_counted(client, inboxes, pubs["flow_rate"], Float64(data=q), key)
    refused = client.set_parameters([Parameter("current.speed", value=5.0)])[0]
    assert not refused.successful and "implausible" in refused.reason
    d = fresh_diag(client, inboxes, 3)
    assert d["solver resets total"] == resets
    # the admitted band current is the core's, derived from the riser: below the 5 m/s sent
    assert float(d["admitted band current [m/s]"]) == pytest.approx(
        sim.band_current_limit(), rel=1e-5)
    assert 1.0 < sim.band_current_limit() < 5.0
    assert float(d["flow rate [m^3/s]"]) == 0.0
    ref = Riser(cfg).static_state().displacement
    last = np.asarray(inboxes["disp"].last.data).reshape(-1, 3)
    # the static state of the discrete equations: round-off only (test_node_nonfinite.py)
    np.testing.assert_allclose(last, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    alive(client, node, inboxes)


# -- defect 6 ----------------------------------------------------------------------------------
def test_a_profile_beyond_max_profile_points_is_refused(rig):
    """A valid 10,000-point profile dropped the real-time factor to 0.67 until another came;
    current.max_profile_points (default 500) now refuses it, reason too_many_points, on the
    topic and as a parameter."""
    client, node, inboxes, pubs = rig
    z = np.linspace(0.0, 13.12, 10_000)
    rows = np.column_stack([z, np.full_like(z, 0.3), np.zeros_like(z)])
    send_until_counted(client, inboxes, pubs["current_profile"], profile(rows),
                       "rejected too_many_points")
    refused = client.set_parameters([Parameter("current.profile", value=list(rows.ravel()))])[0]
    assert not refused.successful and "max_profile_points" in refused.reason
    ok = client.set_parameters([Parameter("current.profile", value=list(rows[::40].ravel()))])
    assert ok[0].successful                  # 250 points: accepted
    assert client.set_parameters([Parameter("current.profile", value=[])])[0].successful
    alive(client, node, inboxes)


# -- defect 7 ----------------------------------------------------------------------------------
def test_a_storm_of_resets_does_not_stop_the_simulated_time(rig):
    """Resets back to back (each call answered before the next): a reset used to drop the
    clock reference, so every tick after one stepped nothing and the simulated time stood
    still. Now the time runs on at the target pace (here: at least a quarter of it, against
    none before) and the storm shows in /diagnostics."""
    client, node, inboxes, _ = rig
    d0 = fresh_diag(client, inboxes, 1)
    t0, w0 = float(d0["simulated time [s]"]), time.monotonic()
    calls = 0
    while time.monotonic() - w0 < 2.0:
        assert client.call(Trigger, "/riser_node/reset", Trigger.Request()).success
        calls += 1
    wall = time.monotonic() - w0
    d = fresh_diag(client, inboxes, 1)
    assert float(d["simulated time [s]"]) - t0 > 0.25 * wall, (d, calls, wall)
    assert int(d["reset requests total"]) >= int(d0["reset requests total"]) + calls
    alive(client, node, inboxes)


# -- defect 8 ----------------------------------------------------------------------------------
def test_pacing_that_asked_for_14_s_ticks_is_bounded_and_can_be_undone(rig):
    """realtime_factor 1000 with max_catchup_steps 1e6 made one tick 14.4 s long (at 100
    elements; each tick owed more than the one before until the cap) and the request to
    undo it timed out. A tick now stops at one timer period of wall time (20 ms) and counts
    the rest as overrun; undoing it is answered at once. (The bound below is 50 periods:
    a tick that long is the defect, not load; here the ticks grew to seconds.)"""
    client, node, inboxes, _ = rig
    res = client.set_parameters([Parameter("node.max_catchup_steps", value=1_000_000),
                                 Parameter("node.realtime_factor", value=1000.0)])
    assert all(r.successful for r in res)
    d = fresh_diag(client, inboxes, 6)
    assert int(d["overrun steps in period"]) > 0
    assert d.get("realtime factor target") == "1000"
    assert float(d["longest tick [ms]"]) < 1000.0, d
    res = client.set_parameters([Parameter("node.realtime_factor", value=1.0),
                                 Parameter("node.max_catchup_steps", value=2000)],
                                timeout=10.0)
    assert all(r.successful for r in res)
    fresh_diag(client, inboxes, 2)
    alive(client, node, inboxes)


def test_a_diagnostics_rate_above_the_publish_rate_gives_no_false_warn(rig):
    """node.diagnostics_rate 40 Hz with publish_rate 10 Hz: three periods in four hold no
    tick and reported a real-time factor of 0, WARN. The pace is now judged between tick
    starts: no WARN for the pace (the node keeps its 1.0)."""
    client, node, inboxes, _ = rig
    res = client.set_parameters([Parameter("node.publish_rate", value=10.0),
                                 Parameter("node.diagnostics_rate", value=40.0)])
    assert all(r.successful for r in res)
    try:
        diag = inboxes["diag"]
        fresh_diag(client, inboxes, 8)           # the periods of the change are past
        k = len(diag)
        assert client.spin_until(lambda: len(diag) >= k + 80, 20.0)
        msgs = [m.status[0] for _, m in diag.items[k:]]
        paced = [s for s in msgs if "real-time factor" in s.message]
        assert not paced, [s.message for s in paced[:3]]
        achieved = [float(diag_values_of(s)["realtime factor achieved"]) for s in msgs]
        assert min(achieved) > 0.5, achieved     # (0 in three periods of four, before)
    finally:
        res = client.set_parameters([Parameter("node.publish_rate", value=50.0),
                                     Parameter("node.diagnostics_rate", value=5.0)])
        assert all(r.successful for r in res)


def diag_values_of(status) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


# -- the probe classes in small form ---------------------------------------------------------
def _wrong_values(name: str, default, spec) -> list:
    """Values of the wrong type or outside the declared interval for one key."""
    out: list = ["text", [1.0, 2.0], True] if not isinstance(default, bool) else ["true", 1, 0.5]
    if isinstance(default, str):
        out = [5, 2.5, True, [1, 2]]
    elif isinstance(default, (tuple, list)):
        out = ["text", 7.0, [True, False], [math.nan, 0.0, 0.0], [0.0, math.inf, 0.0]]
    elif isinstance(default, (int, float)) and not isinstance(default, bool):
        iv = spec.interval
        kind = int if isinstance(default, int) else float
        out += [kind(iv.high * 10 + 1), kind(iv.low - abs(iv.low) - 1)]
        if kind is float:
            out += [math.nan, math.inf, -math.inf, int(default) if default == int(default)
                    else 3]
        else:
            out += [float(default)]
    return out


def test_parameter_fuzzer_over_every_declared_key(rig):
    """Every declared parameter, with values of the wrong type, beyond its interval, NaN and
    infinities, and a ParameterValue of type 42: each set is answered and refused, the
    node's values stay as they were, and it keeps running (probe class 1 of the issue)."""
    client, node, inboxes, _ = rig
    names = [n for n, _, _ in PARAMETERS]
    before = client.get_parameters(names)
    sent = refused = 0
    for name, default, spec in PARAMETERS:
        values = _wrong_values(name, default, spec)
        params = [Parameter(name, value=v) for v in values]
        results = client.set_parameters(params)
        sent += len(results)
        for v, r in zip(values, results):
            assert not r.successful, (name, v)
            refused += 1
    req = SetParameters.Request(parameters=[bad_parameter(n) for n in names])
    res = client.call(SetParameters, "/riser_node/set_parameters", req, timeout=20.0)
    assert len(res.results) == len(names) and not any(r.successful for r in res.results)
    assert refused == sent > 5 * len(names)
    after = client.get_parameters(names)
    assert [(v.type, v.double_value, v.integer_value, v.string_value, v.bool_value,
             list(v.double_array_value)) for v in after] == \
        [(v.type, v.double_value, v.integer_value, v.string_value, v.bool_value,
          list(v.double_array_value)) for v in before]
    alive(client, node, inboxes)


def _fuzzed_input(topic: str, rng: random.Random):
    """A random input message of ``topic``: good, absurd, non-finite or malformed."""
    special = [math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, -1.0, 1e-300]

    def num() -> float:
        return rng.choice(special) if rng.random() < 0.5 else rng.uniform(-20.0, 20.0)
    if topic in ("current", "vessel_offset"):
        return vector(num(), num(), num() if rng.random() < 0.3 else 0.0)
    if topic in ("flow_rate", "top_tension"):
        scale = 0.02 if topic == "flow_rate" else 3000.0
        return Float64(data=num() * (scale if rng.random() < 0.5 else 1.0))
    k = rng.choice([0, 1, 2, 3, 7, 600])
    data = [num() for _ in range(rng.choice([3 * k, 3 * k + 1]))]
    dims = rng.choice([None, [("node", k, 3 * k), ("z_cx_cy", 3, 3)],
                       [("node", k + 1, 3 * k), ("z_cx_cy", 3, 3)], [("z", k, k)]])
    return profile(data, dims)


def test_input_fuzzer_over_every_topic(rig):
    """Seeded random messages on every input topic (probe class 2): every one is accepted or
    rejected with a counted reason, no callback raises, every output stays finite and the
    node keeps running."""
    client, node, inboxes, pubs = rig
    rng = random.Random(20)
    d0 = fresh_diag(client, inboxes, 1)
    k0 = len(inboxes["disp"])
    for _ in range(40):
        for topic, pub in pubs.items():
            pub.publish(_fuzzed_input(topic, rng))
        client.spin_for(0.02)
    pubs["current"].publish(vector(0.5))     # back to the configured inputs
    pubs["flow_rate"].publish(Float64(data=0.0))
    pubs["current_profile"].publish(profile([[0.0, 0.5, 0.0], [5.904, 0.5, 0.0]]))
    d = fresh_diag(client, inboxes, 3)
    rejected = sum(int(d[k]) - int(d0[k]) for k in d if k.startswith("rejected ")
                   and k != "rejected in period")
    assert rejected > 40, d
    assert int(d["callback errors subscription"]) == int(d0["callback errors subscription"])
    assert int(d["callback errors in period"]) == 0
    msgs = [m for _, m in inboxes["disp"].items[k0:]]
    assert len(msgs) > 20 and all(np.isfinite(m.data).all() for m in msgs)
    alive(client, node, inboxes)


# -- security ----------------------------------------------------------------------------------
def test_control_keys_turn_off_the_services_and_runtime_sets(tmp_path):
    """control.services false: no ~/reset, ~/pause, ~/record (the parameter services stay);
    control.parameters_writable false: every set is refused with the reason."""
    domain = new_domain()
    node = NodeProcess(domain, {**PARAMS, "control.services": False,
                                "control.parameters_writable": False}, workdir=tmp_path)
    client = Client(domain)
    diag = client.subscribe(DiagnosticArray, "/diagnostics")
    try:
        assert client.spin_until(lambda: len(diag) >= 2, STARTUP_TIMEOUT), node.log()
        res = client.set_parameters([Parameter("hydro.drag_coefficient", value=1.1)])
        assert not res[0].successful and "control.parameters_writable" in res[0].reason
        services = {name for name, _ in client.node.get_service_names_and_types()}
        assert "/riser_node/set_parameters" in services
        assert not {"/riser_node/reset", "/riser_node/pause", "/riser_node/record"} & services
        assert diag.last.status[0].level == DiagnosticStatus.OK
    finally:
        client.close()
        assert node.stop(signal.SIGINT, timeout=20.0) == 0, node.log()


@pytest.mark.parametrize("module", ["riser_ros.ros.node", "riser_ros.ros.scenario"])
def test_ros_security_requested_but_unavailable_is_one_line(tmp_path, module):
    """ROS_SECURITY_ENABLE with a keystore: the PyPI Fast DDS has no security libraries and
    rcl fails closed. The executables say so in one line and exit 1, no traceback."""
    enclave = tmp_path / "keystore" / "enclaves" / "riser_node"
    enclave.mkdir(parents=True)
    for name in ("identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem",
                 "governance.p7s", "permissions.p7s"):
        (enclave / name).write_text("")
    env = ros_env(new_domain())
    env.update(ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY="Enforce",
               ROS_SECURITY_KEYSTORE=str(tmp_path / "keystore"))
    for enclave_args in (["--enclave", "/riser_node"], []):   # found, and not found
        res = subprocess.run([sys.executable, "-m", module, "--ros-args", "--params-file",
                              str(CONFIG), *enclave_args], env=env, cwd=REPO,
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 1, res.stderr
        assert "Traceback" not in res.stderr, res.stderr
        line = [ln for ln in res.stderr.splitlines() if "security" in ln.lower()
                and ln.startswith(module.rsplit(".", 1)[-1].replace("node", "riser_node")
                                  .replace("scenario", "riser_scenario"))]
        assert len(line) == 1, res.stderr
        assert "docs/security.md" in line[0]


def test_the_permissions_template_grants_every_topic_of_the_table_to_its_enclave():
    """config/security/permissions.xml names the run format's topics (DDS names rt/...): the
    node publishes every output and subscribes to every input, the inputs enclave publishes
    the inputs only, and only the operator publishes service requests to the node."""
    import xml.etree.ElementTree as ET
    from riser_ros.recording import run_format as rf
    root = ET.parse(REPO / "config" / "security" / "permissions.xml").getroot()
    grants = {g.get("name"): g for g in root.iter("grant")}
    assert set(grants) == {"/riser_ros/riser_node", "/riser_ros/inputs",
                           "/riser_ros/operator"}

    def topics(grant, kind):
        return {t.text for t in grants[grant].find("allow_rule").find(kind).iter("topic")}
    dds = {t.name: "rt/" + t.name.lstrip("/") for t in rf.TOPICS}
    node_pub, node_sub = topics("/riser_ros/riser_node", "publish"), \
        topics("/riser_ros/riser_node", "subscribe")
    assert {dds[t.name] for t in rf.OUTPUTS} <= node_pub
    assert {dds[t.name] for t in rf.INPUTS} <= node_sub
    assert {dds[t.name] for t in rf.INPUTS} <= topics("/riser_ros/inputs", "publish")
    assert not any(t.startswith("rq/") for t in topics("/riser_ros/inputs", "publish"))
    assert "rq/riser_node/*Request" in topics("/riser_ros/operator", "publish")
    assert "rq/riser_node/*Request" in node_sub and "rr/riser_node/*Reply" in node_pub
    for g in grants.values():
        assert g.find("subject_name").text == f"CN={g.get('name')}"
        assert g.find("default").text == "DENY"
