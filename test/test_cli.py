"""The `riser` command end to end: JSON keys, the sim recording read back by an independent
decoder, replay, analyze, and clear errors."""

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
from numpy.testing import assert_allclose

from riser_ros.cli import main
from riser_ros.model import Riser, Simulator, load_config

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
SMALL = ["--set", "solver.n_elements=20", "--set", "solver.dt=0.002", "--set",
         "viv.enabled=false", "--set", "riser.top_spring=0.0"]


def run_json(capsys, *argv) -> dict:
    assert main(list(argv) + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_modes_json_matches_the_model(capsys):
    out = run_json(capsys, "modes", str(CONFIG), *SMALL, "-n", "5")
    cfg = load_config(CONFIG, ["solver.n_elements=20", "solver.dt=0.002", "viv.enabled=false",
                               "riser.top_spring=0.0"])
    assert_allclose(out["frequencies_hz"], Riser(cfg).natural_frequencies(5), rtol=1e-12)
    assert np.all(np.diff(out["frequencies_hz"]) > 0)


def test_static_json_keys_and_shapes(capsys):
    out = run_json(capsys, "static", str(CONFIG), *SMALL)
    n = 21
    assert len(out["elevation_m"]) == n
    assert np.shape(out["displacement_m"]) == (n, 3)
    assert np.shape(out["bending_moment_Nm"]) == (n, 2)
    # effective tension at the top equals the configured top tension (no pressure) [N]
    assert_allclose(out["effective_tension_N"][-1], 1000.0, rtol=1e-12)


@pytest.fixture(scope="module")
def sim_run(tmp_path_factory):
    """A 6 s riser sim with a current step at 2 s and a flow step at 4 s, recorded."""
    d = tmp_path_factory.mktemp("runs")
    cmd = [sys.executable, "-m", "riser_ros.cli", "sim", str(CONFIG), *SMALL,
           "--duration", "6", "--current", "0.8,30@2", "--flow", "0.0001@4", "--name", "cli",
           "--directory", str(d), "--sample-rate", "25", "--json", "--quiet", "--record"]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout), d / "cli" / "cli_0.mcap"


#: The keys of every `riser sim --json` summary, whatever the run's length.
SIM_KEYS = {"duration_s", "steps", "wall_s", "realtime_factor", "transient_s", "samples",
            "samples_analysed", "max_displacement_m", "max_rms_a_over_d",
            "dominant_frequency_hz", "dominant_mode", "max_bending_moment_Nm", "max_stress_Pa",
            "mean_top_tension_N", "viv", "warnings", "recording", "kernel_switch_s"}
PER_DIRECTION = ("max_displacement_m", "max_rms_a_over_d", "dominant_frequency_hz",
                 "dominant_mode")


def test_sim_summary_keys(sim_run):
    summary, path = sim_run
    assert set(summary) == SIM_KEYS
    for key in PER_DIRECTION:
        assert set(summary[key]) == {"inline", "crossflow"}
    assert summary["steps"] == 3000
    assert Path(summary["recording"]).resolve() == path.resolve()


def test_short_sim_keeps_every_key_with_null_statistics():
    """`riser sim config/riser.yaml --duration 0.1 --no-record --json` (the full mesh, the
    progress line on): 6 samples, the transient cut to half the run, too few samples left
    for RMS, frequency and mode (null, with warnings); the peak displacement is the static
    one, as the run starts from the static state under a steady current."""
    cmd = [sys.executable, "-m", "riser_ros.cli", "sim", str(CONFIG), "--duration", "0.1",
           "--no-record", "--json", "--set", "viv.enabled=false"]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert set(out) == SIM_KEYS
    assert out["samples"] == 6 and out["transient_s"] == pytest.approx(0.05, abs=1e-12)
    for key in PER_DIRECTION[1:]:
        assert out[key] == {"inline": None, "crossflow": None}, key
    assert any("fewer than 16" in w for w in out["warnings"])
    assert any("first half" in w for w in out["warnings"])
    st = Riser(load_config(CONFIG, ["viv.enabled=false"])).static_state()
    static_peak = np.hypot(st.displacement[:, 0], st.displacement[:, 1]).max()
    assert out["max_displacement_m"]["inline"] == pytest.approx(static_peak, rel=1e-9)
    assert "riser sim [" in res.stderr          # the progress bar ran


