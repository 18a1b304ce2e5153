"""Issue 20, defect 5: `riser analyze` uses only the inputs the node accepted.

The node records every input as received, refused or not. Three refused currents of 1e300
m/s entered the statistics (or gave a TypeError), an empty ``current_profile`` made analyze
exit 2 ("argmax of an empty sequence"), and a refused 10.01 m/s counted as the largest
current. The analysis now takes the node's decisions again with the node's own checks on a
model of the recorded config and leaves the refused inputs out (counted in
``inputs_rejected``), while `riser replay`, which re-applies every input through the same
checks, stays exact.

The recordings are made as the node makes them (source riser_node: each tick logs /clock,
inputs are logged at reception), from a run of the model whose inputs are only the accepted
ones: what a node that refused the others would have recorded.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import PLAIN
from test_node_harness import CONFIG

from riser_ros.cli import main
from riser_ros.model import load_config
from riser_ros.model.runs.run import InputEvent, run_simulation
from riser_ros.recording.run_recorder import SOURCE_NODE, RunRecorder

T0 = 1_700_000_000_000_000_000     # the node's ROS time at its start [ns]
N_EL = 20
#: (topic, writer of the refused message, the node's reason)
REFUSED = {
    "1e300": (lambda r, t: r.write_current(t, 1e300, 0.0), "absurd_current"),
    "10.01 m/s": (lambda r, t: r.write_current(t, 10.01, 0.0), "absurd_current"),
    "5 m/s (beyond yield)": (lambda r, t: r.write_current(t, 5.0, 0.0),
                             "implausible_static_state"),
    "empty profile": (lambda r, t: r.write_profile(t, np.zeros((0, 3))), "wrong_size"),
    "NaN flow": (lambda r, t: r.write_scalar("flow_rate", t, float("nan")), "non_finite"),
}


def node_recording(directory, refused) -> None:
    """10 s of the configured riser (as a structure: no VIV, no top spring, which would make
    the 5 m/s band plausible) with an accepted current step to 0.6 m/s at 3 s; three
    copies of the ``refused`` message at 5 s (after the step, between ticks)."""
    cfg = load_config(CONFIG, [*PLAIN, f"solver.n_elements={N_EL}"])
    res = run_simulation(cfg, 10.0, [InputEvent(3.0, "current", (0.6, 0.0))],
                         live_fatigue=False)
    rec = RunRecorder(cfg, res.elevation, name="r", directory=directory, source=SOURCE_NODE)
    rec.write_elevations(T0)
    rec.write_current(T0, 0.5, 0.0)
    for i, t in enumerate(res.time):
        log = T0 + int(round(t * 1e9)) + 1000
        rec.write_outputs(log, res.displacement[i], res.bending_moment[i], res.tension[i, :, 0],
                          res.tension[i, :, 1], sim_time_ns=int(round(t * 1e9)))
        if abs(t - 3.0) < 1e-9:      # received after the tick of 3 s: applied at 3 s
            rec.write_current(log + 10, 0.6, 0.0)
        if abs(t - 5.0) < 1e-9:
            for k in range(3):
                refused(rec, log + 10 + k)
    assert rec.close().error is None


@pytest.mark.parametrize("label", list(REFUSED))
def test_analyze_leaves_out_what_the_node_refused(tmp_path, capsys, label):
    write, reason = REFUSED[label]
    node_recording(tmp_path, write)
    rc = main(["analyze", str(tmp_path / "r"), "--no-plots", "--quiet", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    summary = json.loads(out)
    assert summary["inputs_rejected"] == {reason: 3}
    speed = summary["inputs"]["current_speed"]   # over the samples after the 5 s transient
    assert speed["max"] == speed["min"] == pytest.approx(0.6, abs=1e-12)   # accepted only
    assert speed["messages"] == 2
    assert np.isfinite(summary["inputs"]["flow_rate"]["max"])


def test_replay_stays_exact_and_refuses_the_same(tmp_path, capsys):
    node_recording(tmp_path, REFUSED["5 m/s (beyond yield)"][0])
    assert main(["replay", str(tmp_path / "r"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["inputs_applied"] == 2
    assert sum(report["inputs_rejected"].values()) == 3
    for topic in ("displacements", "bending_moments", "tension"):
        assert report["max_relative_difference"][topic] <= 1e-9, report
