"""`riser analyze` on a real recording of a Simulator run with a known two-tone current.

The run: the Delta Flume riser (config/riser.yaml, 40 elements, dt = 2 ms) starts from its
static state under U0 = 0.5 m/s over the lower 45 % of its length; every sample step (50 Hz)
the current speed is set to u(t) = U0 + a1 sin(2 pi f1 t) + a2 sin(2 pi f2 t) with
a1 = 0.02 m/s at f1 = 0.3 Hz (below the first natural frequency, 0.74 Hz) and a2 = 0.01 m/s
at f2 = 1.1 Hz (between the first two, 0.74 and 1.48 Hz), for 105 s. Displacements, bending
moments, tension, the marker, /clock and the current (Vector3Stamped) are written by the run
recorder (the writer of the node and of ``riser sim``) and read back by riser_ros.analysis.

The expected transfer function is computed independently from the linearised model in the
frequency domain (:func:`linear_gain`): for a small fluctuation dU about U0 the Morison drag
k |c - u_t| (c - u_t), k = 1/2 rho C_D D, becomes 2 k U0 (dU - u_t) = c (dU - u_t),
c = rho C_D D U0, per unit length inside the current band z_min <= z <= z_max and zero
outside. Integrated exactly over the part of each element inside the band (the test's own
Hermite shape functions N, :func:`band_matrices`: B = int_band N^T N dz, b = int_band N^T dz),
with the FE matrices of riser_ros.model.Riser (consistent mass M with added mass, stiffness
K = K_b + K_g(T_e) for the static effective-tension profile, Rayleigh damping a0 M + a1 K with
the coefficients of Riser.rayleigh, and a selection S of the nodal in-line displacements from
the DOFs) the in-line response to dU = e^{i w t} is
    (K - w^2 M + i w (a0 M + a1 K + c B)) x = c b,
and |H(f)| = |(S x)[node]|. The analysis estimates |H| = |P_xy| / P_xx from Welch spectra of
the recorded current speed (zero-order hold onto the sample times) and the recorded in-line
displacement at the worst node; they must agree within 5 %.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from riser_ros.analysis import analyze, format_summary, load_dataset
from riser_ros.model import Riser, Simulator, load_config
from riser_ros.recording.run_recorder import RunArrays, RunRecorder, record_arrays

from conftest import PLAIN

U0, TONES = 0.5, ((0.3, 0.02), (1.1, 0.01))   # [m/s], ((f [Hz], amplitude [m/s]), ...)
FS, DURATION, TRANSIENT = 50.0, 105.0, 5.0    # [Hz], [s], [s] (config analysis.transient)
CONFIG = Path(__file__).resolve().parent.parent / "config" / "riser.yaml"


def _config():
    return load_config(CONFIG, [*PLAIN, "solver.n_elements=40", "solver.dt=0.002",
                                f"current.speed={U0}", "current.direction=0.0",
                                f"analysis.transient={TRANSIENT}"])


def _speed(t: float) -> float:
    return U0 + sum(a * math.sin(2 * math.pi * f * t) for f, a in TONES)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(config, RunArrays, path of the recording) of the two-tone run."""
    cfg = _config()
    sim = Simulator(cfg)
    every = int(round(1.0 / (FS * sim.dt)))
    n_s = int(round(DURATION * FS)) + 1
    n = sim.riser.n_nodes
    t = np.zeros(n_s)
    disp, mom, ten = np.zeros((n_s, n, 3)), np.zeros((n_s, n, 2)), np.zeros((n_s, n, 2))
    cur = np.zeros((n_s, 2))
    for i in range(n_s):
        t[i] = sim.time
        cur[i] = (_speed(sim.time), 0.0)
        sim.set_current_speed(cur[i, 0], 0.0)
        disp[i], mom[i] = sim.displacements, sim.bending_moments
        ten[i, :, 0], ten[i, :, 1] = sim.effective_tension, sim.wall_tension
        if i < n_s - 1:
            sim.step(every)
    arrays = RunArrays(t, disp, sim.riser.z.copy(), mom, ten, {"current": (t.copy(), cur)})
    root = tmp_path_factory.mktemp("analysis")
    path = record_arrays(arrays, cfg, "tones", root / "runs", epoch_ns=1_000_000_000)
    return cfg, arrays, path


@pytest.fixture(scope="module")
def summary(run, tmp_path_factory):
    _, _, path = run
    out = tmp_path_factory.mktemp("analysis_out")
    return analyze(path.parent, out, topics_csv=["displacements", "current"], progress=False)


