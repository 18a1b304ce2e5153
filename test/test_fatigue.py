"""Fatigue core: S-N curves, hot-spot stress, rainflow, Miner, Dirlik, streaming rainflow.

Expected values come from the published S-N table (DNV-RP-C203, April 2016, held again here,
independently of the package's CSV), the ASTM E1049-85 worked example, and closed forms.
"""

import math

import numpy as np
import pytest

from riser_ros.model.fatigue.damage import (SECONDS_PER_YEAR, StreamingDamage, StreamingRainflow,
                                            dirlik_damage_rate, dirlik_damage_rate_of_record,
                                            hot_spot_damage, life_years, rainflow_cycles,
                                            rainflow_damage, spectral_moments)
from riser_ros.model.fatigue.monitor import HotSpots
from riser_ros.model.fatigue.sn_curves import SNCurve, dnv_classes, dnv_curve, user_curve

MPA = 1.0e6

# DNV-RP-C203 Edition April 2016. Table 2-1 (air) and Table 2-2 (seawater with CP):
# class: (m1, log_a1, m2, log_a2, fatigue limit at 1e7 cycles [MPa]); the same m2, log_a2 and
# fatigue limit hold in both environments; log_a1 in seawater with CP is the second entry below.
# Table 2-4 (free corrosion): class: log_a (m = 3).
TABLE_2_1 = {
    "B1": (4.0, 15.117, 5.0, 17.146, 106.97), "B2": (4.0, 14.885, 5.0, 16.856, 93.59),
    "C": (3.0, 12.592, 5.0, 16.320, 73.10), "C1": (3.0, 12.449, 5.0, 16.081, 65.50),
    "C2": (3.0, 12.301, 5.0, 15.835, 58.48), "D": (3.0, 12.164, 5.0, 15.606, 52.63),
    "E": (3.0, 12.010, 5.0, 15.350, 46.78), "F": (3.0, 11.855, 5.0, 15.091, 41.52),
    "F1": (3.0, 11.699, 5.0, 14.832, 36.84), "F3": (3.0, 11.546, 5.0, 14.576, 32.75),
    "G": (3.0, 11.398, 5.0, 14.330, 29.24), "W1": (3.0, 11.261, 5.0, 14.101, 26.32),
    "W2": (3.0, 11.107, 5.0, 13.845, 23.39), "W3": (3.0, 10.970, 5.0, 13.617, 21.05),
}
TABLE_2_2_LOG_A1 = {
    "B1": 14.917, "B2": 14.685, "C": 12.192, "C1": 12.049, "C2": 11.901, "D": 11.764,
    "E": 11.610, "F": 11.455, "F1": 11.299, "F3": 11.146, "G": 10.998, "W1": 10.861,
    "W2": 10.707, "W3": 10.570,
}
TABLE_2_4_LOG_A = {
    "B1": 12.436, "B2": 12.262, "C": 12.115, "C1": 11.972, "C2": 11.824, "D": 11.687,
    "E": 11.533, "F": 11.378, "F1": 11.222, "F3": 11.068, "G": 10.921, "W1": 10.784,
    "W2": 10.630, "W3": 10.493,
}
# 200 MPa lies above every curve's slope change, 20 MPa below every one (W3 in air: 21.05 MPa).
S_HIGH, S_LOW = 200.0, 20.0


def test_the_table_has_every_dnv_class():
    assert dnv_classes() == list(TABLE_2_1)


@pytest.mark.parametrize("cls", list(TABLE_2_1))
def test_dnv_curves_in_air_and_seawater_cp_at_two_ranges(cls):
    m1, log_a1, m2, log_a2, limit = TABLE_2_1[cls]
    for env, a1 in (("air", log_a1), ("seawater_cp", TABLE_2_2_LOG_A1[cls])):
        curve = dnv_curve(cls, env)
        n = curve.cycles_to_failure(np.array([S_HIGH, S_LOW]) * MPA)
        assert n[0] == pytest.approx(10.0 ** (a1 - m1 * math.log10(S_HIGH)), rel=1e-12)
        assert n[1] == pytest.approx(10.0 ** (log_a2 - m2 * math.log10(S_LOW)), rel=1e-12)
        # The table's fatigue limit is the range of 1e7 cycles (3-decimal constants: 0.5 %).
        assert curve.cycles_to_failure(limit * MPA) == pytest.approx(1e7, rel=5e-3)
    # The slope changes at 1e7 cycles in air and at 1e6 in seawater with CP.
    assert dnv_curve(cls, "air").n_switch == 1e7
    assert dnv_curve(cls, "seawater_cp").n_switch == 1e6


