"""The moving top pin (riser_ros/model/loads/top_motion.py, docs/physics.md §5): a prescribed top
displacement as an inhomogeneous boundary condition.

Expectations come from closed forms: the static shape of a string under a top offset (straight
for uniform tension, u = Delta int_0^z dz'/T / int_0^L dz'/T for T(z)), the modal series of a
pinned-pinned tensioned beam under harmonic motion of one support with Rayleigh damping, and
the scheme's order in dt.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from riser_ros.model import Config, Simulator
from riser_ros.model.config_fields import ConfigError
from riser_ros.model.loads.top_motion import OffsetError, top_coupling
from riser_ros.model.solver.input_guard import reason_of
from riser_ros.model.solver.inputs import InputError
from riser_ros.model.structure import elements as el

#: gravity 0 and no pressures: T_e = riser.top_tension all along
UNIFORM = {"fluid.gravity": 0.0, "solver.n_elements": 40}


def test_coupling_columns_are_the_assembled_columns_of_the_top_translation():
    """The coupling columns equal the column of u_N of the globally assembled matrices
    (an independent assembly over all DOFs, then the rows of the free DOFs)."""
    sim = Simulator(Config().replace(**{"solver.n_elements": 12, "flow.rate": 1e-4}))
    r, p = sim.riser, sim.riser.props
    n = r.n_nodes
    t = sim.effective_tension
    u = p.flow_speed(sim.flow_rate)
    ones = np.ones(r.n_elements)
    m = el.assemble(el.beam_mass(r.h, p.transverse_mass * ones), 2, n).toarray()
    k = (el.assemble(el.beam_bending(r.h, p.bending_stiffness * ones), 2, n)
         + el.assemble(el.beam_geometric(r.h, el.at_gauss(t - p.contents_mass * u**2)), 2,
                       n)).toarray()
    g = el.assemble(el.beam_gyroscopic(r.h, 2 * p.contents_mass * u * ones), 2, n).toarray()
    a0, a1 = r.rayleigh(t)
    free = np.setdiff1d(np.arange(2 * n), [0, 2 * n - 2])
    top = 2 * n - 2
    cp = top_coupling(r, t, u)
    full = {"mass": m, "stiffness": k, "damping": a0 * m + a1 * k + g}
    for name, a in full.items():
        col = a[free, top]
        assert np.flatnonzero(col).tolist() == cp.rows.tolist()
        np.testing.assert_allclose(getattr(cp, name), col[cp.rows], rtol=1e-13, atol=0)


def test_static_offset_under_uniform_tension_is_the_straight_line():
    """T uniform, no current: u = Delta z / L, v = Delta_y z / L exactly (the cubic Hermite
    elements hold the line exactly; (z/L)'' = 0, so bending adds nothing): round-off bound
    1e-10 of the offset; the bending moment vanishes to round-off."""
    dx, dy = 0.4, -0.25
    sim = Simulator(Config().replace(**UNIFORM, **{"top.offset_x": dx, "top.offset_y": dy}))
    z, d = sim.riser.z, sim.displacements
    L = z[-1]
    assert np.abs(d[:, 0] - dx * z / L).max() < 1e-10 * dx
    assert np.abs(d[:, 1] - dy * z / L).max() < 1e-10 * abs(dy)
    assert np.abs(sim.bending_moments).max() < 1e-10 * 29.88 * dx / L
    np.testing.assert_array_equal(sim.top_displacement, [dx, dy])
    # it stays there: the static state is the equilibrium of the dynamic system
    sim.step(500)
    assert np.abs(sim.displacements[:, 0] - dx * z / L).max() < 1e-10 * dx


def test_static_offset_under_varying_tension_follows_the_string_closed_form():
    """T_e(z) = T_0 + w z (submerged weight w): a string has T u' = const, so
    u(z) = Delta ln(T(z)/T_0) / ln(T(L)/T_0). The beam differs by the bending boundary layers
    at the pins of length l = sqrt(EI/T), where the string's curvature u'' = -w u'/T is
    released to the pin's zero moment: the bound is 2 l^2 max|u''| (2x the estimate)."""
    delta = 0.5
    sim = Simulator(Config().replace(**{"top.offset_x": delta, "solver.n_elements": 100}))
    z, t = sim.riser.z, sim.effective_tension
    w = sim.riser.props.submerged_weight
    assert w > 10.0  # the Delta Flume riser: 12 N/m, T from 842 to 1000 N
    np.testing.assert_allclose(np.diff(t), w * np.diff(z), rtol=1e-9)
    string = delta * np.log(t / t[0]) / math.log(t[-1] / t[0])
    slope = delta * w / (t * math.log(t[-1] / t[0]))        # u' = Delta w / (T ln(T_L/T_0))
    curvature = np.abs(w * slope / t).max()
    bound = 2.0 * sim.riser.props.bending_stiffness / t.min() * curvature
    err = np.abs(sim.displacements[:, 0] - string).max()
    assert err < bound, (err, bound)
    assert err < 1.2 * 1.21e-5 * delta / 0.3          # regression: measured 2.0e-5 m here
    assert np.abs(sim.displacements[:, 1]).max() == 0.0


