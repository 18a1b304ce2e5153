"""The synchronisation model (riser_ros.model.viv.synchronisation, .synchronisation_coupling,
.coefficients; docs/physics.md §10) against its closed forms and on the riser.

Closed forms:
- Lock-in (Adler's equation). A cylinder moved across the current as y = Y sin(2 pi f t) has a
  motion phase phi_y = 2 pi f t, so psi = phi_y - phi obeys dpsi/dt = 2 pi (U / D) [(f^ -
  f_0) - df sin psi], f^ = f D / U. It has a fixed point (the shedding locks onto the motion,
  f_s = f) exactly while |f^ - f_0| <= df; outside it drifts at the mean rate
  2 pi (U / D) sign(a) sqrt(a^2 - df^2), a = f^ - f_0, so the mean shedding frequency is
  f_s D / U = f^ - sign(a) sqrt(a^2 - df^2). (U_n = sqrt(U^2 + y_t^2) moves these by
  (pi f^ Y/D)^2 / 2, 6e-5 at Y = 0.01 D.)
- Second order in dt: the coupled 1-DOF cylinder and the riser (fitted log-log slopes).
- Chaplin's drag amplification and the C_v(A/D) table of Thorsen et al. (2016) at their
  published points.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from riser_ros.analysis.viv_response import viv_response_of_run
from riser_ros.model import Simulator, load_config
from riser_ros.model.config_fields import ConfigError
from riser_ros.model.runs.run import run_simulation
from riser_ros.model.viv.coefficients import (SETS, THORSEN2016_CV, SynchronisationCoefficients,
                                              chaplin_amplification, excitation_at)
from riser_ros.model.viv.single_dof import ElasticCylinders, forced_shedding_frequency
from riser_ros.model.viv.synchronisation import SynchronisationBank, rotation

CONFIG = Path(__file__).resolve().parent.parent / "config" / "riser.yaml"


def adler(fr: np.ndarray, c: SynchronisationCoefficients) -> np.ndarray:
    """Mean shedding frequency f_s D / U [-] of Adler's equation at f D / U = fr."""
    a = fr - c.centre_frequency
    drift = np.sqrt(np.maximum(a * a - c.half_band**2, 0.0))
    return np.where(np.abs(a) <= c.half_band, fr, fr - np.sign(a) * drift)


@pytest.mark.parametrize("name", ["generic", "ulveseter2019", "andersen2024"])
def test_lock_in_band_edges_and_drift_follow_adlers_equation(name):
    c = SETS[name]
    lo, hi = c.centre_frequency - c.half_band, c.centre_frequency + c.half_band
    inside = np.array([lo + 0.002, c.centre_frequency, hi - 0.002])
    outside = np.array([lo - 0.04, lo - 0.002, hi + 0.002, hi + 0.04, 2.5 * c.centre_frequency])
    fr = np.concatenate([inside, outside])
    fs = forced_shedding_frequency(fr, c)
    exact = adler(fr, c)
    # locked: f_s = f to 1e-6 (spec; the U_n correction is 6e-5 of the band edges, not of f_s
    # inside, where the phase locks exactly); measured <= 1.5e-7
    np.testing.assert_allclose(fs[:3], fr[:3], rtol=1e-6)
    # drifting: within 1e-3 of Adler's mean rate in f D / U (spec: the beat over the 200
    # periods averaged, plus the U_n correction); measured <= 2e-4
    np.testing.assert_allclose(fs[3:], exact[3:], atol=1e-3)
    # the drift is a real one: just outside the band the shedding is no longer at f
    assert np.all(np.abs(fs[3:] - fr[3:]) > 0.01)


def test_forced_shedding_converges_at_second_order_in_dt():
    """Drifting outside the band (f^ = f_0 + 1.5 df): the mean shedding frequency over a
    fixed time against a 4 x finer step; log-log slope 2 +- 0.3."""
    c = SETS["generic"]
    fr = np.array([c.centre_frequency + 1.5 * c.half_band])
    steps = (25, 50, 100)
    ref = forced_shedding_frequency(fr, c, steps_per_period=400, periods=40, record=40)
    err = [abs(forced_shedding_frequency(fr, c, steps_per_period=s, periods=40, record=40)
               - ref)[0] for s in steps]
    slope = -np.polyfit(np.log(steps), np.log(err), 1)[0]
    print("errors", err, "slope", slope)
    assert slope == pytest.approx(2.0, abs=0.3)


def test_free_cylinder_converges_at_second_order_in_dt():
    """The coupled 1-DOF cylinder (structure, drag and phase) in lock-in, m* 2.4: the
    displacement after 30 natural periods at 25, 50, 100 steps per period against 400."""
    def y_end(steps: int) -> float:
        cyl = ElasticCylinders(2.4, 0.013 / 2.4, [6.0], "synchronisation",
                               steps_per_period=steps, initial_displacement=0.02)
        cyl.run(30, 1)
        return float(cyl.y[0])
    ref = y_end(400)
    steps = (50, 100, 200)
    err = [abs(y_end(s) - ref) for s in steps]
    slope = -np.polyfit(np.log(steps), np.log(err), 1)[0]
    print("errors", err, "slope", slope)
    assert slope == pytest.approx(2.0, abs=0.3)


