"""``viv_state`` in a ``riser sim`` recording: its channel, type and layout read with mcap +
mcap_ros2 (an independent decoder), its figures against the recorded displacements, the
``riser sim --json`` statistics of the same window, ``riser replay`` (difference 0) and
``riser analyze`` with and without the topic.

The run: config/riser.yaml with VIV at 0.6 m/s (solver.dt = 0.5 ms, the VIV time-step
guard's), 15 s at 50 Hz; the monitor's 10 s window at 15 s is the statistics window of
``riser sim`` (the 5 s transient skipped), so its last update is that summary.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from riser_ros.analysis.replay import replay
from riser_ros.analysis.report import analyze
from riser_ros.model import load_config
from riser_ros.recording import run_format as rf
from riser_ros.recording.run_recorder import RunArrays, record_arrays

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
DURATION = 15.0               # [s]
SETS = ["viv.enabled=true", "solver.dt=0.0005"]


@pytest.fixture(scope="module")
def viv_run(tmp_path_factory):
    """(riser sim --json summary, the recording's messages by topic as (log time [ns],
    decoded message), the channels by topic, the path)."""
    d = tmp_path_factory.mktemp("runs")
    cmd = [sys.executable, "-m", "riser_ros.cli", "sim", str(CONFIG),
           *[a for s in SETS for a in ("--set", s)], "--current", "0.6",
           "--duration", str(DURATION), "--name", "viv", "--directory", str(d),
           "--json", "--quiet", "--record"]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 0, res.stderr
    path = d / "viv" / "viv_0.mcap"
    msgs: dict[str, list] = {}
    channels = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, ros_msg in reader.iter_decoded_messages():
            msgs.setdefault(channel.topic, []).append((message.log_time, ros_msg))
            channels[channel.topic] = (channel, schema)
    return json.loads(res.stdout), msgs, channels, path


def test_the_channel_type_and_layout(viv_run):
    _, msgs, channels, _ = viv_run
    channel, schema = channels["/viv_state"]
    spec = rf.topic("viv_state")
    assert schema.name == spec.type_name == "std_msgs/msg/Float64MultiArray"
    assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
    assert "reliability: reliable" in channel.metadata["offered_qos_profiles"]
    states = msgs["/viv_state"]
    # one update per simulated second, 0 .. 15 s, each in the batch of its sample
    assert [t for t, _ in states] == [k * 1_000_000_000 for k in range(int(DURATION) + 1)]
    sample_times = {t for t, _ in msgs["/displacements"]}
    assert all(t in sample_times for t, _ in states)
    for _, m in states:
        dims = [(d.label, d.size, d.stride) for d in m.layout.dim]
        assert dims == [("crossflow_inline", 2, 8), ("mode_frequency_rmsad_elevation", 4, 4)]
        assert m.layout.data_offset == 0 and len(m.data) == 8
        assert np.all(np.isfinite(m.data))


def _last_window(msgs, window: float = 10.0):
    """The recorded displacements (k, n, 3) [m] of the last ``window`` seconds."""
    disp = msgs["/displacements"]
    t_end = disp[-1][0]
    keep = [m for t, m in disp if t >= t_end - window * 1e9]
    n = keep[0].layout.dim[0].size
    return np.array([np.asarray(m.data).reshape(n, 3) for m in keep])


def test_the_last_update_against_the_recorded_displacements(viv_run):
    """Independently of the monitor: the current is along x, so cross-flow is y and in-line x.
    RMS and elevation are numpy's on the recorded samples (1e-12); the frequency is the peak
    of a plain periodogram of the cross-flow motion summed over the nodes (bins 0.1 Hz), within
    the half bins of both spectra (0.1 + 0.05 Hz); the mode is the sine sin(n pi z / L) with
    the largest RMS projection, which agrees here with the strain-energy choice (mode 6 carries
    4 x the RMS of the next)."""
    _, msgs, _, _ = viv_run
    cfg = load_config(CONFIG, SETS)
    d_o, length = cfg.riser.outer_diameter, cfg.riser.length
    (_, elev), = msgs["/node_elevations"]
    z = np.asarray(elev.data)
    state = np.asarray(msgs["/viv_state"][-1][1].data).reshape(2, 4)
    d = _last_window(msgs)
    assert d.shape[0] == 501
    for row, x in ((state[0], d[:, :, 1]), (state[1], d[:, :, 0])):
        rms = x.std(axis=0) / d_o
        assert row[2] == pytest.approx(rms.max(), rel=1e-12)
        assert row[3] == z[int(np.argmax(rms))]
    cf = d[:, :, 1] - d[:, :, 1].mean(axis=0)
    power = (np.abs(np.fft.rfft(cf, axis=0)) ** 2).sum(axis=1)
    freq = np.fft.rfftfreq(cf.shape[0], 1.0 / 50.0)
    assert abs(state[0, 1] - freq[1 + np.argmax(power[1:])]) <= 0.1 + 0.05
    phi = np.array([np.sin(n * math.pi * z / length) for n in range(1, 21)])
    eta = np.linalg.lstsq(phi.T, cf.T, rcond=None)[0]
    assert state[0, 0] == 1 + int(np.argmax(np.sqrt((eta**2).mean(axis=1))))
    assert state[0, 2] > 0.05                 # the riser is in VIV: no zero convention here


def test_the_last_update_is_the_sim_summary_of_the_same_window(viv_run):
    """One implementation of the statistics: equal to 1e-12 (the sample interval from the
    median spacing in one, the mean in the other)."""
    summary, msgs, _, _ = viv_run
    assert summary["transient_s"] == pytest.approx(DURATION - 10.0)
    state = np.asarray(msgs["/viv_state"][-1][1].data).reshape(2, 4)
    for i, d in enumerate(("crossflow", "inline")):
        assert state[i, 0] == summary["dominant_mode"][d]
        assert state[i, 1] == pytest.approx(summary["dominant_frequency_hz"][d], rel=1e-12)
        assert state[i, 2] == pytest.approx(summary["max_rms_a_over_d"][d], rel=1e-12)


def test_replay_recomputes_it_exactly(viv_run):
    _, _, _, path = viv_run
    report = replay(path)
    for topic in ("viv_state", "displacements", "fatigue"):
        assert report.max_abs_difference[topic] == 0.0, report.as_dict()
    assert report.samples_compared == int(DURATION * 50) + 1


def test_analyze_with_and_without_the_topic(viv_run, tmp_path):
    summary, _, _, path = viv_run
    out = analyze(path, tmp_path / "with", progress=False, plots=False)
    assert out["sample_counts"]["/viv_state"] == int(DURATION) + 1
    assert out["dominant_mode"]["crossflow"] == summary["dominant_mode"]["crossflow"]
    # a recording without the topic (as before it existed): analyze and replay as ever
    cfg = load_config(CONFIG, ["solver.n_elements=4"])
    z = np.linspace(0.0, cfg.riser.length, 5)
    t = np.arange(601) / 50.0          # 12 s: statistics from the 5 s transient on
    wave = 1e-3 * np.sin(2 * math.pi * 2.0 * t)[:, None] * np.sin(math.pi * z / z[-1])
    disp = np.zeros((t.size, z.size, 3))
    disp[:, :, 1] = wave
    arrays = RunArrays(t, disp, z, np.zeros((t.size, z.size, 2)),
                       np.full((t.size, z.size, 2), 1000.0))
    old = record_arrays(arrays, cfg, "old", tmp_path / "runs")
    out = analyze(old, tmp_path / "without", progress=False, plots=False)
    assert "/viv_state" not in out["sample_counts"]
    assert out["max_rms_a_over_d"]["crossflow"] == pytest.approx(
        wave[t >= 5.0 - 1e-9].std(axis=0).max() / cfg.riser.outer_diameter, rel=1e-9)
    assert "viv_state" not in replay(old).max_abs_difference