def _closed_form_gain(cfg: Config, omega: float, z: float) -> complex:
    """U(z) / A for top motion A e^{i omega t} of a pinned-pinned beam of uniform tension T,
    EI, mass m (with added mass) and Rayleigh damping a0 m + a1 (K): U = A z / L +
    sum_n b_n sin(n pi z / L) with b_n = mu c_n A / ((1 + i a1 omega)(T k^2 + EI k^4) - mu),
    mu = m (omega^2 - i a0 omega), c_n = 2 (-1)^(n+1) / (n pi) (the sine series of z/L)."""
    r = cfg.riser
    L, T, EI = r.length, r.top_tension, r.bending_stiffness
    a_o = math.pi * r.outer_diameter**2 / 4
    m = r.mass_per_length + cfg.hydro.added_mass_coefficient * cfg.fluid.water_density * a_o
    w1, w10 = (math.sqrt((T * (n * math.pi / L)**2 + EI * (n * math.pi / L)**4) / m)
               for n in (1, 10))
    zeta = r.damping_ratio
    a0, a1 = 2 * zeta * w1 * w10 / (w1 + w10), 2 * zeta / (w1 + w10)
    mu = m * (omega**2 - 1j * a0 * omega)
    u = z / L + 0j
    for n in range(1, 400):
        k = n * math.pi / L
        c = 2 * (-1) ** (n + 1) / (n * math.pi)
        u += mu * c / ((1 + 1j * a1 * omega) * (T * k**2 + EI * k**4) - mu) * math.sin(k * z)
    return u


def _natural(cfg: Config, n: int) -> float:
    r = cfg.riser
    a_o = math.pi * r.outer_diameter**2 / 4
    m = r.mass_per_length + cfg.hydro.added_mass_coefficient * cfg.fluid.water_density * a_o
    k = n * math.pi / r.length
    return math.sqrt((r.top_tension * k**2 + r.bending_stiffness * k**4) / m)


