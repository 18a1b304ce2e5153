"""The one-degree-of-freedom VIV harness (riser_ros.model.viv.single_dof): elastically mounted
cylinders driven by either wake model, as a documented check of the models (the single-cylinder
targets of issue 10 are withdrawn: no traceable digitised free-vibration data exists here; the
models are validated on riser measurements instead, docs/viv_validation.md).

What is asserted is what the harness's numerics must do whatever the data: a bounded response,
the Strouhal law of the Facchinetti oscillator outside lock-in at m* = 10, the coupled step's
second order in dt, bit-identical runs for a seed, a synchronisation model that is off in
still water, and the free phase of a still cylinder. The response curves themselves (peak
A*, the end of synchronisation, the lower branch against Govardhan & Williamson's f*_lower)
are figures, printed here (``pytest -s``) and plotted by docs/plot_viv_single_dof.py
(docs/physics.md §10 quotes them).

Conventions: A* = sqrt(2) RMS(Y) / D over the last 60 natural periods of 150; f the
periodogram peak; zeta = (m* zeta) / m* with m* zeta = 0.013; outside lock-in is U_r <= 3 or
U_r >= 10.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from riser_ros.model.viv.coefficients import SynchronisationCoefficients
from riser_ros.model.viv.single_dof import (ElasticCylinders, lower_branch_frequency_ratio,
                                            synchronisation_end)
from riser_ros.model.viv.synchronisation import SynchronisationBank

UR = np.arange(2.0, 17.01, 1.0)
MASS_DAMPING = 0.013
ST = 0.2
LOCKED = 0.2                 # A* above which a cylinder counts as synchronised [-]


def summarise(model: str, mass_ratio: float) -> dict:
    cyl = ElasticCylinders(mass_ratio, MASS_DAMPING / mass_ratio, UR, model)
    r = cyl.run(150, 60)
    a, fr = r.amplitude(), r.frequency_ratio()
    locked = a > LOCKED
    end = synchronisation_end(UR, a, LOCKED)
    start = float(UR[np.nonzero(locked)[0][0]]) if locked.any() else math.nan
    lower = locked & (UR >= start + 0.5 * (end - start))
    outside = (UR <= 3.0) | (UR >= 10.0)      # well outside U_r = 1 / St (as test_viv_oscillator)
    strouhal_error = np.abs(fr[outside] / (ST * UR[outside]) - 1.0)
    return dict(amplitude=a, frequency=fr, peak=float(a.max()), end=end,
                lower=float(np.median(fr[lower])) if lower.any() else math.nan,
                outside=UR[outside], strouhal_error=strouhal_error,
                end_is_sweep_end=end == UR[-1])


@pytest.fixture(scope="module")
def results():
    out = {(m, ms): summarise(m, ms) for m in ("facchinetti", "synchronisation")
           for ms in (2.4, 10.0)}
    print("\n  model            m*    peak A* (1.0)  sync end U_r (11)  lower f/fn (GW)"
          "   max Strouhal error outside")
    for (m, ms), s in out.items():
        gw = lower_branch_frequency_ratio(ms)
        se = s["strouhal_error"]
        print(f"  {m:15s} {ms:5.1f}  {s['peak']:6.3f}        {s['end']:5.1f}"
              f"{'+' if s['end_is_sweep_end'] else ' '}             {s['lower']:6.3f} "
              f"({gw:5.3f})    {se.max() if se.size else math.nan:6.3f}")
        for u, a, f in zip(UR, s["amplitude"], s["frequency"]):
            print(f"      U_r {u:5.1f}  A* {a:6.3f}  f/f_n {f:6.3f}  St U_r {ST * u:6.3f}")
    return out


def test_govardhan_williamson_lower_branch_formula():
    for ms in (2.4, 10.0):
        assert lower_branch_frequency_ratio(ms) == pytest.approx(
            math.sqrt((ms + 1) / (ms - 0.54)), rel=1e-15)


def test_strouhal_law_outside_lock_in_facchinetti_heavy(results):
    """m* = 10: outside lock-in f = St U / D within 6 % (the tolerance of
    test_viv_oscillator.test_lock_in_band)."""
    s = results[("facchinetti", 10.0)]
    assert s["outside"].size >= 8
    assert s["strouhal_error"].max() < 0.06


@pytest.mark.parametrize("model", ["facchinetti", "synchronisation"])
def test_amplitude_is_bounded(results, model):
    for ms in (2.4, 10.0):
        assert results[(model, ms)]["amplitude"].max() < 1.5


def _final_state(model: str, steps_per_period: int) -> np.ndarray:
    cyl = ElasticCylinders(2.4, MASS_DAMPING / 2.4, [5.0, 8.0], model,
                           steps_per_period=steps_per_period, initial_displacement=0.01)
    cyl.run(4, 0)
    return np.concatenate([cyl.y / cyl.diameter, cyl.v / (cyl.diameter * 0.5)])


@pytest.mark.parametrize("model", ["facchinetti", "synchronisation"])
def test_coupled_step_is_second_order(model):
    """Errors against a 16x finer run fall 4x per halving of dt (order >= 1.8)."""
    ref = _final_state(model, 1600)
    errs = [np.abs(_final_state(model, s) - ref).max() for s in (100, 200)]
    order = math.log2(errs[0] / errs[1])
    print(f"\n  {model}: errors {errs}, order {order:.2f}")
    assert order > 1.8
    assert order < 2.5          # regression bound near the measured ~2


@pytest.mark.parametrize("model", ["facchinetti", "synchronisation"])
def test_same_seed_is_bit_identical(model):
    a = ElasticCylinders(2.4, 0.005, [4.0, 6.0], model, seed=7).run(3, 3).y
    b = ElasticCylinders(2.4, 0.005, [4.0, 6.0], model, seed=7).run(3, 3).y
    c = ElasticCylinders(2.4, 0.005, [4.0, 6.0], model, seed=8).run(3, 3).y
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def _bank(n: int, diameter: float, dt: float) -> SynchronisationBank:
    return SynchronisationBank(n, diameter, SynchronisationCoefficients(1.0, 0.18, 0.08),
                               dt=dt, threshold_speed=1e-6)


def test_synchronisation_model_is_off_in_still_water():
    m = _bank(3, 0.05, 1e-3)
    current = np.zeros((2, 3))
    current[0, 1] = 0.3
    m.set_ambient(current)
    phase0 = m.phase.copy()
    motion = np.full((2, 3), 1e-3)
    for _ in range(10):
        m.advance(current, motion, 10 * motion, motion)
    rel = current - motion
    f = m.force(rel)
    assert np.all(f[:, [0, 2]] == 0.0) and np.array_equal(m.phase[:, [0, 2]], phase0[:, [0, 2]])
    assert np.all(f[:, 1] != 0.0)


def test_a_still_cylinder_sheds_at_the_centre_frequency():
    """A cylinder held still pulls no phase (its motion's phase is undefined): dphi/dt =
    2 pi f_0 U / D, so the phase turns at the centre frequency exactly (the rotation series
    to 1e-15 at this step)."""
    d, u, dt = 0.05, 0.5, 1e-4
    m = _bank(1, d, dt)
    current = np.array([[u], [0.0]])
    m.set_ambient(current)
    still = np.zeros((2, 1))
    c0, s0 = m.phase[:, 0]
    steps = 20000
    for _ in range(steps):
        m.advance(current, still, still, still)
    turned = math.atan2(m.phase[1, 0] * c0 - m.phase[0, 0] * s0,
                        m.phase[0, 0] * c0 + m.phase[1, 0] * s0)
    expected = (2 * math.pi * 0.18 * u / d * steps * dt) % (2 * math.pi)
    expected = (expected + math.pi) % (2 * math.pi) - math.pi
    assert turned == pytest.approx(expected, abs=1e-9)
    assert m.rate[0] == pytest.approx(2 * math.pi * 0.18 * u / d, rel=1e-15)
