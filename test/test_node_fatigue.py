"""riser_node's live fatigue over real DDS: the ``fatigue`` topic, its /diagnostics and its
recording, which ``riser replay`` reproduces.

The Delta Flume riser with VIV at 0.6 m/s lives weeks, not years, on F1 in seawater (``riser
fatigue`` of such a run gives about 0.02 years), so a warning threshold of 1e6 years must turn
/diagnostics WARN, with the worst node named.
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from std_msgs.msg import Float64MultiArray

from riser_ros.analysis.replay import replay
from riser_ros.recording import run_format as rf
from test_node_harness import STARTUP_TIMEOUT, Client, NodeProcess, diag_values, new_domain

N_EL = 40
PARAMS = {"solver.n_elements": N_EL, "viv.enabled": True, "current.speed": 0.6,
          "node.realtime_factor": 4.0, "node.diagnostics_rate": 4.0,
          "fatigue.warn_life_years": 1.0e6}


def test_fatigue_is_published_diagnosed_recorded_and_replayed(tmp_path):
    domain = new_domain()
    node = NodeProcess(domain, PARAMS, workdir=tmp_path)
    client = Client(domain)
    try:
        fatigue = client.subscribe(Float64MultiArray, "fatigue")
        diag = client.subscribe(DiagnosticArray, "/diagnostics")

        def warned() -> bool:
            return any(d.status[0].level == DiagnosticStatus.WARN
                       and "fatigue life" in d.status[0].message for _, d in diag.items)
        assert client.spin_until(lambda: len(fatigue) >= 4 and warned(), 4 * STARTUP_TIMEOUT), (
            f"{len(fatigue)} fatigue messages; node log:\n{node.log()}")
        msg = fatigue.last
        assert [d.label for d in msg.layout.dim] == [rf.NODE_LABEL, rf.FATIGUE_LABEL]
        assert [d.size for d in msg.layout.dim] == [N_EL + 1, 3]
        arrays = [np.asarray(m.data).reshape(N_EL + 1, 3) for _, m in fatigue.items]
        # damage since the start never decreases at a node whose worst hot spot stays put
        for a, b in zip(arrays, arrays[1:]):
            same = a[:, 2] == b[:, 2]
            assert np.all(b[same, 1] >= a[same, 1])
        last = arrays[-1]
        assert np.all(last[:, 0] >= 0) and last[:, 0].max() > 0
        assert set(np.unique(last[:, 2])) <= set(np.arange(8) * 45.0)
        values = diag_values([d for _, d in diag.items
                              if "fatigue life" in d.status[0].message][-1])
        worst = int(values["fatigue worst node"])
        assert 0 < worst < N_EL        # not a pinned end
        assert float(values["fatigue life [year]"]) < 1e6
        assert "fatigue damage rate [1/year]" in values
    finally:
        client.close()
        rc = node.stop()
    assert rc == 0, node.log()
    (path,) = sorted(node.runs.glob("*/*.mcap"))
    report = replay(path)
    assert report.max_abs_difference["fatigue"] == 0.0, report.as_dict()
    assert report.max_abs_difference["displacements"] == 0.0, report.as_dict()
