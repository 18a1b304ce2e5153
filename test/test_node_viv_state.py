"""riser_node's live mode monitor over real DDS: the ``viv_state`` topic, its /diagnostics and
its recording, which ``riser replay`` reproduces with difference 0 (a run driven by a current
message, at 30 deg, so the in-line and cross-flow split follows the topic's direction).

The Delta Flume riser with VIV at 0.6 m/s moves at about 0.2 D_o cross-flow (``riser sim``
of the same case), far above the monitor's stillness threshold (1e-6 D_o).
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from std_msgs.msg import Float64MultiArray

from riser_ros.analysis.replay import replay
from riser_ros.recording import run_format as rf
from riser_ros.model import load_config
from test_node_harness import (CONFIG, STARTUP_TIMEOUT, Client, NodeProcess, diag_values,
                               new_domain, warm_up)

N_EL = 40
WINDOW = 4.0                   # [s] of simulated time
PARAMS = {"solver.n_elements": N_EL, "viv.enabled": True, "current.speed": 0.0,
          "node.realtime_factor": 4.0, "node.diagnostics_rate": 4.0,
          "viv.monitor_window": WINDOW, "viv.monitor_rate": 2.0}
KEYS = ("mode", "frequency [Hz]", "max RMS A/D", "max RMS elevation [m]")


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def test_viv_state_is_published_diagnosed_recorded_and_replayed(tmp_path):
    domain = new_domain()
    node = NodeProcess(domain, PARAMS, workdir=tmp_path)
    client = Client(domain)
    try:
        states = client.subscribe(Float64MultiArray, "viv_state")
        diag = client.subscribe(DiagnosticArray, "/diagnostics")
        current = client.publisher(Vector3Stamped, "current")
        msg = Vector3Stamped()
        msg.vector.x, msg.vector.y = 0.6 * math.cos(math.radians(30)), 0.6 * math.sin(
            math.radians(30))
        warm_up(client, diag, {"current": (current, msg)})

        def moving() -> list:
            return [np.asarray(m.data).reshape(2, 4) for _, m in states.items
                    if m.data[2] > 1e-2]
        assert client.spin_until(lambda: len(moving()) >= 4, 4 * STARTUP_TIMEOUT), (
            f"{len(states)} viv_state messages; node log:\n{node.log()}")
        last = states.last
        dims = [(d.label, d.size, d.stride) for d in last.layout.dim]
        assert dims == [(rf.VIV_ROW_LABEL, 2, 8), (rf.VIV_STATE_LABEL, 4, 4)]
        assert last.layout.data_offset == 0
        a = moving()[-1]
        z_top = load_config(CONFIG).riser.length
        assert 1 <= a[0, 0] <= (N_EL + 1 - 2) // 2 and a[0, 1] > 0
        assert 0 < a[0, 3] < z_top and 0 < a[1, 3] < z_top     # not at a pinned end
        # /diagnostics carries one of the published updates, figure for figure
        assert client.spin_until(lambda: "viv crossflow mode" in diag_values(diag.last), 5.0)
        values = diag_values(diag.last)
        client.spin_for(0.5)            # the update it shows has surely arrived by now
        arrays = [np.asarray(m.data).reshape(2, 4) for _, m in states.items]
        assert all(np.all(np.isfinite(s)) for s in arrays)
        shown = tuple(values[f"viv {d} {k}"] for d in ("crossflow", "inline") for k in KEYS)
        published = {tuple(str(int(s[i, 0])) if j == 0 else _fmt(s[i, j])
                           for i in range(2) for j in range(4)) for s in arrays}
        assert shown in published, (shown, sorted(published)[-3:])
        assert float(values["viv window [s]"]) <= WINDOW + 1e-9
    finally:
        client.close()
        rc = node.stop()
    assert rc == 0, node.log()
    (path,) = sorted(node.runs.glob("*/*.mcap"))
    report = replay(path)
    assert report.inputs_applied >= 1, report.as_dict()
    assert report.max_abs_difference["viv_state"] == 0.0, report.as_dict()
    assert report.max_abs_difference["displacements"] == 0.0, report.as_dict()