_XG, _WG = np.polynomial.legendre.leggauss(4)   # exact for the degree-6 N_i N_j


def _hermite(xi: np.ndarray, h: float) -> np.ndarray:
    """Cubic Hermite shape functions (len(xi), 4) of DOFs (u_1, u_z,1, u_2, u_z,2) on an
    element of length h [m] at local coordinates xi in [0, 1]."""
    return np.column_stack([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3),
                            3 * xi**2 - 2 * xi**3, h * (xi**3 - xi**2)])


def band_matrices(z: np.ndarray, z_min: float, z_max: float) -> tuple[np.ndarray, np.ndarray]:
    """(B, b): B = int_band N^T N dz [m] (n_t, n_t) and b = int_band N^T dz [m] (n_t,) on the
    free transverse DOFs of the pinned riser of nodes z (n,) [m], integrated over the part of
    each element inside z_min <= z <= z_max (exactly: 4 Gauss points on that part)."""
    n = z.size
    full = 2 * n
    free = np.full(full, -1)
    free[np.setdiff1d(np.arange(full), [0, full - 2])] = np.arange(full - 2)
    big, vec = np.zeros((full - 2, full - 2)), np.zeros(full - 2)
    for e in range(n - 1):
        lo, hi = max(z[e], z_min), min(z[e + 1], z_max)
        if hi <= lo:
            continue
        h = z[e + 1] - z[e]
        zg = lo + (hi - lo) * 0.5 * (_XG + 1.0)
        wg = (hi - lo) * 0.5 * _WG
        shape = _hermite((zg - z[e]) / h, h)
        dof = free[2 * e + np.arange(4)]
        ok = dof >= 0
        big[np.ix_(dof[ok], dof[ok])] += (shape.T * wg @ shape)[np.ix_(ok, ok)]
        vec[dof[ok]] += (wg @ shape)[ok]
    return big, vec


def linear_model(cfg):
    """(K, M, C, F, S, riser) of the linearised in-line problem described in the module
    docstring, for a unit current-speed fluctuation."""
    r = Riser(cfg)
    c_lin = cfg.fluid.water_density * cfg.hydro.drag_coefficient * cfg.riser.outer_diameter \
        * U0                                              # [N s/m^2]
    band, band_load = band_matrices(r.z, cfg.current.z_min, cfg.current.z_max)
    te = r.effective_tension()
    k, m = r.stiffness(te).toarray(), r.mass.toarray()
    a0, a1 = r.rayleigh(te)
    s = np.zeros((r.n_nodes, r.n_t))
    s[np.arange(1, r.n_nodes - 1), r.u_index] = 1.0
    c = a0 * m + a1 * k + c_lin * band
    return k, m, c, c_lin * band_load, s, r


def linear_response(cfg, f: float) -> np.ndarray:
    """Complex nodal in-line displacement (n_nodes,) [m per m/s] at frequency f [Hz]."""
    k, m, c, force, s, _ = linear_model(cfg)
    w = 2 * math.pi * f
    return s @ np.linalg.solve(k - w**2 * m + 1j * w * c, force)


def test_band_integrals_are_the_consistent_element_matrices(run):
    """The test's own band integrals over the whole riser are the package's consistent mass
    per unit mass and consistent load of a unit intensity (round-off); a band and its
    complement add up to the whole."""
    r = Riser(run[0])
    whole, whole_load = band_matrices(r.z, 0.0, r.z[-1])
    np.testing.assert_allclose(whole, r.mass.toarray() / r.props.transverse_mass,
                               rtol=0, atol=1e-14)
    np.testing.assert_allclose(whole_load, r.load @ np.ones(r.n_nodes), rtol=0, atol=1e-14)
    edge = 0.37 * r.z[-1]   # inside an element
    lo, lo_load = band_matrices(r.z, 0.0, edge)
    hi, hi_load = band_matrices(r.z, edge, r.z[-1])
    np.testing.assert_allclose(lo + hi, whole, rtol=0, atol=1e-14)
    np.testing.assert_allclose(lo_load + hi_load, whole_load, rtol=0, atol=1e-14)