def test_rotation_series_and_the_bank_keep_unit_phases():
    theta = np.linspace(-1.0, 1.0, 201)
    c, s = rotation(theta)
    # Taylor to theta^7: remainder theta^8 / 8! < 2.5e-5 at 1 rad (spec); measured 2.5e-5
    np.testing.assert_allclose(c, np.cos(theta), atol=2.6e-5)
    np.testing.assert_allclose(s, np.sin(theta), atol=2.6e-5)
    small = np.linspace(-0.05, 0.05, 11)
    np.testing.assert_allclose(rotation(small)[0], np.cos(small), atol=1e-16)
    np.testing.assert_allclose(rotation(small)[1], np.sin(small), atol=1e-16)
    # a long run keeps the phases on the unit circle (renormalised every step)
    bank = SynchronisationBank(3, 0.028, SETS["ulveseter2019"], dt=5e-4, threshold_speed=1e-3)
    current = np.array([[0.5, 0.8, 1.0], [0.0, 0.1, -0.2]])
    bank.set_ambient(current)
    rng = np.random.default_rng(1)
    for _ in range(20000):
        m = rng.normal(size=(3, 2, 3)) * 0.01
        bank.advance(current, m[0], m[1], m[2])
    for phase in (bank.phase, bank.inline_phase):
        np.testing.assert_allclose(np.hypot(*phase), 1.0, atol=4e-16)


def test_coefficient_tables_at_their_published_points():
    ad = np.array([a for a, _ in THORSEN2016_CV])
    cv = np.array([c for _, c in THORSEN2016_CV])
    table_ad, table_cv = SETS["thorsen2016"].table_arrays()
    np.testing.assert_array_equal(excitation_at(ad, table_ad, table_cv), cv)
    # between points: linear; beyond: held
    assert excitation_at(np.array([0.025]), table_ad, table_cv)[0] == pytest.approx(
        0.5 * (0.352 + 0.484), rel=1e-12)
    assert excitation_at(np.array([1.5]), table_ad, table_cv)[0] == 0.0
    # a constant set is a one-point table
    g_ad, g_cv = SETS["generic"].table_arrays()
    np.testing.assert_array_equal(excitation_at(np.array([0.0, 0.5, 2.0]), g_ad, g_cv), 0.8)
    # Chaplin et al. (2005a) Eq. 4 at s = 0, 0.3, 1/sqrt(2)
    np.testing.assert_allclose(chaplin_amplification(np.array([0.0, 0.3, 1 / math.sqrt(2)])),
                               [1.0, 1.0 + 0.69 + 0.153, 1.0 + 2.3 / math.sqrt(2) + 0.85],
                               rtol=1e-14)


def test_named_sets_fix_their_keys_and_custom_takes_them():
    cfg = load_config(CONFIG)
    assert cfg.viv.synchronisation_coefficients() == SETS[cfg.viv.coefficients]
    with pytest.raises(ConfigError, match="viv.half_band: is read only with viv.coefficients"):
        cfg.replace(**{"viv.half_band": 0.05})
    custom = cfg.replace(**{"viv.coefficients": "custom", "viv.centre_frequency": 0.16,
                            "viv.half_band": 0.05, "viv.cv_table": [0.0, 0.5, 1.0, 0.0]})
    c = custom.viv.synchronisation_coefficients()
    assert (c.centre_frequency, c.half_band, c.cv_table) == (0.16, 0.05, ((0.0, 0.5),
                                                                          (1.0, 0.0)))
    with pytest.raises(ConfigError, match="hydro.drag_coefficient"):
        cfg.replace(**{"viv.coefficients": "andersen2024"})
    ok = cfg.replace(**{"viv.coefficients": "andersen2024", "hydro.drag_coefficient": 1.16})
    assert ok.viv.synchronisation_coefficients().excitation == 1.28
    for bad, key in (({"viv.coefficients": "custom", "viv.half_band": 0.3}, "viv.coefficients"),
                     ({"viv.coefficients": "custom", "viv.cv_table": [0.0, 1.0, 0.0]},
                      "viv.cv_table"),
                     ({"viv.coefficients": "custom", "viv.cv_table": [0.5, 1.0, 0.2, 0.0]},
                      "viv.coefficients"),
                     ({"viv.model": "stochastic"}, "viv.model"),
                     ({"viv.drag_amplification": "true"}, "viv.drag_amplification")):
        with pytest.raises(ConfigError, match=key):
            cfg.replace(**bad)


def riser(speed: float, *extra: str) -> Simulator:
    return Simulator(load_config(CONFIG, [f"current.speed={speed}", *extra]))