@pytest.mark.parametrize("cls", list(TABLE_2_4_LOG_A))
def test_dnv_free_corrosion_is_single_slope(cls):
    curve = dnv_curve(cls, "free_corrosion")
    for s in (S_HIGH, S_LOW):
        expected = 10.0 ** (TABLE_2_4_LOG_A[cls] - 3.0 * math.log10(s))
        assert curve.cycles_to_failure(s * MPA) == pytest.approx(expected, rel=1e-12)


def test_bad_curve_names_and_user_curve():
    with pytest.raises(ValueError):
        dnv_curve("Z9", "air")
    with pytest.raises(ValueError):
        dnv_curve("D", "vacuum")
    u = user_curve({"log_a1": 12.0, "m1": 3.0, "log_a2": 15.0, "m2": 5.0, "n_switch": 1e6})
    assert u.cycles_to_failure(200 * MPA) == pytest.approx(1e12 / 200.0**3, rel=1e-12)
    assert u.cycles_to_failure(50 * MPA) == pytest.approx(1e15 / 50.0**5, rel=1e-12)
    assert user_curve({"log_a1": 12.0, "m1": 3.0}).n_switch == math.inf
    assert u.cycles_to_failure(0.0) == math.inf


def test_hot_spot_stress_of_tension_and_bending():
    """A tube of D = 0.3 m, t = 0.02 m: sigma = T/A + M (D/2) / I, largest where the moment
    vector's plane meets the wall (theta = 0 for M_x, 90 deg for M_y, 45 deg for both)."""
    d, t = 0.3, 0.02
    area = math.pi / 4 * (d**2 - (d - 2 * t) ** 2)
    inertia = math.pi / 64 * (d**4 - (d - 2 * t) ** 4)
    tension = np.array([[1e5, 2e5, 0.0]])  # (n_t = 1, n_nodes = 3)
    moments = np.array([[[0.0, 0.0], [1e4, 0.0], [1e4, 1e4]]])
    f = 1.5 * (0.032 / 0.025) ** 0.25  # SCF (t / t_ref)^k
    spots = HotSpots(area, inertia, d, n_points=8, factor=f, thickness=0.032)  # no rounding
    s = spots.stress(tension, moments)
    assert s.shape == (1, 3, 8)
    assert s[0, 0] == pytest.approx(np.full(8, f * 1e5 / area), rel=1e-12)
    bend = 1e4 * d / 2 / inertia
    assert s[0, 1, 0] == pytest.approx(f * (2e5 / area + bend), rel=1e-12)
    assert s[0, 1, 2] == pytest.approx(f * 2e5 / area, rel=1e-9)  # theta = 90 deg: neutral axis
    assert np.argmax(s[0, 2]) == 1 and s[0, 2, 1] == pytest.approx(f * math.sqrt(2) * bend, rel=1e-12)
    # Without a time axis the shapes follow.
    assert spots.stress(tension[0], moments[0]).shape == (3, 8)


def test_rainflow_gives_the_astm_e1049_example_table():
    """ASTM E1049-85 (2011) section 5.4.4, Fig. 6: the history -2, 1, -3, 5, -1, 3, -4, 4, -2
    counts to ranges 3 (0.5 cycle), 4 (1.5), 6 (0.5), 8 (1.0), 9 (0.5) -- the standard's table,
    as the rainflow package's own tests quote it."""
    ranges, counts = rainflow_cycles([-2, 1, -3, 5, -1, 3, -4, 4, -2])
    table = {}
    for r, c in zip(ranges, counts):
        table[float(r)] = table.get(float(r), 0.0) + c
    assert table == {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}


@pytest.mark.parametrize("s_mpa", [100.0, 30.0])  # above and below F1/CP's 58.4 MPa slope change
def test_constant_amplitude_sine_damage_rate(s_mpa):
    """A sine of range S at f Hz fails at rate f / N(S) = f S^m / a on each segment. 1000 whole
    periods from 0 to 0: rainflow counts 999.5 cycles of range S and two halves of S/2, so the
    error is below 1/1000 (5e-4 less the halves' share)."""
    curve = dnv_curve("F1", "seawater_cp")
    m1, _, m2, log_a2, _ = TABLE_2_1["F1"]
    m, log_a = (m1, TABLE_2_2_LOG_A1["F1"]) if s_mpa > 58.4 else (m2, log_a2)
    f, periods, per_period = 0.5, 1000, 40
    t = np.arange(periods * per_period + 1) / (per_period * f)
    x = 0.5 * s_mpa * MPA * np.sin(2 * np.pi * f * t)
    rate = rainflow_damage(x, curve) / t[-1]
    expected = f * s_mpa**m / 10.0**log_a
    err = abs(rate / expected - 1.0)
    assert err < 1e-3  # spec: one cycle in 1000
    assert err < 6e-4  # regression (measured 4.1e-4 at 100 MPa, 4.7e-4 at 30 MPa)


