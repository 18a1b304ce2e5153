"""riser_node's limits: a typo in its parameters stops it by name, an absurd top tension is
rejected (and counted) instead of overflowing the solver, and a pace it cannot hold turns
/diagnostics WARN."""

from __future__ import annotations

import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_msgs.msg import Float64, Float64MultiArray

from test_node_harness import (CONFIG, REPO, STARTUP_TIMEOUT, Client, NodeProcess, diag_values,
                               new_domain, ros_env)


def test_an_unknown_parameter_stops_the_node_naming_the_nearest_key(tmp_path):
    """`riser sim` refuses the same file; the node used to run on the default instead."""
    domain = new_domain()
    bad = tmp_path / "typo.yaml"
    bad.write_text(CONFIG.read_text().replace("      top_tension: 1000.0",
                                              "      top_tensoin: 1000.0"))
    for args in (["--params-file", str(bad)],
                 ["--params-file", str(CONFIG), "-p", "riser.lenght:=3.0"]):
        proc = subprocess.run([sys.executable, "-m", "riser_ros.ros.node", "--ros-args", *args],
                              env=ros_env(domain), cwd=REPO, capture_output=True, text=True,
                              timeout=120)
        assert proc.returncode == 1, proc.stderr
        assert "unknown configuration key (did you mean riser." in proc.stderr, proc.stderr
        assert "Traceback" not in proc.stderr
    assert "riser.top_tensoin" in subprocess.run(
        [sys.executable, "-m", "riser_ros.cli", "static", str(bad)], cwd=REPO,
        capture_output=True, text=True, timeout=120).stderr


def test_absurd_top_tension_is_rejected_and_an_unreachable_pace_warns(tmp_path):
    """realtime_factor 1000 with 100 elements asks for 1e6 steps/s, far beyond this machine:
    the achieved factor stays below 0.9 x 1000, so every period after the first is WARN with
    the reason. 1e300 N on top_tension is rejected as absurd_tension and the state stays
    plausible (|w| far below a metre)."""
    domain = new_domain()
    node = NodeProcess(domain, {"node.realtime_factor": 1000.0, "node.diagnostics_rate": 4.0,
                                "recording.enabled": False}, workdir=tmp_path)
    client = Client(domain)
    try:
        diag = client.subscribe(DiagnosticArray, "/diagnostics")
        disp = client.subscribe(Float64MultiArray, "displacements")
        top = client.publisher(Float64, "top_tension")

        def slow_warnings():
            return [d for _, d in diag.items if d.status[0].level == DiagnosticStatus.WARN
                    and "real-time factor" in d.status[0].message]
        assert client.spin_until(lambda: len(slow_warnings()) >= 2, 4 * STARTUP_TIMEOUT), (
            node.log())
        values = diag_values(slow_warnings()[-1])
        assert float(values["realtime factor achieved"]) < 900.0

        def rejected() -> int:
            return int(diag_values(diag.last)["rejected absurd_tension"]) if len(diag) else 0
        assert client.spin_until(lambda: (top.publish(Float64(data=1e300)) or True)
                                 and rejected() > 0, STARTUP_TIMEOUT), node.log()
        last = diag_values(diag.last)
        assert float(last["top tension [N]"]) == 1000.0
        assert int(last["solver resets total"]) == 0
        w = [abs(v) for v in disp.last.data[2::3]]
        assert max(w) < 1.0
    finally:
        client.close()
        rc = node.stop()
    assert rc == 0, node.log()