def test_still_riser_has_no_dominant_frequency_but_viv_has(capsys):
    """A steady current at 30 deg without VIV: the riser stays at its static offset, the RMS
    is round-off (measured 4e-14 D_o, it once gave mode 19): no dominant frequency or mode.
    With VIV on (config/riser.yaml's synchronisation model), the cross-flow response locks
    near the natural frequency (at the run's mean top tension) closest to the nominal shedding
    frequency f_0 U / D_o (within 10 %), in that mode; the summary names the model and set."""
    base = ["sim", str(CONFIG), "--duration", "10", "--no-record", "--quiet",
            "--set", "current.direction=30"]
    still = run_json(capsys, *base, "--set", "viv.enabled=false")
    for d in ("inline", "crossflow"):
        assert still["max_rms_a_over_d"][d] < 1e-12
        assert still["dominant_frequency_hz"][d] is None and still["dominant_mode"][d] is None
    assert still["viv"] == {"model": None, "coefficients": None, "drag_amplification": None}
    viv = run_json(capsys, *base)
    cfg = load_config(CONFIG)
    assert viv["viv"] == {"model": "synchronisation", "coefficients": cfg.viv.coefficients,
                          "drag_amplification": cfg.viv.drag_amplification}
    f0 = cfg.viv.synchronisation_coefficients().centre_frequency
    f_shed = f0 * cfg.current.speed / cfg.riser.outer_diameter
    f_n = Riser(cfg).natural_frequencies(20, top_tension=viv["mean_top_tension_N"])
    nearest = int(np.argmin(np.abs(f_n - f_shed))) + 1
    assert viv["dominant_mode"]["crossflow"] == nearest
    assert viv["dominant_frequency_hz"]["crossflow"] == pytest.approx(f_n[nearest - 1],
                                                                      rel=0.10)
    assert viv["max_rms_a_over_d"]["crossflow"] > 1e-2
    assert viv["dominant_frequency_hz"]["inline"] > 0 and viv["dominant_mode"]["inline"] >= 1


#: Keys `riser sim --json` and `riser analyze --json` share, per direction where nested.
COMMON = ("transient_s", "max_displacement_m", "max_rms_a_over_d", "dominant_frequency_hz",
          "dominant_mode", "max_bending_moment_Nm", "max_stress_Pa")


@pytest.mark.parametrize("duration", [12.0, 6.0, 0.2])
def test_sim_and_analyze_of_its_recording_agree(tmp_path, capsys, duration):
    """The same run summarised twice: by `riser sim` from its samples and by `riser analyze`
    from its recording (float64 payloads, nanosecond log times). One transient rule (6 s:
    only the first half skipped; 0.2 s: too few samples left, RMS, frequency and mode null in
    both), the same modes and samples: equal to 1e-12 relative. Measured: 2.2e-14 for the
    dominant frequencies (the sample interval from float seconds in one, from nanoseconds in
    the other) and 1.5e-15 for the displacements (the in-line direction from a current
    vector in one, from its angle in the other)."""
    sim = run_json(capsys, "sim", str(CONFIG), "--set", "solver.n_elements=20",
                   "--set", "solver.dt=0.001", "--duration", str(duration),
                   "--set", "viv.enabled=true", "--set", "current.direction=30",
                   "--name", "same", "--directory", str(tmp_path), "--record", "--quiet")
    out = run_json(capsys, "analyze", sim["recording"], "--out", str(tmp_path / "a"),
                   "--quiet", "--no-plots")
    assert sim["transient_s"] == pytest.approx(min(5.0, duration / 2), abs=1e-12)
    for key in COMMON:
        a, b = sim[key], out[key]
        pairs = [(a, b)] if not isinstance(a, dict) else [(a[d], b[d]) for d in a]
        for x, y in pairs:
            if x is None:
                assert duration < 1 and key in PER_DIRECTION[1:] and y is None, (key, y)
            else:
                assert y == pytest.approx(x, rel=1e-12, abs=1e-300), (key, x, y)
    assert out["samples_analysed"] == sim["samples_analysed"]