def _gaussian_record(freq, psd, sample_rate, duration, seed):
    """A stationary Gaussian record with the one-sided PSD (random phases, exact amplitudes)."""
    n = int(duration * sample_rate)
    fg = np.fft.rfftfreq(n, 1.0 / sample_rate)
    g = np.interp(fg, freq, psd, left=0.0, right=0.0)
    amp = np.sqrt(2.0 * g * fg[1]) * n / 2.0
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, fg.size)
    return np.fft.irfft(amp * np.exp(1j * phase), n)


FREQ = np.linspace(0.0, 10.0, 20001)
SIGMA = 50.0 * MPA


def _scaled(shape):
    return shape * SIGMA**2 / np.trapezoid(shape, FREQ)


def test_narrow_band_gaussian_damage_rate():
    """E[D]/T = nu0 (2 sqrt2 sigma)^m Gamma(1 + m/2) / a (Rayleigh ranges), single slope m = 3,
    for a Gaussian peak at 1 Hz of 0.02 Hz standard deviation, 1e5 s at 20 Hz."""
    psd = _scaled(np.exp(-0.5 * ((FREQ - 1.0) / 0.02) ** 2))
    x = _gaussian_record(FREQ, psd, 20.0, 1.0e5, seed=1)
    curve = SNCurve.single_slope(11.299, 3.0)
    mom = spectral_moments(FREQ, psd)
    nu0, sigma = math.sqrt(mom[2] / mom[0]), math.sqrt(mom[0])
    expected = nu0 * (2 * math.sqrt(2) * sigma / MPA) ** 3 * math.gamma(2.5) / 10.0**11.299
    err = abs(rainflow_damage(x, curve) / 1.0e5 / expected - 1.0)
    assert err < 0.03  # spec
    assert err < 0.025  # regression (measured 1.41 % low: a finite band has slightly smaller ranges)
    # Dirlik reduces to the Rayleigh result for a narrow band.
    assert dirlik_damage_rate(FREQ, psd, curve) == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("name, shape, regression", [
    ("bimodal", np.exp(-0.5 * ((FREQ - 0.3) / 0.05) ** 2)
     + 0.5 * np.exp(-0.5 * ((FREQ - 2.0) / 0.2) ** 2), 0.03),
    ("band 0.1-2 Hz", ((FREQ > 0.1) & (FREQ < 2.0)).astype(float), 0.06),
])
def test_dirlik_against_rainflow_on_wide_band_records(name, shape, regression):
    """Dirlik's range density is a fit to simulated rainflow counts; published comparisons
    (Bishop 1988, Benasciutti and Tovo 2005) put it within about 10 % of rainflow damage for
    m = 3 to 5 on wide-band spectra, so 10 % is the tolerance, on the F1 curve in seawater with
    CP (bilinear) and from the record's Welch PSD as the analysis will use it."""
    psd = _scaled(shape)
    x = _gaussian_record(FREQ, psd, 20.0, 1.0e5, seed=2)
    curve = dnv_curve("F1", "seawater_cp")
    rf = rainflow_damage(x, curve) / 1.0e5
    err = abs(dirlik_damage_rate_of_record(x, 20.0, curve) / rf - 1.0)
    assert err < 0.10  # spec
    assert err < regression  # regression (measured 1.8 % bimodal, 3.9 % band, both low)


def test_turning_point_filter_keeps_the_package_count():
    """rainflow_cycles thins monotone runs in numpy before the package counts; on a record
    quantised to 5 MPa steps (many plateaus) the count equals the package's on the raw samples."""
    import rainflow

    psd = _scaled(np.exp(-0.5 * ((FREQ - 0.3) / 0.05) ** 2) + np.exp(-0.5 * ((FREQ - 2.0) / 0.2) ** 2))
    x = np.round(_gaussian_record(FREQ, psd, 20.0, 500.0, seed=5) / (5 * MPA)) * 5 * MPA
    raw = sorted((rng, count) for rng, _, count, _, _ in rainflow.extract_cycles(x.tolist()))
    assert sorted(zip(*rainflow_cycles(x))) == raw


