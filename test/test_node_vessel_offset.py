"""riser_node over real DDS: the vessel_offset input moves the top pin; bad offsets are
rejected and counted (the recording and replay of the input: test_top_motion.py).

One node subprocess (20 elements, gravity 0 so that the static shape under an offset is the
straight line u = Delta z / L of docs/physics.md §5, 4x real time, diagnostics at 5 Hz).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from test_node_harness import (PLAIN_PARAMS, STARTUP_TIMEOUT, Client, NodeProcess,
                               diag_values, new_domain, warm_up)

LENGTH = 13.12
PARAMS = {**PLAIN_PARAMS, "solver.n_elements": 20, "fluid.gravity": 0.0, "current.speed": 0.0,
          "node.realtime_factor": 4.0, "node.diagnostics_rate": 5.0}


def offset_msg(x: float, y: float, z: float = 0.0) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.vector.x, msg.vector.y, msg.vector.z = x, y, z
    return msg


def displacement(msg) -> np.ndarray:
    return np.asarray(msg.data).reshape([d.size for d in msg.layout.dim])


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    domain = new_domain()
    node = NodeProcess(domain, PARAMS, workdir=tmp_path_factory.mktemp("vessel"))
    client = Client(domain)
    disp = client.subscribe(Float64MultiArray, "displacements")
    diag = client.subscribe(DiagnosticArray, "/diagnostics")
    pub = client.publisher(Vector3Stamped, "vessel_offset")
    ok = client.spin_until(lambda: len(disp) and len(diag) and pub.get_subscription_count(),
                           STARTUP_TIMEOUT)
    assert ok, f"node outputs never arrived; node log:\n{node.log()}"
    warm_up(client, diag, {"vessel_offset": (pub, offset_msg(0.0, 0.0))})
    yield client, node, disp, diag, pub
    client.close()
    assert node.stop() == 0, node.log()


def test_vessel_offset_moves_the_top_node_and_reset_gives_the_straight_line(rig):
    """A step (top.ramp_time 0) of the offset to (0.3, -0.2) m puts the top node there at
    once (to round-off); ~/reset then gives the static state with the prescribed top:
    u = Delta z / L exactly (round-off bound 1e-9 m)."""
    client, _, disp, _, pub = rig
    target = np.array([0.3, -0.2])

    def at_top() -> bool:
        return len(disp) > 0 and np.abs(displacement(disp.last)[-1, :2] - target).max() < 1e-12
    for _ in range(10):                 # best effort: resend until the node has it
        pub.publish(offset_msg(*target))
        if client.spin_until(at_top, 2.0):
            break
    assert at_top()
    res = client.call(Trigger, "/riser_node/reset", Trigger.Request())
    assert res.success
    z = np.linspace(0.0, LENGTH, 21)
    n = len(disp)
    assert client.spin_until(lambda: len(disp) > n, 5.0)
    d = displacement(disp.items[n][1])
    assert np.abs(d[:, :2] - np.outer(z / LENGTH, target)).max() < 1e-9


@pytest.mark.parametrize("msg, reason", [
    (offset_msg(math.nan, 0.0), "non_finite"),
    (offset_msg(0.1, 0.0, math.inf), "non_finite"),
    (offset_msg(1.0, 1.0), "absurd_offset"),      # |offset| 1.41 m > 0.1 L = 1.312 m
])
def test_bad_offsets_are_rejected_counted_and_the_top_stays(rig, msg, reason):
    client, _, disp, diag, pub = rig
    before = diag_values(diag.last)
    top = displacement(disp.last)[-1, :2].copy()
    key = f"rejected {reason}"
    counted = False
    for _ in range(10):
        pub.publish(msg)
        n = len(diag)
        if client.spin_until(lambda: len(diag) > n + 1, 3.0):
            now = diag_values(diag.last)
            if int(now[key]) > int(before[key]):
                counted = True
                break
    assert counted, f"{reason}: not counted"
    assert np.array_equal(displacement(disp.last)[-1, :2], top)
    assert float(now["top displacement x [m]"]) == top[0]
