"""The pure-array parts of riser_ros.analysis against numpy, scipy filters and closed forms:
envelopes, direction split, zero-order hold and input statistics, stress, spectra and the
transfer-function estimator, CSV naming, comparison of summaries."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from riser_ros.analysis.compare import differences
from riser_ros.analysis.dataset import Dataset, Recovery, Series
from riser_ros.analysis.envelopes import (component_summary, displacement_components, envelope,
                                          stress_peak)
from riser_ros.analysis.export import csv_columns
from riser_ros.analysis.inputs import input_statistics, zero_order_hold
from riser_ros.analysis.spectra import longest_stretch, sample_grid, segment_length
from riser_ros.analysis.transfer import transfer_function
from riser_ros.model import Config, Riser
from riser_ros.model.runs.response import dominant_frequency, welch_psd


def _dataset(cfg: Config, inputs: dict, profiles=(), t_out=None) -> Dataset:
    n = cfg.solver.n_elements + 1
    t = np.zeros(1) if t_out is None else t_out
    out = {"displacements": Series(t, np.zeros((t.size, n, 3)))}
    return Dataset("memory", 0, cfg, "test", np.linspace(0, cfg.riser.length, n), "test",
                   out, inputs, list(profiles), {}, Recovery(True, 0), {}, 0.0)


def test_envelope_and_peak_equal_numpy():
    rng = np.random.default_rng(3)
    x = rng.standard_normal((500, 9))
    x[123, 4] = -9.0                      # the largest |x|, negative
    t = 0.02 * np.arange(500) + 7.0
    z = np.linspace(0.0, 8.0, 9)
    env = envelope(x)
    np.testing.assert_array_equal(env.maximum, np.max(x, axis=0))
    np.testing.assert_array_equal(env.minimum, np.min(x, axis=0))
    np.testing.assert_allclose(env.rms, np.sqrt(np.mean((x - x.mean(axis=0)) ** 2, axis=0)),
                               rtol=1e-12)
    s = component_summary(x, t, z, "m")
    assert (s["max_abs_m"], s["value_m"], s["node"]) == (9.0, -9.0, 4)
    assert s["elevation_m"] == pytest.approx(4.0, abs=1e-12)
    assert s["time_s"] == pytest.approx(7.0 + 0.02 * 123, abs=1e-12)


def test_inline_crossflow_split_rotates_with_the_current():
    rng = np.random.default_rng(4)
    d = rng.standard_normal((20, 5, 3))
    th = math.radians(30.0)
    c = displacement_components(d, 30.0)
    np.testing.assert_allclose(c["inline"], d[..., 0] * math.cos(th) + d[..., 1] * math.sin(th),
                               atol=1e-14)
    np.testing.assert_allclose(c["crossflow"],
                               -d[..., 0] * math.sin(th) + d[..., 1] * math.cos(th), atol=1e-14)
    np.testing.assert_array_equal(c["axial"], d[..., 2])


def test_zero_order_hold():
    out = zero_order_hold(np.array([1.0, 3.0]), np.array([10.0, 20.0]),
                          np.array([0.0, 1.0, 2.0, 2.999, 3.0, 4.0]), 5.0)
    assert out.tolist() == [5.0, 10.0, 10.0, 10.0, 20.0, 20.0]


def test_input_statistics_are_time_weighted():
    """0.4 m/s for 50 s then 0.6 m/s for 50 s towards 30 deg, sampled every 0.01 s: time
    mean 0.5 m/s, std 0.1 m/s; flow never recorded: the configured value."""
    cfg = Config().replace(**{"flow.rate": 2e-4, "solver.n_elements": 4})
    th = math.radians(30.0)
    cur = Series(np.array([0.0, 50.0]),
                 np.array([[0.4 * math.cos(th), 0.4 * math.sin(th)],
                           [0.6 * math.cos(th), 0.6 * math.sin(th)]]))
    t_out = 0.01 * np.arange(10000)
    stats = input_statistics(_dataset(cfg, {"current": cur}), t_out)
    speed = stats["current_speed"]
    assert speed["mean"] == pytest.approx(0.5, abs=1e-12)
    assert speed["std"] == pytest.approx(0.1, abs=1e-12)
    assert (speed["min"], speed["max"], speed["messages"]) == (pytest.approx(0.4),
                                                               pytest.approx(0.6), 2)
    assert stats["current_direction"]["mean"] == pytest.approx(30.0, abs=1e-9)
    assert stats["current_direction"]["std"] == pytest.approx(0.0, abs=1e-9)
    flow = stats["flow_rate"]
    assert (flow["source"], flow["messages"], flow["unit"]) == ("config", 0, "m^3/s")
    for key in ("mean", "min", "max"):
        assert flow[key] == pytest.approx(2e-4, rel=1e-12)
    assert flow["std"] == pytest.approx(0.0, abs=1e-15)


def test_profile_counts_as_its_peak_row():
    cfg = Config().replace(**{"solver.n_elements": 4, "current.speed": 0.3})
    table = np.array([[0.0, 0.1, 0.0], [5.0, 0.0, 0.8], [9.0, 0.2, 0.0]])
    stats = input_statistics(_dataset(cfg, {}, [(10.0, table)]), np.arange(20.0))
    # 0.3 m/s (configured) for t < 10 s, then 0.8 m/s towards +y
    assert stats["current_speed"]["mean"] == pytest.approx(0.55, abs=1e-12)
    assert stats["current_speed"]["max"] == pytest.approx(0.8, abs=1e-12)


def test_stress_peak_matches_the_closed_form():
    """sigma = T_w / A_s + |M| D_s / (2 I) with A_s = EA / E and I = EI / E from the config and
    D_s the structural wall's outer diameter (a 16 mm tube inside the 28 mm cover)."""
    cfg = Config().replace(**{"solver.n_elements": 6, "riser.structural_outer_diameter": 0.016})
    r = cfg.riser
    area, inertia = r.axial_stiffness / r.youngs_modulus, r.bending_stiffness / r.youngs_modulus
    rng = np.random.default_rng(5)
    m = rng.standard_normal((300, 7, 2))
    tw = 900.0 + 50.0 * rng.standard_normal((300, 7))
    t = 0.1 * np.arange(300)
    z = np.linspace(0.0, r.length, 7)
    expected = tw / area + np.hypot(m[..., 0], m[..., 1]) * 0.016 / (2 * inertia)
    p = stress_peak(Riser(cfg), m, tw, t, z)
    np.testing.assert_allclose(p.per_node, expected.max(axis=0), rtol=1e-12)
    i, j = np.unravel_index(np.argmax(expected), expected.shape)
    assert p.value == pytest.approx(expected.max(), rel=1e-12)
    assert (p.node, p.time_s) == (j, pytest.approx(t[i]))