def test_streaming_count_equals_offline_count():
    """Pieces of 1 to 500 samples of a wide-band record: every cycle closed by the updates plus
    the residue's half cycles is exactly the offline count of the whole history."""
    psd = _scaled(np.exp(-0.5 * ((FREQ - 0.3) / 0.05) ** 2) + np.exp(-0.5 * ((FREQ - 2.0) / 0.2) ** 2))
    x = np.round(_gaussian_record(FREQ, psd, 20.0, 2000.0, seed=3) / MPA) * MPA  # with plateaus
    rng = np.random.default_rng(4)
    cuts = np.cumsum(rng.integers(1, 500, size=400))
    cuts = cuts[cuts < x.size]
    stream = StreamingRainflow()
    got = []
    for piece in np.split(x, cuts):
        r, c = stream.update(piece)
        got += list(zip(r, c))
    assert len(stream.residue) < 100  # the residue stays short: it is the open stack
    got += list(zip(*stream.residue_cycles()))
    offline = list(zip(*rainflow_cycles(x)))
    assert sorted(got) == sorted(offline)
    # A half cycle closed by the starting-point rule is final, not residue: 0, 1, -2 closes
    # 0 -> 1 (range 1 <= the next range 3) and leaves 1, -2 open.
    s = StreamingRainflow()
    assert list(zip(*s.update([0.0, 1.0, -2.0]))) == [(1.0, 0.5)]
    assert s.residue.tolist() == [1.0, -2.0]
    # Plateaus and a piece that continues the last slope do not break it.
    s = StreamingRainflow()
    pieces = [[0.0, 1.0], [2.0, 2.0, -1.0], [3.0], [3.0, 0.0, 0.5], [-4.0]]
    got = [cyc for p in pieces for cyc in zip(*s.update(p))] + list(zip(*s.residue_cycles()))
    flat = [v for p in pieces for v in p]
    assert sorted(got) == sorted(zip(*rainflow_cycles(flat)))


@pytest.mark.parametrize("seed", range(6))
def test_streaming_count_of_long_residues_in_small_pieces_equals_offline(seed):
    """Beating and decaying oscillations keep a long residue (the stack of ever smaller or
    growing ranges); the count restarts inside it (only what new points can reach goes through
    the package again). Pieces of 1 to 8 samples, quantised values with plateaus and exact
    repeats of residue points: still exactly the offline count."""
    rng = np.random.default_rng(seed)
    t = np.arange(6000) * 0.02
    beat = np.sin(2 * np.pi * 1.5 * t) * (1.0 + 0.6 * np.sin(2 * np.pi * 0.03 * t + seed))
    decay = np.exp(-t / 30.0) * np.sin(2 * np.pi * 0.9 * t)
    x = np.round((beat + decay + 0.05 * rng.normal(size=t.size)) * 50.0) / 50.0
    cuts = np.cumsum(rng.integers(1, 9, size=t.size))
    stream = StreamingRainflow()
    got = []
    for piece in np.split(x, cuts[cuts < x.size]):
        got += list(zip(*stream.update(piece)))
    got += list(zip(*stream.residue_cycles()))
    assert sorted(got) == sorted(zip(*rainflow_cycles(x)))


def test_streaming_damage_per_hot_spot_equals_offline_damage():
    """Live Miner's sums over (3 nodes, 4 hot spots) in 1 s blocks: closed damage plus the
    residue's equals the offline damage of each hot spot to rounding (1e-12)."""
    psd = _scaled(np.exp(-0.5 * ((FREQ - 0.5) / 0.1) ** 2))
    x = np.stack([_gaussian_record(FREQ, psd, 20.0, 600.0, seed=10 + k) for k in range(12)], axis=1)
    stress = x.reshape(-1, 3, 4) + 100.0 * MPA
    curve = dnv_curve("F1", "seawater_cp")
    live = StreamingDamage((3, 4), curve)
    for block in np.split(stress, 600):
        live.update(block)
    offline = hot_spot_damage(stress, curve)
    assert offline.shape == (3, 4) and np.all(offline > 0)
    assert live.damage_with_residue() == pytest.approx(offline, rel=1e-12)
    assert np.all(live.damage < offline)  # the open residue holds the largest ranges


def test_life_from_damage_rate_and_dff():
    assert life_years(1.0 / SECONDS_PER_YEAR) == pytest.approx(1.0)
    assert life_years(1.0 / SECONDS_PER_YEAR, dff=10.0) == pytest.approx(0.1)
    assert life_years(0.0) == math.inf