def test_still_water_carries_no_force_and_a_still_riser_stays_still():
    sim = riser(0.6)
    sim.advance(2.0)
    z_max = sim.config.current.z_max
    still = sim.riser.z > z_max + 1e-9
    wet = (sim.riser.z < z_max) & (sim.riser.z > 0)
    assert np.all(sim.lift_force[still] == 0.0) and np.all(sim.wake_variable[still] == 0.0)
    assert np.all(np.abs(sim.lift_force[wet]).max(axis=1) > 0)
    calm = riser(0.0)
    axial = calm.displacements[:, 2].copy()      # the static stretch under the tension
    calm.advance(1.0)
    assert np.all(calm.displacements[:, :2] == 0.0) and np.all(calm.lift_force == 0.0)
    np.testing.assert_allclose(calm.displacements[:, 2], axial, atol=1e-15)


def test_seeded_phases_reproduce_the_run_and_vary_along_the_riser():
    a, b = riser(0.5), riser(0.5)
    phases = a.viv.bank.phase[:, a.viv.bank.active]
    angles = np.arctan2(phases[1], phases[0])
    assert np.unique(np.round(angles, 6)).size == angles.size     # no two alike
    a.advance(2.0)
    b.advance(2.0)
    assert np.array_equal(a.displacements, b.displacements)
    snapshot = a.displacements
    a.reset()
    a.advance(2.0)
    assert np.array_equal(a.displacements, snapshot)
    other = riser(0.5, "viv.seed=7")
    assert not np.array_equal(other.viv.bank.phase, b.viv.bank.phase)


def mesh_response(n_elements: int) -> tuple[dict, float]:
    """The VIV metrics of 40 s at 0.6 m/s (the last 30 s) on ``n_elements``, and the largest
    second difference of the cross-flow RMS profile over its peak [-] (a mesh-scale zig-zag
    shows there)."""
    cfg = load_config(CONFIG, ["current.speed=0.6", f"solver.n_elements={n_elements}",
                               "analysis.transient=10.0"])
    res = run_simulation(cfg, 40.0, [], sample_rate=100.0, live_fatigue=False)
    rms = res.displacement[res.time >= 10.0, :, 1].std(axis=0)
    zig = np.abs(rms[1:-1] - 0.5 * (rms[:-2] + rms[2:])).max() / rms.max()
    return viv_response_of_run(cfg, res).as_dict(), float(zig)


def test_the_response_converges_under_mesh_refinement():
    """50 to 400 elements at 0.6 m/s (spec: the Hermite elements need no neighbour averaging
    of the kinematics, docs/physics.md §10): the same dominant mode everywhere and its
    frequency within 2 % (measured 1 %); sigma/D within 15 % of the finest mesh's: the
    response has two branches here, about 0.32 and 0.36, and a mesh (or a seed) may settle on
    either (measured 0.321 - 0.359); and the second difference of the RMS profile shrinks like
    h^2 (fitted slope > 1.5, measured 2.0 - 2.2): a zig-zag pumped by the phases would hold it
    or make it grow."""
    meshes = (50, 100, 200, 400)
    out = {n: mesh_response(n) for n in meshes}
    ref = out[400][0]
    for n in meshes:
        m, zig = out[n]
        print(n, "elements:", m["crossflow_mode"], m["crossflow_frequency_hz"],
              m["crossflow_sigma_over_d"], zig)
        assert m["crossflow_mode"] == ref["crossflow_mode"]
        assert m["crossflow_frequency_hz"] == pytest.approx(ref["crossflow_frequency_hz"],
                                                            rel=0.02)
        assert m["crossflow_sigma_over_d"] == pytest.approx(ref["crossflow_sigma_over_d"],
                                                            rel=0.15)
    slope = np.polyfit(np.log(meshes), np.log([out[n][1] for n in meshes]), 1)[0]
    assert -slope > 1.5


@pytest.mark.parametrize("extra", [(), ("viv.coefficients=generic",
                                        "viv.drag_amplification=chaplin"),
                                   ("viv.coefficients=thorsen2016",
                                    "viv.drag_amplification=vandiver")])
def test_the_riser_response_converges_at_second_order_in_dt(extra):
    """The displacement field 0.5 s after the synchronisation model starts from the static
    state at 0.6 m/s (phases from their seed, the top spring on), at dt = 1 ms .. 0.125 ms
    against 15.6 us: fitted log-log slope 2 +- 0.3 (measured 1.95 - 2.02). 20 elements: the
    seeded phases vary node to node and load every mode, and a finer mesh's highest modes
    (omega dt > 1) reach the asymptotic rate only at smaller steps."""
    def field(dt: float) -> np.ndarray:
        sim = riser(0.6, f"solver.dt={dt}", "solver.n_elements=20", *extra)
        sim.advance(0.5)
        return sim.displacements[:, :2]
    ref = field(1.5625e-5)
    dts = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
    err = [np.abs(field(dt) - ref).max() for dt in dts]
    slope = np.polyfit(np.log(dts), np.log(err), 1)[0]
    print("errors", err, "slope", slope)
    assert slope == pytest.approx(2.0, abs=0.3)
