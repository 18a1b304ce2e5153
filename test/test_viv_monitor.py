"""The live mode monitor (riser_ros.model.viv.monitor) on synthetic displacement fields whose
modes, frequencies and amplitudes are known in closed form.

The field: cross-flow A sin(3 pi z / L) sin(2 pi f t), in-line B sin(6 pi z / L) sin(4 pi f t),
each with 2 % white noise, for a current at 30 deg. On 60 elements every antinode of both modes
is a node (L/6 = 10 h, L/12 = 5 h), so the largest nodal RMS is A / sqrt(2) at one of them.
The window holds 10 s at 50 Hz: the frequency comes from a Welch spectrum of segments of half
the window, bins of fs / 250 = 0.2 Hz, so the spec is half a bin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import CONFIG_DIR

from riser_ros.model import Riser, load_config
from riser_ros.model.runs.response import MIN_SAMPLES
from riser_ros.model.viv.monitor import COLUMNS, ROWS, VivMonitor

N_EL = 60
RATE = 50.0                    # [Hz] output samples (node.publish_rate of config/riser.yaml)
WINDOW = 10.0                  # [s] viv.monitor_window default
F = 1.3                        # [Hz] cross-flow; in-line at 2 F (13 and 26 cycles per window)
THETA = math.radians(30.0)
E_IL = np.array([math.cos(THETA), math.sin(THETA)])
E_CF = np.array([-E_IL[1], E_IL[0]])
NOISE = 0.02                   # white noise [fraction of each amplitude]
#: Half a Welch bin: segments of half the window's 501 samples (250) at 50 Hz [Hz].
HALF_BIN = 0.5 * RATE / 250


@pytest.fixture(scope="module")
def rig():
    cfg = load_config(CONFIG_DIR / "riser.yaml", [f"solver.n_elements={N_EL}"])
    riser = Riser(cfg)
    return cfg, riser


def field(z, length, t, modes_amps_freqs, rng):
    """Nodal displacements (n, 3) [m] at time t [s]: for each direction (cross-flow, in-line)
    a list of (mode n, amplitude [m], frequency [Hz]) plus white noise of NOISE x the first
    amplitude; the cross-flow and in-line parts (n,) [m]."""
    parts = []
    for waves in modes_amps_freqs:
        x = sum(a * np.sin(n * math.pi * z / length) * math.sin(2 * math.pi * f * t)
                for n, a, f in waves)
        parts.append(x + NOISE * waves[0][1] * rng.standard_normal(z.size))
    cf, il = parts
    xy = il[:, None] * E_IL + cf[:, None] * E_CF
    return np.column_stack((xy, np.zeros(z.size))), cf, il


def feed(monitor, z, length, times, waves, seed=7, current=None):
    """Feed the field at ``times``; the updates and the (cf, il) series (n_t, n) [m]."""
    rng = np.random.default_rng(seed)
    current = np.tile(0.6 * E_IL, (z.size, 1)) if current is None else current
    states, cf, il = [], [], []
    for t in times:
        d, c, i = field(z, length, t, waves, rng)
        cf.append(c)
        il.append(i)
        s = monitor.sample(float(t), d, current)
        if s is not None:
            states.append(s)
    return states, np.array(cf), np.array(il)


def test_modes_frequencies_rms_and_elevations_of_a_known_field(rig):
    cfg, riser = rig
    z, length, d_o = riser.z, cfg.riser.length, cfg.riser.outer_diameter
    a, b = 0.5 * d_o, 0.2 * d_o
    times = np.arange(int(20 * RATE) + 1) / RATE
    mon = VivMonitor(cfg, riser)
    states, cf, il = feed(mon, z, length, times, [[(3, a, F)], [(6, b, 2 * F)]])
    assert [s.time for s in states] == pytest.approx(np.arange(21.0))   # at 0, 1, ..., 20 s
    last = states[-1]
    assert last.samples == int(WINDOW * RATE) + 1 and last.span_s == pytest.approx(WINDOW)
    arr = last.as_array()
    assert arr.shape == (len(ROWS), len(COLUMNS)) == (2, 4) and np.all(np.isfinite(arr))
    cross, inline = last.row("crossflow"), last.row("inline")
    assert (cross["mode"], inline["mode"]) == (3, 6)
    # spec half a bin (0.1 Hz); regression 2e-3 Hz (measured 5e-5 and 2e-5)
    for row, f in ((cross, F), (inline, 2 * F)):
        err = abs(row["frequency_hz"] - f)
        assert err < HALF_BIN and err < 2e-3, (row, f)
    # RMS over whole periods: sqrt(amp^2 / 2 + (NOISE amp)^2) at an antinode. The noise's
    # product with the wave moves a nodal RMS by 2 NOISE / sqrt(2 k) = 1.3e-3 (one sigma, k =
    # 501 samples) and the largest of 3 or 6 antinodes is biased up by about that: spec 1 %
    # (eight sigma); regression 4e-3 (measured 2.3e-3 in-line, 5.5e-4 cross-flow)
    for row, amp in ((cross, a), (inline, b)):
        expected = math.sqrt(amp**2 / 2 + (NOISE * amp) ** 2) / d_o
        err = abs(row["rms_a_over_d"] / expected - 1)
        assert err < 0.01 and err < 4e-3, (row, expected)
    # the largest RMS sits on an antinode of the mode
    assert min(abs(cross["elevation_m"] - k * length / 6) for k in (1, 3, 5)) < 1e-9
    assert min(abs(inline["elevation_m"] - k * length / 12) for k in (1, 3, 5, 7, 9, 11)) < 1e-9
    # and is the largest nodal RMS of the last 10 s of the field itself, projected here
    keep = times >= 10.0 - 1e-9
    for row, x in ((cross, cf[keep]), (inline, il[keep])):
        rms = x.std(axis=0) / d_o
        assert row["rms_a_over_d"] == pytest.approx(rms.max(), rel=1e-12)
        assert row["elevation_m"] == z[int(np.argmax(rms))]


def test_the_window_rolls_over_and_memory_stays_bounded(rig):
    """Mode 3 at 1.3 Hz for 20 s, then mode 2 at 0.9 Hz: from t = 30 s on the window holds
    the second field alone, so the state equals that of a monitor started at 20 s; the buffer
    keeps its size however long the run."""
    cfg, riser = rig
    z, length, d_o = riser.z, cfg.riser.length, cfg.riser.outer_diameter
    a = 0.4 * d_o
    times = np.arange(int(60 * RATE) + 1) / RATE
    first = times < 20.0 - 1e-9
    mon = VivMonitor(cfg, riser)
    nbytes = mon._xy.nbytes
    capacity = math.ceil(WINDOW * RATE / 0.75) + 2
    assert mon.capacity == capacity
    waves1, waves2 = [[(3, a, F)], [(3, 0.1 * a, 2 * F)]], [[(2, a, 0.9)], [(4, 0.1 * a, 1.8)]]
    s1, _, _ = feed(mon, z, length, times[first], waves1)
    s2, _, _ = feed(mon, z, length, times[~first], waves2, seed=8)
    fresh = VivMonitor(cfg, riser, start=20.0)
    s3, _, _ = feed(fresh, z, length, times[~first], waves2, seed=8)
    by_time = {s.time: s for s in s2}
    assert s1[-1].row("crossflow")["mode"] == 3
    mixed = by_time[25.0]                         # 15..25 s: both fields in the window
    assert mixed.samples == int(WINDOW * RATE) + 1
    for s in s3:
        if s.time >= 30.0:
            np.testing.assert_array_equal(by_time[s.time].as_array(), s.as_array())
    end = by_time[60.0].row("crossflow")
    assert end["mode"] == 2 and abs(end["frequency_hz"] - 0.9) < HALF_BIN
    assert min(abs(end["elevation_m"] - k * length / 4) for k in (1, 3)) < 1e-9
    assert mon.samples == capacity and mon._xy.nbytes == nbytes


def test_faster_samples_are_thinned_to_the_output_rate_and_jitter_is_kept(rig):
    """Samples at 100 Hz give the state of their 50 Hz subset; ticks jittered by a solver
    step (1 ms) round a 50 Hz grid are all kept."""
    cfg, riser = rig
    z, length, d_o = riser.z, cfg.riser.length, cfg.riser.outer_diameter
    waves = [[(3, 0.5 * d_o, F)], [(6, 0.1 * d_o, 2 * F)]]
    fast = np.arange(int(12 * 2 * RATE) + 1) / (2 * RATE)
    a, b = VivMonitor(cfg, riser), VivMonitor(cfg, riser)
    # the same noise for the kept samples: draw at 100 Hz, feed every other one to b
    rng = np.random.default_rng(3)
    current = np.tile(0.6 * E_IL, (z.size, 1))
    for k, t in enumerate(fast):
        d, _, _ = field(z, length, t, waves, rng)
        sa = a.sample(float(t), d, current)
        sb = b.sample(float(t), d, current) if k % 2 == 0 else None
        if sb is not None:
            np.testing.assert_array_equal(sa.as_array(), sb.as_array())
    assert a.samples == b.samples == int(12 * RATE) + 1   # 12 s held (10 s used)
    jitter = np.random.default_rng(4).integers(-1, 2, 600) * 1e-3
    ticks = np.arange(600) / RATE + jitter
    ticks[0] = 0.0
    c = VivMonitor(cfg, riser)
    kept = [c.add(float(t), np.zeros((z.size, 3))) for t in ticks]
    assert all(kept)


def test_too_few_samples_or_no_motion_give_zeros_never_nan(rig):
    cfg, riser = rig
    z = riser.z
    n = z.size
    mon = VivMonitor(cfg, riser)
    offset = np.column_stack((0.05 * np.sin(np.pi * z / z[-1]), np.zeros(n), np.zeros(n)))
    first = mon.sample(0.0, offset, np.zeros((n, 2)))            # no current: in-line is x
    assert first.samples == 1 and np.array_equal(first.as_array(), np.zeros((2, 4)))
    for k in range(1, MIN_SAMPLES - 1):
        mon.add(k / RATE, offset)
    short = mon.update((MIN_SAMPLES - 2) / RATE, np.zeros((n, 2)))
    assert short.samples == MIN_SAMPLES - 1
    assert np.array_equal(short.as_array(), np.zeros((2, 4)))
    for k in range(MIN_SAMPLES - 1, 200):
        mon.add(k / RATE, offset)
    still = mon.update(199 / RATE, 30.0)
    arr = still.as_array()
    assert np.all(np.isfinite(arr))
    # a static offset only: no mode, no frequency, an RMS of round-off (the mean is removed)
    assert np.array_equal(arr[:, :2], np.zeros((2, 2)))
    assert np.all(arr[:, 2] < 1e-12)


def test_bad_samples_are_refused_and_change_nothing(rig):
    cfg, riser = rig
    n = riser.z.size
    mon = VivMonitor(cfg, riser)
    mon.add(0.0, np.zeros((n, 3)))
    for bad in (np.zeros((n - 1, 3)), np.zeros((n, 1)), np.zeros(n)):
        with pytest.raises(ValueError, match="shape"):
            mon.add(1.0, bad)
    nan = np.zeros((n, 3))
    nan[3, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        mon.add(1.0, nan)
    with pytest.raises(ValueError, match="NaN"):
        mon.add(math.inf, np.zeros((n, 3)))
    assert mon.samples == 1
    assert mon.add(1.0, np.zeros((n, 3)))     # a good sample still goes in
