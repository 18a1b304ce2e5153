"""At realtime_factor 0 the node's outputs are the Simulator's, step for step.

The node runs as fast as possible and publishes every publish period of simulated time. The
test pauses it, sends a current step, resumes, collects outputs, pauses again, and replays the
same inputs on a Simulator driven directly: every published displacement equals the
Simulator's at a publish boundary (in order), and the marker stamped with simulated time t
equals the Simulator advanced to the same step count, to 1e-12 m.
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool
from visualization_msgs.msg import Marker

from riser_ros.model import Simulator, load_config
from test_node_harness import (CONFIG, PLAIN_PARAMS, STARTUP_TIMEOUT, Client, NodeProcess,
                               diag_values, new_domain)

PARAMS = {**PLAIN_PARAMS, "solver.n_elements": 40, "current.speed": 0.0,
          "node.realtime_factor": 0.0,
          "node.publish_rate": 10.0, "node.diagnostics_rate": 5.0}
EVERY = 100                      # steps per publish: 1 / (10 Hz x 1 ms)
CURRENT = (0.3, 0.1)             # [m/s]
TOL = 1e-12                      # [m]


def _pause(client, on):
    resp = client.call(SetBool, "/riser_node/pause", SetBool.Request(data=on))
    assert resp.success, resp.message
    return float(resp.message.split("simulated time")[1].split()[0])


def test_realtime_factor_0_reproduces_the_simulator(tmp_path):
    domain = new_domain()
    node = NodeProcess(domain, PARAMS, workdir=tmp_path)
    client = Client(domain)
    try:
        disp = client.subscribe(Float64MultiArray, "displacements")
        marker = client.subscribe(Marker, "riser_marker")
        clock = client.subscribe(Clock, "/clock")
        diag = client.subscribe(DiagnosticArray, "/diagnostics")
        pub = client.publisher(Vector3Stamped, "current")
        client.service(SetBool, "/riser_node/pause")
        started = client.spin_until(lambda: len(disp) and len(diag) and len(marker),
                                    STARTUP_TIMEOUT)
        assert started, node.log()
        t_pause = _pause(client, True)
        client.spin_for(0.3)
        msg = Vector3Stamped()
        msg.vector.x, msg.vector.y = CURRENT
        heard = False
        for _ in range(40):                        # best effort: resend while paused
            pub.publish(msg)
            n = len(diag)
            client.spin_until(lambda: len(diag) > n, 1.0)
            if diag_values(diag.last)["age current [s]"] != "never":
                heard = True
                break
        assert heard, "the node never received the current"
        k_disp, k_marker, k_clock = len(disp), len(marker), len(clock)
        _pause(client, False)
        assert client.spin_until(lambda: len(disp) >= k_disp + 30, 20.0)
        t_end = _pause(client, True)
        client.spin_for(0.3)
    finally:
        client.close()
        node.stop()

    dt = 0.001
    n0 = int(round(t_pause / dt))
    assert n0 % EVERY == 0, "paused between publish boundaries"
    n_pub = int(round((t_end - t_pause) / dt)) // EVERY
    cfg = load_config(CONFIG, overrides=[f"{k}={v}" for k, v in PARAMS.items()])
    sim = Simulator(cfg)
    sim.step(n0)
    sim.set_current(CURRENT)
    ref, stamps = [], []
    for _ in range(n_pub):
        sim.step(EVERY)
        ref.append(sim.displacements.copy())
        stamps.append(int(round(sim.time * 1e9)))
    index = {s: i for i, s in enumerate(stamps)}

    # displacements: each one is the Simulator's at some boundary, in increasing order
    got = [np.asarray(m.data).reshape(-1, 3) for _, m in disp.items[k_disp:]]
    assert len(got) >= 30
    matched = []
    j = 0
    for g in got:
        while j < n_pub and np.abs(ref[j] - g).max() > TOL:
            j += 1
        assert j < n_pub, "a published displacement matches no Simulator state at a boundary"
        matched.append(j)
        j += 1
    assert len(set(matched)) == len(got)
    assert max(np.abs(ref[k]).max() for k in matched) > 0.01   # a real transient, not zeros

    # the marker stamped with simulated time t holds the Simulator's state at that step
    z = sim.riser.z
    markers = [m for _, m in marker.items[k_marker:]]
    assert len(markers) >= 10
    for mk in markers:
        ns = mk.header.stamp.sec * 1_000_000_000 + mk.header.stamp.nanosec
        assert ns in index, f"marker stamp {ns} ns is not a publish boundary"
        d = ref[index[ns]]
        pts = np.array([[p.x, p.y, p.z] for p in mk.points])
        assert np.abs(pts[:, :2] - d[:, :2]).max() <= TOL
        assert np.abs(pts[:, 2] - (z + d[:, 2])).max() <= TOL
    # /clock carries the same simulated time
    clocks = [c.clock.sec * 1_000_000_000 + c.clock.nanosec for _, c in clock.items[k_clock:]]
    assert clocks and all(c in index for c in clocks)