def test_loader_returns_what_was_written(run):
    cfg, arrays, path = run
    ds = load_dataset(path, progress=False)
    n_s = arrays.time.size
    assert ds.recovery.complete and ds.config_source == "metadata"
    assert ds.config.solver.n_elements == 40 and ds.config.current.speed == U0
    assert ds.t0_ns == 1_000_000_000
    assert ds.counts == {"/displacements": n_s, "/bending_moments": n_s, "/tension": n_s,
                         "/riser_marker": n_s, "/clock": n_s, "/current": n_s,
                         "/node_elevations": 1}
    np.testing.assert_array_equal(ds.output("displacements").values, arrays.displacement)
    np.testing.assert_array_equal(ds.output("bending_moments").values, arrays.bending_moment)
    np.testing.assert_array_equal(ds.output("tension").values, arrays.tension)
    np.testing.assert_allclose(ds.output("displacements").time, arrays.time, atol=1e-9)
    np.testing.assert_array_equal(ds.elevation, arrays.elevation)
    assert ds.elevation_source == "node_elevations"
    np.testing.assert_array_equal(ds.inputs["current"].values, arrays.inputs["current"][1])


def test_dominant_frequencies_and_mode(run, summary):
    """Input and response peaks within one spectral bin of f1 (the stronger tone); the
    dominant mode is the one of largest modal strain energy of the linear response, found
    here by the mass-orthogonal projection phi_k^T M x on the FE modes (not the analysis'
    weighted least squares)."""
    cfg = run[0]
    f1 = TONES[0][0]
    tf = summary["transfer"]
    assert tf["input"] == "current_speed" and tf["input_source"] == "recorded"
    assert abs(tf["input_dominant_frequency_hz"] - f1) <= tf["resolution_hz"]
    assert abs(summary["dominant_frequency_hz"]["inline"] - f1) <= \
        summary["dominant_frequency_resolution_hz"]
    k, m, c, force, s, _ = linear_model(cfg)
    lam, phi = sla.eigh(k, m)
    energy = np.zeros(6)
    for f, a in TONES:
        w = 2 * math.pi * f
        eta = phi[:, :6].T @ m @ np.linalg.solve(k - w**2 * m + 1j * w * c, force)
        energy += 0.25 * lam[:6] * np.abs(a * eta) ** 2
    assert summary["dominant_mode"]["inline"] == int(np.argmax(energy)) + 1
    # nothing moves cross-flow: no frequency or mode (RMS below model.response.STILL_RMS_OVER_D)
    assert summary["dominant_mode"]["crossflow"] is None
    assert summary["dominant_frequency_hz"]["crossflow"] is None
    assert summary["max_displacement_m"]["crossflow"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("tone", [0, 1])
def test_transfer_gain_matches_the_linearised_model(run, summary, tone):
    cfg = run[0]
    f0 = TONES[tone][0]
    tf = summary["transfer"]
    node = tf["node"]
    assert tf["response"] == "inline displacement" and node == summary["worst_node"]["node"]
    freq = np.array(tf["frequency_hz"])
    k = int(np.argmin(np.abs(freq - f0)))
    assert tf["gain"][k] is not None and tf["coherence"][k] > 0.99
    expected = abs(linear_response(cfg, f0)[node])
    assert tf["gain"][k] == pytest.approx(expected, rel=0.05)
    if tone == 0:
        assert tf["gain_at_input_peak"] == pytest.approx(expected, rel=0.05)


def test_envelopes_and_extremes_equal_numpy(run, summary):
    _, arrays, _ = run
    keep = arrays.time >= TRANSIENT
    d, m = arrays.displacement[keep], arrays.bending_moment[keep]
    t, z = arrays.time[keep], arrays.elevation
    assert summary["transient_s"] == TRANSIENT and summary["samples_analysed"] == keep.sum()
    for name, col in (("x", 0), ("y", 1), ("inline", 0), ("crossflow", 1), ("axial", 2)):
        env = summary["displacement"][name]["envelope"]
        np.testing.assert_allclose(env["max"], d[:, :, col].max(axis=0), rtol=0, atol=1e-15)
        np.testing.assert_allclose(env["min"], d[:, :, col].min(axis=0), rtol=0, atol=1e-15)
        np.testing.assert_allclose(env["rms"], d[:, :, col].std(axis=0), rtol=1e-9, atol=1e-15)
    x = summary["displacement"]["x"]
    i, j = np.unravel_index(np.argmax(np.abs(d[:, :, 0])), d.shape[:2])
    assert x["max_abs_m"] == pytest.approx(abs(d[i, j, 0]), rel=1e-12)
    assert (x["node"], x["elevation_m"], x["time_s"]) == (j, pytest.approx(z[j]),
                                                           pytest.approx(t[i], abs=1e-9))
    res = np.hypot(m[..., 0], m[..., 1])
    i, j = np.unravel_index(np.argmax(res), res.shape)
    bm = summary["bending_moment"]["resultant"]
    assert bm["max_abs_Nm"] == pytest.approx(res.max(), rel=1e-12)
    assert (bm["elevation_m"], bm["time_s"]) == (pytest.approx(z[j]), pytest.approx(t[i]))
    np.testing.assert_allclose(summary["bending_moment"]["inline"]["envelope"]["min"],
                               m[:, :, 0].min(axis=0), atol=1e-15)


def test_stress_from_the_recorded_config(run, summary):
    """sigma = T_w / A_s + |M| D_s / (2 I), A_s = EA / E, I = EI / E of the config and D_s the
    structural tube's diameter (config/riser.yaml: 16 mm inside the 28 mm cover)."""
    cfg, arrays, _ = run
    keep = arrays.time >= TRANSIENT
    r = cfg.riser
    area, inertia = r.axial_stiffness / r.youngs_modulus, r.bending_stiffness / r.youngs_modulus
    m, tw = arrays.bending_moment[keep], arrays.tension[keep, :, 1]
    assert r.structural_outer_diameter == 0.016
    sigma = tw / area + np.hypot(m[..., 0], m[..., 1]) * 0.016 / (2 * inertia)
    i, j = np.unravel_index(np.argmax(sigma), sigma.shape)
    st = summary["stress"]
    assert st["max_Pa"] == pytest.approx(sigma.max(), rel=1e-12)
    assert (st["elevation_m"], st["time_s"]) == (pytest.approx(arrays.elevation[j]),
                                                 pytest.approx(arrays.time[keep][i]))


def test_input_statistics(summary):
    """Over 100 s (an integer number of periods of both tones) the time mean is U0, the
    extremes U0 +- (a1 + a2) nearly (sampled at 50 Hz) and the std sqrt((a1^2 + a2^2) / 2)."""
    cs = summary["inputs"]["current_speed"]
    a1, a2 = TONES[0][1], TONES[1][1]
    assert cs["mean"] == pytest.approx(U0, abs=1e-4)
    assert cs["std"] == pytest.approx(math.sqrt((a1**2 + a2**2) / 2), rel=0.01)
    assert cs["max"] == pytest.approx(U0 + a1 + a2, abs=2e-3)
    assert cs["min"] == pytest.approx(U0 - a1 - a2, abs=2e-3)
    assert summary["inputs"]["current_direction"]["mean"] == pytest.approx(0.0, abs=1e-12)
    assert summary["inputs"]["top_tension"]["source"] == "config"
    assert summary["current_direction_deg"] == pytest.approx(0.0, abs=1e-12)


def test_files_and_csv(run, summary):
    _, arrays, _ = run
    files = summary["files"]
    assert set(files["plots"]) == {"displacement_envelopes", "moment_envelopes", "fatigue",
                                   "time_history", "spectrogram", "transfer_function"}
    for p in files["plots"].values():
        assert Path(p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads(Path(files["summary"]).read_text())["n_nodes"] == 41
    info = files["csv"]["displacements"]
    n_s, n = arrays.time.size, arrays.elevation.size
    with open(info["path"], newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0][:4] == ["time_s", "u_000", "v_000", "w_000"] and rows[0][-1] == "w_040"
    assert len(rows[0]) == 1 + 3 * n and len(rows) - 1 == n_s == info["rows"]
    data = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(data[:, 0], arrays.time, atol=1e-6)
    np.testing.assert_allclose(data[:, 1:].reshape(n_s, n, 3), arrays.displacement,
                               rtol=1e-9, atol=1e-15)
    assert files["csv"]["current"]["rows"] == n_s
    text = format_summary(summary)
    assert "transfer current_speed -> inline displacement" in text


def test_compare_two_runs(run, summary, tmp_path):
    """The same run with every displacement doubled (recorded under the namespace /other: the
    loader matches topics on their last name component): the displacement figures double, the
    rest agree."""
    cfg, arrays, path = run
    doubled = RunArrays(arrays.time, 2.0 * arrays.displacement, arrays.elevation,
                        arrays.bending_moment, arrays.tension, arrays.inputs)
    other = record_arrays(doubled, cfg, "doubled", tmp_path / "runs", namespace="/other")
    out = analyze(path, tmp_path / "cmp", compare=other, progress=False)
    comp = out["compare"]
    assert set(comp) == {"a", "b", "differences", "plots"}
    assert comp["b"]["recording"] == str(other)
    assert comp["b"]["summary"]["max_displacement_m"]["inline"] == pytest.approx(
        2 * out["max_displacement_m"]["inline"], rel=1e-12)
    d = comp["differences"]
    assert d["max_displacement_m.inline"]["relative"] == pytest.approx(1.0, rel=1e-9)
    assert d["displacement.inline.max_rms_m"]["relative"] == pytest.approx(1.0, rel=1e-9)
    assert d["max_bending_moment_Nm"]["difference"] == pytest.approx(0.0, abs=1e-12)
    assert d["transfer.gain_at_input_peak"]["relative"] == pytest.approx(1.0, rel=1e-6)
    assert set(comp["plots"]) == {"displacement", "moment"}
    assert all(Path(p).is_file() for p in comp["plots"].values())
    again = analyze(path, tmp_path / "cmp2", compare=tmp_path / "cmp" / "summary.json",
                    progress=False, plots=False)      # a saved summary.json as the other run
    assert again["compare"]["differences"]["max_displacement_m.inline"]["relative"] == \
        pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("pause_s", [10.0, 0.5])
def test_a_recording_with_a_gap_is_analysed_over_its_longest_stretch(run, tmp_path, pause_s):
    """The run with a pause after t = 60 s (a node paused, or stalled in a tick: every later
    sample ``pause_s`` late): the analysis takes the longest stretch without a gap (t = 5 ..
    60 s, after the 5 s transient), says so in a warning, and its figures are those of that
    stretch: the RMS equals numpy's over the same samples, the dominant frequency is within a
    bin of f1 and the spectrogram's windows stay inside the stretch."""
    cfg, arrays, _ = run
    late = arrays.time + np.where(arrays.time > 60.0 + 1e-9, pause_s, 0.0)
    cur_t, cur = arrays.inputs["current"]
    paused = RunArrays(late, arrays.displacement, arrays.elevation, arrays.bending_moment,
                       arrays.tension, {"current": (late.copy(), cur)})
    path = record_arrays(paused, cfg, "paused", tmp_path / "runs", epoch_ns=1_000_000_000)
    out = analyze(path, tmp_path / "out", progress=False)
    stretch = (arrays.time >= TRANSIENT - 1e-9) & (arrays.time <= 60.0 + 1e-9)
    assert out["samples_analysed"] == int(stretch.sum())
    assert out["analysis_window_s"] == pytest.approx([TRANSIENT, 60.0], abs=1e-6)
    assert any("1 gap(s)" in w and f"{pause_s + 1.0 / FS:.3g} s" in w for w in out["warnings"])
    inline = arrays.displacement[stretch][:, :, 0]
    rms = np.sqrt(np.mean((inline - inline.mean(axis=0)) ** 2, axis=0))
    assert out["displacement"]["inline"]["max_rms_m"] == pytest.approx(rms.max(), rel=1e-9)
    assert abs(out["dominant_frequency_hz"]["inline"] - TONES[0][0]) <= \
        out["dominant_frequency_resolution_hz"]
    assert Path(out["files"]["plots"]["spectrogram"]).is_file()


def test_truncated_recording_is_salvaged(run, tmp_path, capsys):
    """A copy cut at 60 % of its bytes (no summary, no footer, half a chunk): the loader reads
    what survives, says how much, and the samples it returns are the first ones written."""
    _, arrays, path = run
    cut = tmp_path / "cut" / "cut_0.mcap"
    cut.parent.mkdir()
    data = path.read_bytes()
    cut.write_bytes(data[:int(0.6 * len(data))])
    ds = load_dataset(cut, progress=True)
    assert "reading cut_0.mcap" in capsys.readouterr().err
    rec = ds.recovery
    assert not rec.complete and rec.bytes_total == int(0.6 * len(data))
    assert 0 < rec.bytes_recovered <= rec.bytes_total and rec.stop_reason
    n = ds.output("displacements").values.shape[0]
    assert 0.3 * arrays.time.size < n < 0.7 * arrays.time.size
    np.testing.assert_array_equal(ds.output("displacements").values, arrays.displacement[:n])
    assert ds.config_source == "metadata"
    out = analyze(cut.parent, tmp_path / "cut_out", progress=False, plots=False)
    assert out["recovery"]["complete"] is False
    assert out["recovery"]["messages_recovered"] == sum(out["sample_counts"].values())
    assert any("truncated recording" in w for w in out["warnings"])
    shutil.rmtree(cut.parent)


def test_loader_reads_every_input_topic(tmp_path):
    """Written message by message by the run recorder: a current profile, flow-rate and
    top-tension steps, diagnostics (counted, not decoded), no node_elevations message (the
    elevations come from the metadata record). The flow rate, 1e-4 m^3/s for the first 100 of
    201 samples and 3e-4 m^3/s for the other 101, held at the sample times, has the mean
    (100 x 1e-4 + 101 x 3e-4) / 201 m^3/s; the profile's peak row is 0.6 m/s."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import serialize_message

    cfg = _config().replace(**{"solver.n_elements": 4})
    z = np.linspace(0.0, cfg.riser.length, 5)
    rec = RunRecorder(cfg, z, name="inputs", directory=tmp_path)
    profile = np.array([[0.0, 0.2, 0.0], [3.0, 0.6, 0.0], [6.0, 0.1, 0.0]])
    rec.write_profile(0, profile)
    zeros = np.zeros((5, 2))
    for k in range(201):                                   # 4 s at 50 Hz
        t_ns = 20_000_000 * k
        if k in (0, 100):
            rec.write_scalar("flow_rate", t_ns, 1e-4 if k == 0 else 3e-4)
            rec.write_scalar("top_tension", t_ns, 1100.0)
            rec.write_serialized("/diagnostics", serialize_message(DiagnosticArray()), t_ns)
        d = np.zeros((5, 3))
        d[2, 0] = 0.01 * math.sin(2 * math.pi * 1.0 * k / 50.0)
        rec.write_outputs(t_ns, d, zeros, zeros[:, 0] + 1.0, zeros[:, 1] + 1.0)
    assert rec.close().error is None
    ds = load_dataset(tmp_path / "inputs", progress=False)
    assert ds.elevation_source == "metadata"
    np.testing.assert_allclose(ds.elevation, z)
    assert ds.counts["/diagnostics"] == 2 and ds.counts["/flow_rate"] == 2
    assert len(ds.profiles) == 1
    np.testing.assert_array_equal(ds.profiles[0][1], profile)
    np.testing.assert_array_equal(ds.inputs["top_tension"].values, [1100.0, 1100.0])
    out = analyze(tmp_path / "inputs", tmp_path / "out", progress=False, transient=0.0,
                  plots=False)
    flow = out["inputs"]["flow_rate"]
    assert flow["mean"] == pytest.approx((100 * 1e-4 + 101 * 3e-4) / 201, rel=1e-12)
    assert out["inputs"]["current_speed"]["mean"] == pytest.approx(0.6, abs=1e-12)
    assert out["inputs"]["top_tension"]["mean"] == pytest.approx(1100.0, abs=1e-9)
    assert out["transfer"]["input"] == "flow_rate"        # the only input that varies


def test_elevations_come_from_the_run_recorders_metadata(tmp_path):
    """Defect 3: the run recorder's metadata record holds the node elevations under the key
    the loader reads. Uneven elevations (not what the config would give) recorded without a
    node_elevations message must come back from the metadata, exactly."""
    cfg = _config().replace(**{"solver.n_elements": 3})
    z = np.array([0.0, 0.7, 2.9, cfg.riser.length])
    rec = RunRecorder(cfg, z, name="meta_z", directory=tmp_path)
    zeros = np.zeros((4, 2))
    for k in range(3):
        rec.write_outputs(20_000_000 * k, np.zeros((4, 3)), zeros, zeros[:, 0], zeros[:, 1])
    assert rec.close().error is None
    ds = load_dataset(tmp_path / "meta_z", progress=False)
    assert ds.elevation_source == "metadata", ds.warnings
    np.testing.assert_array_equal(ds.elevation, z)


def test_bad_requests_are_clear_errors(run, tmp_path):
    _, _, path = run
    with pytest.raises(ValueError, match="unknown output topics"):
        load_dataset(path, topics=["riser_marker"], progress=False)
    with pytest.raises(ValueError, match="transfer input 'speed'"):
        analyze(path, tmp_path, transfer_input="speed", progress=False, plots=False)
    with pytest.raises(ValueError, match="transfer response"):
        analyze(path, tmp_path, transfer_response="axial", progress=False, plots=False)
    with pytest.raises(ValueError, match="transient"):
        analyze(path, tmp_path, transient=-1.0, progress=False, plots=False)
    with pytest.raises(FileNotFoundError):
        load_dataset(tmp_path / "missing.mcap", progress=False)
    with pytest.raises(ValueError, match="not in the recording"):
        analyze(path, tmp_path, topics_csv=["flow_rate"], progress=False, plots=False)