def test_segment_length_and_grid():
    assert [segment_length(n) for n in (5000, 4096, 100, 10)] == [1024, 1024, 16, 10]
    regular = 0.02 * np.arange(100) + 3.0
    assert not sample_grid(regular).resampled
    assert sample_grid(regular).fs == pytest.approx(50.0, rel=1e-9)
    jitter = regular + np.r_[0.0, 0.005, np.zeros(98)]
    assert sample_grid(jitter).resampled


@pytest.mark.parametrize("times, samples, gaps, longest, at", [
    (0.02 * np.arange(10), (0, 10), 0, 0.0, None),                         # no gap
    (0.02 * np.r_[0:4, 9:20], (4, 15), 1, 0.12, 0.06),                   # 6 intervals: a gap
    (0.02 * np.r_[0:4, 6:20], (0, 18), 0, 0.0, None),                    # 3 intervals: none
    (np.r_[0.02 * np.arange(6), 5.0 + 0.02 * np.arange(3), 9.0 + 0.02 * np.arange(2)],
     (0, 6), 2, 4.9, 0.1),                                               # two gaps
    (np.array([0.0, 0.02]), (0, 2), 0, 0.0, None),                       # too short to tell
])
def test_longest_stretch(times, samples, gaps, longest, at):
    """Gaps are intervals over GAP_FACTOR (4) median intervals; the longest stretch between
    them is returned with the count and the longest gap [s] and where it starts [s]."""
    s = longest_stretch(times)
    assert (s.samples.start, s.samples.stop, s.gaps) == (*samples, gaps)
    assert s.longest_gap_s == pytest.approx(longest, abs=1e-12)
    assert s.gap_at == (None if at is None else pytest.approx(at, abs=1e-12))


@pytest.mark.parametrize("shape, nperseg", [((100,), 50), ((101,), 50), ((101, 3), 51),
                                            ((64, 2, 3), 8), ((9,), 9), ((30,), 7)])
def test_welch_psd_is_scipys_welch(shape, nperseg):
    """The numpy Welch estimate of the live monitor against scipy.signal.welch (Hann,
    half-overlapping segments, no detrend, density): frequencies exact, PSD to rounding
    (spec 1e-12 of the peak; measured 6e-16), odd and even lengths and segments."""
    x = np.random.default_rng(len(shape) * 100 + nperseg).standard_normal(shape)
    f_ref, p_ref = signal.welch(x, fs=20.0, window="hann", nperseg=nperseg, axis=0,
                                detrend=False)
    f, p = welch_psd(x, 0.05, nperseg)
    np.testing.assert_array_equal(f, f_ref)
    np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-12 * np.abs(p_ref).max())