@pytest.mark.parametrize("ratio", [0.6, 1.0, 1.6, 2.0])
def test_harmonic_top_motion_gives_the_modal_base_excitation_transfer_function(ratio):
    """Still water (C_D = 0: linear), uniform tension, damping ratio 0.1: the steady response
    at z = 0.3 L to X = A sin(omega t) has |U| / A of the closed form within 2 % (the spec),
    at omega = ratio omega_1; ratio 1 is the first resonance, 2 near the second (omega_2 =
    2.0004 omega_1). Steady state: 24 s (mode 1 transients decay as exp(-0.1 omega_1 t),
    below 1e-5), then a least-squares fit of sin and cos over whole periods."""
    amp = 0.01
    base = Config().replace(**UNIFORM, **{"hydro.drag_coefficient": 0.0,
                                          "riser.damping_ratio": 0.1, "solver.dt": 0.002})
    w = ratio * _natural(base, 1)
    cfg = base.replace(**{"top.motion_amplitude": amp, "top.motion_period": 2 * math.pi / w})
    sim = Simulator(cfg)
    j = int(round(0.3 * cfg.solver.n_elements))
    z = sim.riser.z[j]
    sim.advance(24.0)
    period = 2 * math.pi / w
    n = int(round(4 * period / sim.dt))
    t, u = np.zeros(n), np.zeros(n)
    for i in range(n):
        sim.step()
        t[i], u[i] = sim.time, sim.displacements[j, 0]
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones(n)])
    (p, q, _), *_ = np.linalg.lstsq(basis, u, rcond=None)
    gain = math.hypot(p, q) / amp
    expected = abs(_closed_form_gain(cfg, w, z))
    rel = abs(gain - expected) / expected
    assert rel < 0.02, (ratio, gain, expected)
    assert rel < 2e-3, (ratio, rel)                   # regression: measured 1e-5 .. 6e-5
    if ratio == 1.0:   # the resonance: far above the quasi-static z / L
        assert gain > 3 * z / cfg.riser.length


def _run(dt: float) -> np.ndarray:
    """2 s of harmonic top motion, a smooth offset ramp from t = 0.5 s and drag in still
    water (nonlinear, relative velocity) with gravity (varying tension); the transverse
    displacements and the moments at the end."""
    cfg = Config().replace(**{"solver.n_elements": 30, "solver.dt": dt,
                              "top.motion_amplitude": 0.05, "top.motion_period": 0.9,
                              "top.motion_direction": 30.0, "top.ramp_time": 0.7})
    sim = Simulator(cfg)
    sim.advance(0.5)
    sim.set_top_offset(0.3, -0.1)
    sim.advance(1.5)
    return np.concatenate([sim.displacements[:, :2].ravel(),
                           sim.bending_moments.ravel() / 30.0])


def test_dt_convergence_stays_second_order():
    """Errors against 2 ms / 16 at dt = 2, 1, 0.5 ms: log2 of successive error ratios within
    2 +/- 0.2 (the generalized-alpha order, kept by evaluating the top's loads at
    t_{n+1-af}); measured 2.05 and 2.08 (at 4 ms the 30-element riser's upper modes are not
    yet resolved: 1.71)."""
    dts = [0.002, 0.001, 0.0005]
    ref = _run(0.002 / 16)
    errs = [np.abs(_run(dt) - ref).max() for dt in dts]
    slopes = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(abs(s - 2.0) < 0.2 for s in slopes), (errs, slopes)


def test_bad_offsets_are_refused_before_the_state_changes():
    cfg = Config().replace(**{"solver.n_elements": 20, "current.speed": 0.3})
    sim, twin = Simulator(cfg), Simulator(cfg)
    limit = 0.1 * sim.config.riser.length
    with pytest.raises(InputError) as exc:
        sim.set_top_offset(float("nan"), 0.0)
    assert reason_of(exc.value) == "non_finite"
    with pytest.raises(OffsetError) as exc:
        sim.set_top_offset(0.8 * limit, 0.8 * limit)
    assert reason_of(exc.value) == "absurd_offset" and "top.max_offset" in str(exc.value)
    with pytest.raises(InputError):
        sim.set_top_offset(0.1, 0.0, ramp_time=-1.0)
    sim.step(10)
    twin.step(10)
    np.testing.assert_array_equal(sim.displacements, twin.displacements)
    sim.set_top_offset(0.0, 0.0)     # the top at rest stays at rest: no hook
    assert sim.hooks == ()
    sim.set_top_offset(limit, 0.0)   # the limit itself is accepted
    assert sim.top_displacement[0] == limit


def test_configured_offsets_beyond_the_limit_name_the_key():
    with pytest.raises(ConfigError, match="top.offset_x"):
        Config().replace(**{"top.offset_x": 1.0, "top.offset_y": 1.0})
    with pytest.raises(ConfigError, match="top.motion_amplitude"):
        Config().replace(**{"top.max_offset": 0.5, "top.motion_amplitude": 0.6})
    assert Config().replace(**{"top.max_offset": 3.0, "top.offset_x": 2.9}).top.offset_x == 2.9


