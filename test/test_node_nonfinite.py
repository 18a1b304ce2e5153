"""A non-finite solver state: the node resets to static, counts it, reports ERROR, and never
publishes the bad state.

The node runs in this process (a NaN state cannot be provoked through the validated inputs). A
load hook on its simulator (``Simulator.add_hook``) adds an infinite or NaN load at one node in
one solve, so the real step makes the state non-finite.
"""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import Marker

from riser_ros.model import Riser, load_config
from riser_ros.ros.node import RiserNode
from test_node_harness import (CONFIG, PLAIN_PARAMS, RELIABLE, STARTUP_TIMEOUT, Inbox,
                               diag_values, new_domain, ros_value)

N_EL = 40
#: After the reset the state is the static equilibrium of the discrete equations (the same
#: stiffness, and drag at zero velocity is the static drag), so it departs from the static
#: solution by round-off only: measured 5e-14 x the largest displacement over 1 s of steps
#: (Simulator of config/riser.yaml at 40 elements). Bound: 1e-12 relative.
STATIC_RTOL = 1e-12
#: Outputs to see after the fault before judging [-] (0.4 s at 50 Hz).
AFTER = 20


class NonFiniteLoad:
    """A load hook adding ``value`` [N/m] in x at the middle node in its first solve only."""

    def __init__(self, value: float) -> None:
        self.value = value
        self.fired_at: float | None = None  # simulated time of that solve [s]

    def before_solve(self, sim, force: np.ndarray) -> None:
        """``force`` (2, n_nodes) [N/m], plane-major."""
        if self.fired_at is None:
            self.fired_at = sim.time
            force[0, force.shape[1] // 2] += self.value

    def after_solve(self, sim) -> None:
        pass


def finite(msg) -> bool:
    if isinstance(msg, Marker):
        return bool(np.isfinite([(p.x, p.y, p.z) for p in msg.points]).all())
    return bool(np.isfinite(msg.data).all())


@pytest.mark.parametrize("value", [np.inf, np.nan], ids=["inf", "nan"])
def test_non_finite_state_resets_to_static_and_reports_error(value):
    ctx = Context()
    rclpy.init(context=ctx, domain_id=new_domain())
    plain = [a for k, v in PLAIN_PARAMS.items() for a in ("-p", f"{k}:={ros_value(v)}")]
    node = RiserNode(context=ctx, cli_args=["--ros-args", "--params-file", str(CONFIG), "-p",
                                            f"solver.n_elements:={N_EL}", "-p",
                                            "node.diagnostics_rate:=10.0", "-p",
                                            "recording.enabled:=false", *plain])
    probe = Node("probe", context=ctx)
    outputs = {topic: Inbox() for topic in ("displacements", "bending_moments", "tension",
                                            "riser_marker")}
    for topic, inbox in outputs.items():
        probe.create_subscription(Marker if topic == "riser_marker" else Float64MultiArray,
                                  topic, inbox, RELIABLE)
    diag = Inbox()
    probe.create_subscription(DiagnosticArray, "/diagnostics", diag, RELIABLE)
    disp = outputs["displacements"]
    exe = SingleThreadedExecutor(context=ctx)
    exe.add_node(node)
    exe.add_node(probe)
    sim = node.simulator
    hook = NonFiniteLoad(value)

    def spin_until(pred) -> bool:
        for _ in range(int(STARTUP_TIMEOUT / 0.01)):
            if pred():
                return True
            exe.spin_once(timeout_sec=0.01)
        return pred()
    try:
        assert spin_until(lambda: len(disp) >= 3 and len(diag) >= 1), "the node never published"
        n_before, d_before = len(disp), len(diag)
        sim.add_hook(hook)

        def reset_seen() -> bool:
            return (hook.fired_at is not None and len(disp) >= n_before + AFTER
                    and len(diag) > d_before
                    and diag_values(diag.last)["solver resets total"] == "1")
        assert spin_until(reset_seen), "no reset reported"
        sim.remove_hook(hook)
        # nothing non-finite was ever published
        for topic, inbox in outputs.items():
            bad = [i for i, (_, msg) in enumerate(inbox.items) if not finite(msg)]
            assert not bad, f"{topic}: non-finite messages {bad} of {len(inbox)}"
        # the period of the reset says ERROR and counts it; the count is 1 from then on
        after = [diag_values(m) | {"level": m.status[0].level, "message": m.status[0].message}
                 for _, m in diag.items[d_before:]]
        errors = [d for d in after if d["level"] == DiagnosticStatus.ERROR]
        assert len(errors) == 1, [d["level"] for d in after]
        assert errors[0]["solver resets in period"] == "1"
        assert "non-finite" in errors[0]["message"]
        assert all(d["solver resets total"] == "1" for d in after[after.index(errors[0]):])
        # every output after the fault is the static state of the configured current
        cfg = load_config(CONFIG, overrides=[f"solver.n_elements={N_EL}",
                                             *(f"{k}={v}" for k, v in PLAIN_PARAMS.items())])
        ref = Riser(cfg).static_state().displacement
        scale = np.abs(ref).max()
        for _, msg in disp.items[n_before:]:
            np.testing.assert_allclose(np.asarray(msg.data).reshape(-1, 3), ref, rtol=0,
                                       atol=STATIC_RTOL * scale)
        # and the simulated time went on through the reset
        assert sim.time > hook.fired_at
    finally:
        exe.shutdown()
        probe.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