def test_the_live_monitor_path_does_not_import_scipy_signal():
    """Importing scipy.signal takes 0.9 s (scipy.special parses docstrings): in the node's
    first VIV monitor update it stalled a tick for a second and dropped 700-1400 steps. The
    node's modules and dominant_frequency leave it unimported (a fresh interpreter)."""
    code = ("import sys, numpy as np; import riser_ros.ros.node; "
            "from riser_ros.model.runs.response import dominant_frequency; "
            "dominant_frequency(np.random.default_rng(0).standard_normal((200, 4)), 0.02); "
            "print(sorted(m for m in ('scipy.signal', 'scipy.special', 'matplotlib') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("offset", [0.0, 0.26, 0.5, 0.74])
def test_dominant_frequency_of_a_tone_is_within_a_fraction_of_a_bin(offset):
    """A tone at ``offset`` bins past a bin centre, in noise: the parabola through the three
    Hann-window bins at the peak puts it within a quarter bin (its bias, measured over all
    offsets on a clean tone, is at most 0.12 bin)."""
    fs, n = 50.0, 20000
    df = fs / (n // 2)                                   # bin width [Hz] of nperseg = n / 2
    f0 = 3.3 + offset * df
    t = np.arange(n) / fs
    x = np.sin(2 * math.pi * f0 * t) + 0.1 * np.random.default_rng(6).standard_normal(t.size)
    assert abs(dominant_frequency(x, 1.0 / fs) - f0) <= 0.25 * df


def test_transfer_function_of_a_known_filter():
    """y = a resonant IIR filter of white noise: |H| = |P_xy| / P_xx equals the filter's
    frequency response (scipy.signal.freqz) within 2 % where the coherence is near 1."""
    fs = 50.0
    x = np.random.default_rng(7).standard_normal(1 << 16)
    b, a = signal.iirpeak(4.0, Q=3.0, fs=fs)
    y = signal.lfilter(b, a, x)
    tf = transfer_function(x, y, fs, nperseg=1024)
    _, h = signal.freqz(b, a, worN=tf.frequency, fs=fs)
    band = (tf.frequency > 0.5) & (tf.frequency < 20.0)
    assert np.all(tf.coherence[band] > 0.98)
    rel = np.abs(tf.gain[band] / np.abs(h[band]) - 1.0)
    assert np.median(rel) < 0.01 and rel.max() < 0.05


def test_coherence_of_a_gain_with_noise():
    """y = 2 x + n with var(x) = 1, var(n) = 4 (both white): |H| = 2 and gamma^2 =
    4 / (4 + 4) = 0.5 at every frequency (averaged over the bins)."""
    rng = np.random.default_rng(8)
    x = rng.standard_normal(1 << 17)
    y = 2.0 * x + 2.0 * rng.standard_normal(x.size)
    tf = transfer_function(x, y, 10.0, nperseg=256)
    assert np.mean(tf.gain[1:-1]) == pytest.approx(2.0, rel=0.01)
    assert np.mean(tf.coherence[1:-1]) == pytest.approx(0.5, abs=0.01)


def test_csv_columns():
    assert csv_columns("/displacements", 2) == ["time_s", "u_000", "v_000", "w_000",
                                                "u_001", "v_001", "w_001"]
    assert csv_columns("tension", 1) == ["time_s", "te_000", "tw_000"]
    assert csv_columns("bending_moments", 1001)[-1] == "my_1000"
    assert csv_columns("current", 5) == ["time_s", "cx", "cy"]
    with pytest.raises(ValueError, match="cannot export"):
        csv_columns("riser_marker", 3)


def test_differences_of_key_figures():
    a = {"max_displacement_m": {"inline": 0.1, "crossflow": 0.0}, "max_stress_Pa": 4e7}
    b = {"max_displacement_m": {"inline": 0.15, "crossflow": 0.02}, "max_stress_Pa": 3e7}
    d = differences(a, b)
    assert d["max_displacement_m.inline"]["difference"] == pytest.approx(0.05)
    assert d["max_displacement_m.inline"]["relative"] == pytest.approx(0.5)
    assert d["max_displacement_m.crossflow"]["relative"] is None     # a = 0
    assert d["max_stress_Pa"]["relative"] == pytest.approx(-0.25)
    assert d["dominant_mode.inline"] == {"a": None, "b": None, "difference": None,
                                         "relative": None, "unit": "-"}