def test_sim_recording_decodes_independently(sim_run):
    """Every topic, the right counts and the published values, read with mcap + mcap_ros2."""
    _, path = sim_run
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        msgs: dict[str, list] = {}
        for _, channel, message, ros_msg in reader.iter_decoded_messages():
            msgs.setdefault(channel.topic, []).append((message.log_time, ros_msg))
    n_samples = 6 * 25 + 1
    for topic in ("/displacements", "/bending_moments", "/tension", "/riser_marker", "/clock"):
        assert len(msgs[topic]) == n_samples, topic
    assert len(msgs["/node_elevations"]) == 1
    assert len(msgs["/current"]) == 2 and len(msgs["/flow_rate"]) == 2
    # the current step: 0.8 m/s towards 30 deg at t = 2 s (log time = simulated time)
    t_ns, cur = msgs["/current"][1]
    assert t_ns == 2_000_000_000
    assert_allclose([cur.vector.x, cur.vector.y],
                    [0.8 * math.cos(math.radians(30)), 0.8 * math.sin(math.radians(30))],
                    rtol=1e-12)
    # the recorded displacements equal an independent Simulator run with the same inputs
    cfg = load_config(CONFIG, ["solver.n_elements=20", "solver.dt=0.002", "viv.enabled=false",
                               "riser.top_spring=0.0"])
    sim = Simulator(cfg)
    sim.advance(2.0)
    sim.set_current_speed(0.8, 30.0)
    sim.advance(2.0)
    sim.set_flow_rate(1e-4)
    sim.advance(1.0)
    t_ns, disp = msgs["/displacements"][125]  # t = 5 s
    assert t_ns == 5_000_000_000
    dims = disp.layout.dim
    assert (dims[0].label, dims[0].size, dims[1].size) == ("node", 21, 3)
    assert_allclose(np.asarray(disp.data).reshape(21, 3), sim.displacements, rtol=0,
                    atol=1e-15)
    _, ten = msgs["/tension"][125]
    assert_allclose(np.asarray(ten.data).reshape(21, 2)[:, 0], sim.effective_tension,
                    rtol=1e-15)


def test_replay_of_a_sim_recording_is_exact(sim_run, capsys):
    _, path = sim_run
    out = run_json(capsys, "replay", str(path))
    assert out["samples_compared"] == 151
    assert out["inputs_applied"] >= 4
    for topic in ("displacements", "bending_moments", "tension"):
        assert out["max_relative_difference"][topic] <= 1e-9


def test_analyze_writes_summary_and_plots(sim_run, capsys, tmp_path):
    _, path = sim_run
    out = run_json(capsys, "analyze", str(path), "--out", str(tmp_path), "--quiet",
                   "--csv", "displacements")
    for name in ("summary.json", "displacement_envelopes.png", "moment_envelopes.png",
                 "time_history.png", "spectrogram.png", "displacements.csv"):
        assert (tmp_path / name).exists(), name
    rows = (tmp_path / "displacements.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 151
    assert out["max_displacement_m"]["inline"] > 0


@pytest.mark.parametrize("argv, needle", [
    (["modes", str(CONFIG), "--set", "riser.lenght=3"], "riser.lenght"),
    (["static", str(CONFIG), "--set", "riser.outer_diameter=-1"], "riser.outer_diameter"),
    (["sim", str(CONFIG), "--flow", "1.0", "--duration", "1", "--no-record"], "divergence"),
    (["sim", str(CONFIG), "--current", "nan", "--duration", "1", "--no-record"], "finite"),
])
def test_errors_name_the_problem(argv, needle, capsys):
    assert main(argv) == 2
    assert needle in capsys.readouterr().err
