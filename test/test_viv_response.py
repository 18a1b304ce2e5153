"""Response statistics (riser_ros.model.runs.response) on synthetic series built from known modes,
amplitudes and frequencies, so every expected value is known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from riser_ros.model import Riser, compute_modes, load_config
from riser_ros.model.runs.response import (MIN_SAMPLES, STILL_RMS_OVER_D, modal_energies,
                                           split_directions, statistics_window, summarise_response)

D = 0.028
DT = 0.01                       # [s] sampling interval
DURATION = 40.0                 # [s] after the transient
THETA = math.radians(30.0)      # current direction


@pytest.fixture(scope="module")
def modes():
    return compute_modes(Riser(load_config(None, ["solver.n_elements=40"])), 10)


def synthetic(modes, transient: float = 0.0):
    """In-line: a static offset plus mode 2 at 1.1 Hz; cross-flow: mode 5 at 3.7 Hz plus a
    weaker mode 3 at 2.3 Hz; rotated to x, y for a current at 30 degrees. Returns the series
    (n_t, n_nodes, 2) [m] and the parts."""
    t = np.arange(int(round((DURATION + transient) / DT))) * DT
    phi = modes.shapes
    z = modes.elevation
    offset = 0.05 * np.sin(np.pi * z / z[-1])                       # [m]
    inline = offset + 0.004 * np.outer(np.sin(2 * np.pi * 1.1 * t), phi[1])
    cross = (0.010 * np.outer(np.sin(2 * np.pi * 3.7 * t), phi[4])
             + 0.003 * np.outer(np.sin(2 * np.pi * 2.3 * t), phi[2]))
    n_tr = int(round(transient / DT))
    inline[:n_tr] += 5.0                                            # a wild start-up
    cross[:n_tr] -= 5.0
    e = np.array([math.cos(THETA), math.sin(THETA)])
    ep = np.array([-e[1], e[0]])
    xy = inline[..., None] * e + cross[..., None] * ep
    return xy, inline[n_tr:], cross[n_tr:]


def test_split_directions_inverts_the_rotation(modes):
    xy, inline, cross = synthetic(modes)
    i, c = split_directions(xy, 30.0)
    np.testing.assert_allclose(i, inline, atol=1e-15)
    np.testing.assert_allclose(c, cross, atol=1e-15)


def test_summary_of_known_modes(modes):
    xy, inline, cross = synthetic(modes, transient=5.0)
    s = summarise_response(xy, 30.0, modes, DT, D, transient=5.0)
    c, i = s["crossflow"], s["inline"]
    # cross-flow: mode 5 at 3.7 Hz carries the most strain energy (omega^2 a^2)
    assert c.dominant_mode == 5
    assert c.dominant_frequency_hz == pytest.approx(3.7, abs=0.02)
    rms = np.sqrt((0.010 * modes.shapes[4]) ** 2 / 2 + (0.003 * modes.shapes[2]) ** 2 / 2)
    assert c.max_rms_a_over_d == pytest.approx(rms.max() / D, rel=0.01)
    assert c.max_displacement_m == pytest.approx(np.abs(cross).max(), rel=1e-12)
    assert c.max_displacement_m <= 0.013 + 1e-12
    # in-line: the static offset is no mode and no RMS; mode 2 at 1.1 Hz
    assert i.dominant_mode == 2
    assert i.dominant_frequency_hz == pytest.approx(1.1, abs=0.02)
    assert i.max_rms_a_over_d == pytest.approx(0.004 / math.sqrt(2) / D, rel=0.01)
    assert i.max_displacement_m == pytest.approx(np.abs(inline).max(), rel=1e-12)
    assert set(c.as_dict()) == {"max_displacement_m", "max_rms_a_over_d",
                                "dominant_frequency_hz", "dominant_mode"}


def test_nodal_current_with_still_water_gives_the_same_split(modes):
    xy, _, _ = synthetic(modes)
    n = modes.elevation.size
    current = np.zeros((n, 2))
    current[: n // 2] = 0.7 * np.array([math.cos(THETA), math.sin(THETA)])
    a = summarise_response(xy, current, modes, DT, D)
    b = summarise_response(xy, 30.0, modes, DT, D)
    for key in a:
        for field, value in a[key].as_dict().items():
            assert value == pytest.approx(b[key].as_dict()[field], rel=1e-12), (key, field)


def test_modal_energies_pick_out_the_modes(modes):
    t = np.arange(2000) * DT
    x = 0.01 * np.outer(np.sin(2 * np.pi * 3.7 * t), modes.shapes[4])
    e = modal_energies(x, modes, mass_per_length=2.5)
    others = np.delete(e, 4)
    assert others.max() < 1e-12 * e[4]
    h = np.diff(modes.elevation)
    w = np.zeros(h.size + 1)
    w[:-1] += h / 2
    w[1:] += h / 2
    m5 = 2.5 * np.sum(w * modes.shapes[4] ** 2)
    omega5 = 2 * np.pi * modes.frequencies_hz[4]
    assert e[4] == pytest.approx(0.5 * m5 * omega5**2 * np.mean(x[:, np.argmax(
        np.abs(modes.shapes[4]))] ** 2 / np.abs(modes.shapes[4]).max() ** 2), rel=1e-9)


def test_still_response_reports_no_frequency_or_mode(modes):
    xy = np.zeros((100, modes.elevation.size, 2))
    s = summarise_response(xy, 0.0, modes, DT, D)
    for d in s.values():
        assert d.max_rms_a_over_d == 0.0 and d.max_displacement_m == 0.0
        assert d.dominant_frequency_hz is None and d.dominant_mode is None


@pytest.mark.parametrize("amplitude_over_d, moving", [(0.0, False), (1e-12, False),
                                                      (0.1 * STILL_RMS_OVER_D, False),
                                                      (10 * STILL_RMS_OVER_D, True),
                                                      (1e-3, True)])
def test_motion_below_the_still_threshold_has_no_frequency_or_mode(modes, amplitude_over_d,
                                                                   moving):
    """A static offset of 2 D_o with mode 3 at 2.3 Hz of RMS amplitude ``amplitude_over_d``
    D_o at the node of largest |phi_3| on top (round-off of a riser at rest is about
    4e-14 D_o, the RMS of this offset alone 2e-13 D_o): a frequency and mode only above
    STILL_RMS_OVER_D, and then the right ones."""
    t = np.arange(4000) * DT
    phi = modes.shapes[2] / np.abs(modes.shapes[2]).max()
    offset = 2 * D * np.sin(np.pi * modes.elevation / modes.elevation[-1])
    a = math.sqrt(2) * amplitude_over_d * D                 # sine amplitude of that RMS [m]
    inline = offset + a * np.outer(np.sin(2 * np.pi * 2.3 * t), phi)
    xy = np.stack([inline, np.zeros_like(inline)], axis=-1)
    i = summarise_response(xy, 0.0, modes, DT, D)["inline"]
    # abs: the round-off of the RMS of a 2 D_o offset in float64, measured 1.6e-13
    assert i.max_rms_a_over_d == pytest.approx(amplitude_over_d, rel=1e-3, abs=1e-12)
    if moving:
        assert i.dominant_mode == 3
        assert i.dominant_frequency_hz == pytest.approx(2.3, abs=0.25 / (t.size // 2 * DT))
    else:
        assert i.dominant_frequency_hz is None and i.dominant_mode is None


def test_too_few_samples_give_null_statistics_but_the_peak(modes):
    xy = np.full((MIN_SAMPLES - 1, modes.elevation.size, 2), 0.01)
    for d in summarise_response(xy, 0.0, modes, DT, D).values():
        assert d.max_displacement_m == pytest.approx(0.01, rel=1e-15)
        assert d.max_rms_a_over_d is None and d.dominant_frequency_hz is None
        assert d.dominant_mode is None


@pytest.mark.parametrize("n, transient, start, applied, n_warnings", [
    (501, 5.0, 250, 5.0, 0),      # 10 s at 50 Hz: the configured transient
    (301, 5.0, 150, 3.0, 1),      # 6 s: only the first half is skipped
    (301, 0.0, 0, 0.0, 0),
    (6, 5.0, 3, 0.05, 2),         # 0.1 s: half skipped, and too few samples left
])
def test_statistics_window_rule(n, transient, start, applied, n_warnings):
    t = np.arange(n) * 0.02 + 1e-10 * np.sin(np.arange(n))   # sub-ns jitter, as read back
    w = statistics_window(t, transient)
    assert (w.start, len(w.warnings)) == (start, n_warnings)
    assert w.transient_s == pytest.approx(applied, abs=1e-9)


@pytest.mark.parametrize("args, match", [
    ((np.zeros((100, 41)), 0.0, DT, D, 0.0), "samples"),
    ((np.zeros((100, 41, 2)), 0.0, DT, D, 1.0), "samples"),
    ((np.zeros((100, 41, 2)), 0.0, -1.0, D, 0.0), "dt"),
    ((np.zeros((100, 41, 2)), np.zeros(2), DT, D, 0.0), "not zero"),
    ((np.zeros((100, 41, 2)), np.zeros((7, 2)), DT, D, 0.0), "shape"),
    ((np.full((100, 41, 2), np.nan), 0.0, DT, D, 0.0), "NaN")])
def test_bad_input_raises(modes, args, match):
    disp, current, dt, dia, transient = args
    with pytest.raises(ValueError, match=match):
        summarise_response(disp, current, modes, dt, dia, transient)
