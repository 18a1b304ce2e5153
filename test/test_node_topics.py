"""riser_node over real DDS: layouts, the current step, the flow ramp, input rejection.

One node subprocess for the module (40 elements, 4x real time, 3 s flow ramps, diagnostics at
5 Hz); expectations come from the core (static state) and from closed forms of docs/physics.md §3.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension
from std_srvs.srv import SetBool
from test_node_harness import (CONFIG, LATCHED, PLAIN_PARAMS, STARTUP_TIMEOUT, Client, NodeProcess,
                               diag_values, new_domain, warm_up)
from visualization_msgs.msg import Marker

from riser_ros.model import Riser, load_config
from riser_ros.model.loads.current_field import CurrentField

N_EL = 40
RTF = 4.0
RAMP = 3.0
PARAMS = {**PLAIN_PARAMS, "solver.n_elements": N_EL, "current.speed": 0.0,
          "node.realtime_factor": RTF,
          "flow.ramp_time": RAMP, "node.diagnostics_rate": 5.0}


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    domain = new_domain()
    node = NodeProcess(domain, PARAMS, workdir=tmp_path_factory.mktemp("rig"))
    client = Client(domain)
    inboxes = {
        "disp": client.subscribe(Float64MultiArray, "displacements"),
        "moment": client.subscribe(Float64MultiArray, "bending_moments"),
        "tension": client.subscribe(Float64MultiArray, "tension"),
        "marker": client.subscribe(Marker, "riser_marker"),
        "diag": client.subscribe(DiagnosticArray, "/diagnostics"),
    }
    pubs = {"current": client.publisher(Vector3Stamped, "current"),
            "current_profile": client.publisher(Float64MultiArray, "current_profile"),
            "flow_rate": client.publisher(Float64, "flow_rate"),
            "top_tension": client.publisher(Float64, "top_tension")}
    client.service(SetBool, "/riser_node/pause")
    ok = client.spin_until(lambda: all(len(i) for i in inboxes.values())
                           and all(p.get_subscription_count() for p in pubs.values()),
                           STARTUP_TIMEOUT)
    assert ok, f"node outputs never arrived; node log:\n{node.log()}"
    warm_up_inputs(client, inboxes, pubs)
    yield client, node, inboxes, pubs
    client.close()
    rc = node.stop()
    assert rc == 0, node.log()


def warm_up_inputs(client, inboxes, pubs):
    """Send each input its present value until the node has one from every topic: a
    best-effort subscriber may drop samples until discovery has completed on its side."""
    neutral = {"current": current_msg(0.0, 0.0),
               "current_profile": _profile([0.0, 0.0, 0.0]),
               "flow_rate": Float64(data=0.0), "top_tension": Float64(data=1000.0)}
    warm_up(client, inboxes["diag"], {t: (pubs[t], msg) for t, msg in neutral.items()})


def config():
    return load_config(CONFIG, overrides=[f"{k}={v}" for k, v in PARAMS.items()])


def current_msg(x, y, z=0.0):
    msg = Vector3Stamped()
    msg.vector.x, msg.vector.y, msg.vector.z = x, y, z
    return msg


def reshape(msg):
    return np.asarray(msg.data).reshape([d.size for d in msg.layout.dim])


def latest_diag(client, inboxes, after_count=None):
    """Values of a diagnostics message received after the present ones."""
    n = len(inboxes["diag"]) if after_count is None else after_count
    assert client.spin_until(lambda: len(inboxes["diag"]) > n, 5.0), "no diagnostics"
    return diag_values(inboxes["diag"].last)


def pause(client, on: bool) -> float:
    """Pause or resume; the simulated time [s] from the answer."""
    resp = client.call(SetBool, "/riser_node/pause", SetBool.Request(data=on))
    assert resp.success, resp.message
    return float(resp.message.split("simulated time")[1].split()[0])


def test_layouts_carry_labels_and_sizes(rig):
    client, _, inboxes, _ = rig
    n = N_EL + 1
    for key, label, cols in (("disp", "u_v_w", 3), ("moment", "mx_my", 2),
                             ("tension", "effective_wall", 2)):
        msg = inboxes[key].last
        dims = [(d.label, d.size, d.stride) for d in msg.layout.dim]
        assert dims == [("node", n, n * cols), (label, cols, cols)], key
        assert msg.layout.data_offset == 0 and len(msg.data) == n * cols
    marker = inboxes["marker"].last
    assert marker.type == Marker.LINE_STRIP and marker.header.frame_id == "riser"
    assert len(marker.points) == n


def test_node_elevations_reach_a_late_subscriber(rig):
    client, _, _, _ = rig
    late = client.subscribe(Float64MultiArray, "node_elevations", LATCHED)
    assert client.spin_until(lambda: len(late) > 0, 10.0), "no node_elevations (transient local)"
    msg = late.last
    assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == [("node", N_EL + 1, N_EL + 1)]
    # the mesh is uniform from the bottom pin (z = 0) to the top (z = L)
    np.testing.assert_allclose(msg.data, np.linspace(0.0, 13.12, N_EL + 1), rtol=0, atol=1e-12)


def test_current_step_grows_in_x_and_settles_at_the_static_state(rig):
    client, _, inboxes, pubs = rig
    pause(client, True)
    client.spin_for(0.3)                       # drain what was in flight
    before = reshape(inboxes["disp"].last)
    n0 = len(inboxes["diag"])
    pubs["current"].publish(current_msg(0.5, 0.0))
    assert client.spin_until(
        lambda: len(inboxes["diag"]) > n0 and diag_values(inboxes["diag"].last)[
            "age current [s]"] != "never", 5.0), "current not received"
    k0 = len(inboxes["disp"])
    t_resume = pause(client, False)
    assert client.spin_until(lambda: len(inboxes["disp"]) >= k0 + 2, 5.0)
    # within two publish periods (of ROS time, i.e. 2 x 4 x 20 ms of simulated time) the
    # in-line (x) displacement grows where the current acts and nothing moves in y
    first_two = [reshape(m) for _, m in inboxes["disp"].items[k0:k0 + 2]]
    du = first_two[1][:, 0] - before[:, 0]
    band = np.linspace(0.0, 13.12, N_EL + 1) <= 5.904
    assert du[band][1:].min() > 1e-4, du
    assert np.abs(first_two[1][:, 1]).max() < 1e-12
    # settle: 6 s of simulated time later, within 2 % of the core's static state under the
    # band the message sets (0.5 m/s over the configured z_min..z_max, its edge sharp)
    cfg = config()
    riser = Riser(cfg)
    band = CurrentField.band(cfg.riser.length, 0.5, 0.0, cfg.current.z_min, cfg.current.z_max)
    ref = riser.static_state(current=band).displacement
    assert client.spin_until(lambda: float(diag_values(inboxes["diag"].last)[
        "simulated time [s]"]) > t_resume + 6.0, 10.0)
    client.spin_for(0.1)
    last = reshape(inboxes["disp"].last)
    err = np.abs(last - ref).max() / np.abs(ref[:, 0]).max()
    assert err < 0.02, f"relative difference to the static state {err:.4f}"   # spec: 2 %
    # regression: the core stepped the same way (Simulator, the same message applied by
    # riser_ros.recording.inputs.apply_input) is within 3.5e-5 at 6 s, at most 1.3e-4 between
    # 5 and 9 s of the decaying transient (a node reading the smeared band was off by 3.1 %)
    assert err < 2e-3, f"relative difference to the static state {err:.2e}"
    assert last[:, 0].max() == pytest.approx(ref[:, 0].max(), rel=0.02)


def _tension_profiles(cfg, q_from, q_to):
    """Closed forms (docs/physics.md §3, zero gauge pressures at the top) of the effective tension
    (steady, during the ramp) and the wall tension [N] at the 41 nodes."""
    r = cfg.riser
    f = cfg.fluid
    z = np.linspace(0.0, r.length, N_EL + 1)
    depth = r.length - z
    a_i = math.pi * r.inner_diameter ** 2 / 4
    a_o = math.pi * r.outer_diameter ** 2 / 4
    m_i = f.contents_density * a_i
    m_total = r.mass_per_length                  # includes the contents
    w_s = (m_total - f.water_density * a_o) * f.gravity
    steady = r.top_tension - w_s * depth
    accel = (q_to - q_from) / a_i / RAMP         # dU/dt [m/s^2]
    ramp = steady - m_i * accel * depth
    p_i = f.contents_density * f.gravity * depth          # hydrostatic, zero at the top
    p_o = f.water_density * f.gravity * depth
    wall = steady + p_i * a_i - p_o * a_o
    return steady, ramp, wall


@pytest.mark.parametrize("q_from, q_to", [(0.0, 0.005), (0.005, 0.0)])
def test_flow_ramp_changes_the_effective_tension_as_predicted(rig, q_from, q_to):
    client, _, inboxes, pubs = rig
    cfg = config()
    steady, ramp, wall = _tension_profiles(cfg, q_from, q_to)
    # the core agrees with the closed form (a cross-check of the reference itself)
    riser = Riser(cfg)
    np.testing.assert_allclose(riser.effective_tension(), steady, rtol=1e-12)
    k0 = len(inboxes["tension"])
    pubs["flow_rate"].publish(Float64(data=q_to))
    seen_ramp = []

    def done():
        msgs = [reshape(m) for _, m in inboxes["tension"].items[k0:]]
        flags = [np.abs(t[:, 0] - ramp).max() < 1e-6 for t in msgs]
        seen_ramp[:] = flags
        return any(flags) and not flags[-1]      # the ramp came and went
    assert client.spin_until(done, 10.0), "no ramp seen in the published tension"
    msgs = [reshape(m) for _, m in inboxes["tension"].items[k0:]]
    for t in msgs:
        # the effective tension is the steady one or the ramp one, never anything else
        assert min(np.abs(t[:, 0] - steady).max(), np.abs(t[:, 0] - ramp).max()) < 1e-6
        # dU/dt enters p_i A_i too: the wall tension does not change during the ramp
        np.testing.assert_allclose(t[:, 1], wall, rtol=0, atol=1e-6)
    assert sum(seen_ramp) >= 1   # (about 37 at 4x real time and 50 Hz; fewer if the CPU is busy)
    d = latest_diag(client, inboxes)
    assert float(d["flow rate [m^3/s]"]) == pytest.approx(q_to, abs=1e-12)


BAD_PROFILE = [0.0, 0.5, 0.0, 5.0, 0.5, 0.0]


def _profile(data, dims=()):
    msg = Float64MultiArray()
    msg.data = [float(v) for v in data]
    msg.layout.dim = [MultiArrayDimension(label=l, size=s, stride=st) for l, s, st in dims]
    return msg


BAD_INPUTS = [
    ("current", current_msg(math.nan, 0.0), "non_finite"),
    ("current", current_msg(0.0, math.inf), "non_finite"),
    ("current", current_msg(0.5, 0.0, math.nan), "non_finite"),
    ("current", current_msg(20.0, 0.0), "absurd_current"),
    ("current_profile", _profile(BAD_PROFILE + [1.0]), "wrong_size"),
    ("current_profile", _profile(BAD_PROFILE, [("z", 3, 9), ("z_cx_cy", 3, 3)]), "wrong_size"),
    ("current_profile", _profile(BAD_PROFILE, [("z", 6, 6)]), "wrong_size"),
    ("current_profile", _profile([0.0, math.nan, 0.0, 5.0, 0.5, 0.0]), "non_finite"),
    ("current_profile", _profile([0.0, 15.0, 0.0, 5.0, 0.5, 0.0]), "absurd_current"),
    ("current_profile", _profile([5.0, 0.5, 0.0, 1.0, 0.5, 0.0]), "invalid"),
    ("flow_rate", Float64(data=math.nan), "non_finite"),
    ("flow_rate", Float64(data=-math.inf), "non_finite"),
    ("flow_rate", Float64(data=0.05), "divergence"),     # 283 m/s, U_cd is about 70 m/s
    ("flow_rate", Float64(data=-0.05), "divergence"),
    ("top_tension", Float64(data=math.nan), "non_finite"),
    ("top_tension", Float64(data=100.0), "tension"),     # w_s L = 158 N: T_e < 0 at the bottom
    ("top_tension", Float64(data=-5.0), "tension"),
    ("top_tension", Float64(data=1e300), "absurd_tension"),  # beyond the yield load 8875 N
]


def test_inputs_follow_the_live_parameters():
    """Without DDS: the node applies an input with its live runtime parameters (passed to
    riser_ros.ros.messages.apply_input), not the simulator's start-up config: a profile
    message read per bin after current.profile_interpolation became bins (held from midway to
    midway between its points), a vessel offset reached over the live top.ramp_time."""
    from riser_ros.model import Simulator
    from riser_ros.ros.messages import apply_input
    sim = Simulator(config())                       # start-up: linear, top.ramp_time 0
    z = sim.riser.z
    table = [0.0, 0.2, 0.0, 6.0, 0.6, 0.0, 13.12, 0.0, 0.0]
    apply_input(sim, "current_profile", _profile(table), profile_interpolation="bins")
    bins = np.where(z < 3.0, 0.2, np.where(z < 9.56, 0.6, 0.0))   # no node on 3.0 or 9.56
    np.testing.assert_allclose(sim.current[:, 0], bins, rtol=0, atol=1e-15)
    apply_input(sim, "current_profile", _profile(table))          # default: the config's
    np.testing.assert_allclose(sim.current[:, 0], np.interp(z, [0.0, 6.0, 13.12],
                                                            [0.2, 0.6, 0.0]),
                               rtol=0, atol=1e-15)
    msg = Vector3Stamped()
    msg.vector.x = 0.1
    apply_input(sim, "vessel_offset", msg, offset_ramp_time=2.0)
    assert np.abs(sim.top_displacement).max() < 1e-15             # the ramp starts
    sim.advance(2.0)
    np.testing.assert_allclose(sim.top_displacement, [0.1, 0.0], rtol=0, atol=1e-12)


def test_bad_inputs_are_rejected_and_counted(rig):
    client, _, inboxes, pubs = rig
    pubs["flow_rate"].publish(Float64(data=0.0))
    client.spin_for(0.5)
    base = latest_diag(client, inboxes)
    saw_warn = False
    k0 = len(inboxes["disp"])
    for topic, msg, reason in BAD_INPUTS:
        before = latest_diag(client, inboxes)
        key = f"rejected {reason}"
        counted = False
        for _ in range(10):                     # best-effort input: resend until counted
            pubs[topic].publish(msg)
            n = len(inboxes["diag"])
            if client.spin_until(lambda: len(inboxes["diag"]) > n + 1, 3.0):
                now = diag_values(inboxes["diag"].last)
                if int(now[key]) > int(before[key]):
                    counted = True
                    break
        assert counted, f"{topic} {reason}: not counted"
        for other in ("non_finite", "wrong_size", "absurd_current", "divergence", "tension",
                      "absurd_tension", "invalid"):
            if other != reason:
                assert now[f"rejected {other}"] == before[f"rejected {other}"], (topic, reason)
        saw_warn |= any(m.status[0].level == DiagnosticStatus.WARN
                        for _, m in inboxes["diag"].items[-3:])
    assert saw_warn, "no WARN level after rejections"
    # the node kept running on its last good inputs, and published finite values throughout
    after = latest_diag(client, inboxes)
    assert float(after["top tension [N]"]) == 1000.0
    assert float(after["flow rate [m^3/s]"]) == float(base["flow rate [m^3/s]"])
    assert float(after["simulated time [s]"]) > float(base["simulated time [s]"])
    msgs = [m for _, m in inboxes["disp"].items[k0:]]
    assert len(msgs) > 50
    assert all(np.isfinite(m.data).all() for m in msgs)
    assert all(np.isfinite(m.data).all() for _, m in inboxes["tension"].items[k0:])