def test_ramped_offset_reaches_its_target_smoothly_and_reset_keeps_it():
    """A ramp ends at the target at rest (the quintic): after it the riser settles on the
    straight line of the new offset (uniform tension); reset puts back that static state."""
    sim = Simulator(Config().replace(**UNIFORM, **{"riser.damping_ratio": 0.3}))
    sim.set_top_offset(0.2, 0.0, ramp_time=2.0)
    sim.advance(1.0)
    assert 0.0 < sim.top_displacement[0] < 0.2
    sim.advance(19.0)
    z = sim.riser.z
    assert sim.top_displacement[0] == 0.2
    assert np.abs(sim.displacements[:, 0] - 0.2 * z / z[-1]).max() < 1e-4
    sim.reset()
    assert np.abs(sim.displacements[:, 0] - 0.2 * z / z[-1]).max() < 1e-10


def test_sim_records_the_vessel_offset_and_replay_and_analyze_use_it(tmp_path, capsys):
    """`riser sim --vessel-offset` with a harmonic top motion at 0.4 f_1: the recording
    carries the vessel_offset input at its simulated time and the top node at X(t), replay
    reproduces the outputs (to 1e-9 of their size) and `riser analyze` gives the transfer
    function from the top motion (its input peak within one bin of the motion's frequency,
    coherent: the response is linear in X) and the top-motion statistics."""
    import json

    from riser_ros.analysis.dataset import load_dataset
    from riser_ros.cli import main
    cfg = Config().replace(**{"fluid.gravity": 0.0, "solver.n_elements": 20})
    f1 = _natural(cfg, 1) / (2 * math.pi)
    argv = ["sim", "--set", "solver.n_elements=20", "--set", "solver.dt=0.002",
            "--set", "fluid.gravity=0.0", "--set", "top.motion_amplitude=0.02",
            "--set", f"top.motion_period={1 / (0.4 * f1)!r}", "--set", "top.ramp_time=0.5",
            "--vessel-offset", "0.3,-0.1@2", "--duration", "20", "--name", "top",
            "--directory", str(tmp_path), "--record", "--quiet", "--json"]
    config = tmp_path / "c.yaml"
    config.write_text("riser_node:\n  ros__parameters: {}\n")
    assert main(argv[:1] + [str(config)] + argv[1:]) == 0
    rec = json.loads(capsys.readouterr().out)["recording"]
    ds = load_dataset(rec, progress=False)
    offset = ds.inputs["vessel_offset"]
    assert offset.values.tolist() == [[0.3, -0.1]]
    assert offset.time[0] == pytest.approx(2.0 - ds.inputs["flow_rate"].time[0], abs=1e-9)
    top = ds.output("displacements").values[:, -1, :2]
    assert np.abs(top[-1] - [0.3 + 0.02 * math.sin(2 * math.pi * 0.4 * f1 * 20.0), -0.1]).max() \
        < 1e-9
    assert main(["replay", rec, "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["inputs_rejected"] == {} and rep["inputs_applied"] >= 4
    for topic in ("displacements", "bending_moments"):
        assert rep["max_relative_difference"][topic] <= 1e-9, topic
    assert main(["analyze", rec, "--out", str(tmp_path / "a"), "--quiet", "--json",
                 "--input", "top_x", "--transient", "8"]) == 0
    out = json.loads(capsys.readouterr().out)
    tf = out["transfer"]
    assert tf["input"] == "top_x" and tf["input_unit"] == "m"
    assert abs(tf["input_peak_hz"] - 0.4 * f1) <= tf["resolution_hz"]
    assert tf["coherence_at_input_peak"] > 0.99
    assert out["inputs"]["vessel_offset_x"]["messages"] == 1
    assert out["inputs"]["top_x"]["max"] == pytest.approx(0.32, abs=1e-3)
    assert (tmp_path / "a" / "time_history.png").exists()
