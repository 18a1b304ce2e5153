"""Bad input: each is refused with an error whose message names the problem, and a simulator
that refused an input is exactly where it was (state, current, flow, tension) and steps on
exactly like a twin that never saw the input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from riser_ros.model import (ConfigError, CurrentError, DivergenceError, InputError, Simulator,
                             TensionError)
from riser_ros.model.config import load_config
from riser_ros.model.solver.input_guard import reason_of


def divergent_flow(sim: Simulator) -> float:
    """A flow rate [m^3/s] beyond divergence, from the closed form: T_e <= T_top everywhere,
    so U = 1.01 sqrt[(T_top + EI pi^2 / L^2) / m_i] exceeds the riser's U_cd (checked in
    test_divergent_flow_is_beyond_the_true_divergence)."""
    r = sim.config.riser
    m_i = sim.config.fluid.contents_density * math.pi * r.inner_diameter**2 / 4
    u = 1.01 * math.sqrt((r.top_tension + r.bending_stiffness * math.pi**2 / r.length**2) / m_i)
    return u * math.pi * r.inner_diameter**2 / 4


def nodal(sim: Simulator, value: float) -> np.ndarray:
    """A nodal current (n_nodes, 2) [m/s] of 0.3 m/s in x with one entry replaced by value."""
    c = np.zeros((sim.riser.n_nodes, 2))
    c[:, 0] = 0.3
    c[5, 1] = value
    return c


#: (label, action on a simulator, exception type, regex the message must match)
BAD_INPUTS = [
    ("NaN vector", lambda s: s.set_current((math.nan, 0.1)), CurrentError, r"not finite"),
    ("inf vector", lambda s: s.set_current((0.2, math.inf)), CurrentError, r"not finite"),
    ("NaN profile", lambda s: s.set_current([[0.0, 0.1, 0.0], [5.0, math.nan, 0.0]]),
     CurrentError, r"profile holds NaN or infinite"),
    ("inf profile", lambda s: s.set_current([[0.0, 0.1, 0.0], [5.0, 0.2, -math.inf]]),
     CurrentError, r"profile holds NaN or infinite"),
    ("profile K x 4", lambda s: s.set_current(np.zeros((3, 4))), CurrentError,
     r"shape \(3, 4\).*\(K, 3\) profile"),
    ("profile 3-D", lambda s: s.set_current(np.zeros((2, 3, 1))), CurrentError,
     r"shape \(2, 3, 1\)"),
    ("profile z not increasing", lambda s: s.set_current([[5.0, 0.1, 0.0], [1.0, 0.2, 0.0]]),
     CurrentError, r"elevations must strictly increase"),
    ("NaN nodal", lambda s: s.set_current(nodal(s, math.nan)), CurrentError,
     r"nodal current holds NaN or infinite"),
    ("too fast", lambda s: s.set_current((25.0, 0.0)), CurrentError, r"speed .* outside"),
    ("NaN speed", lambda s: s.set_current_speed(math.nan, 0.0), InputError,
     r"current speed is not finite"),
    ("NaN direction", lambda s: s.set_current_speed(0.5, math.inf), InputError,
     r"current direction is not finite"),
    ("negative ramp", lambda s: s.set_current((0.5, 0.0), ramp_time=-1.0), InputError,
     r"ramp_time must be >= 0"),
    ("flow at divergence", lambda s: s.set_flow_rate(divergent_flow(s), ramp_time=0.0),
     DivergenceError, r"beyond the divergence speed"),
    ("flow not a number", lambda s: s.set_flow_rate("lots"), InputError,
     r"flow rate must be a number"),
    ("flow NaN", lambda s: s.set_flow_rate(math.nan), InputError, r"flow rate is not finite"),
    ("slack top tension", lambda s: s.set_top_tension(100.0), TensionError,
     r"effective tension .* N at z = 0 m is not positive"),
    ("infinite top tension", lambda s: s.set_top_tension(math.inf), InputError,
     r"top tension is not finite"),
    ("negative C_D", lambda s: s.set_coefficients(drag_coefficient=-1.0), ConfigError,
     r"hydro\.drag_coefficient"),
    ("NaN C_a", lambda s: s.set_coefficients(added_mass_coefficient=math.nan), InputError,
     r"C_a is not finite"),
]


def moving_simulator(cfg) -> Simulator:
    """A 30-element Delta Flume simulator in motion: a stronger current was just applied."""
    sim = Simulator(cfg.replace(**{"solver.n_elements": 30}))
    sim.set_current((0.8, 0.1))
    sim.step(50)
    return sim


@pytest.mark.parametrize("label, action, error, message", BAD_INPUTS,
                         ids=[b[0] for b in BAD_INPUTS])
def test_rejected_input_leaves_the_simulator_as_it_was(delta_flume, label, action, error,
                                                       message) -> None:
    sim, twin = moving_simulator(delta_flume), moving_simulator(delta_flume)
    before = (sim.displacements.copy(), sim.velocities.copy(), sim.current,
              sim.flow_rate, sim.top_tension, sim.time, sim.effective_tension)
    with pytest.raises(error, match=message):
        action(sim)
    after = (sim.displacements, sim.velocities, sim.current, sim.flow_rate, sim.top_tension,
             sim.time, sim.effective_tension)
    for b, a in zip(before, after):
        assert_array_equal(a, b)
    sim.step(200)
    twin.step(200)
    assert_array_equal(sim.displacements, twin.displacements)
    assert_array_equal(sim.velocities, twin.velocities)
    assert_array_equal(sim.bending_moments, twin.bending_moments)


def test_divergent_flow_is_beyond_the_true_divergence(delta_flume) -> None:
    """The 'flow at divergence' input above is beyond the model's own U_cd (the true T_e is
    below the top tension), and 0.99 of the model's U_cd is accepted in still water (under the
    configured 0.5 m/s band current its static state is beyond yield: refused, see
    test_static_admission.py)."""
    sim = Simulator(delta_flume.replace(**{"solver.n_elements": 30, "current.speed": 0.0}))
    a_i = math.pi * delta_flume.riser.inner_diameter**2 / 4
    assert divergent_flow(sim) > sim.riser.critical_flow_speed() * a_i
    sim.set_flow_rate(0.99 * sim.riser.critical_flow_speed() * a_i, ramp_time=0.0)


def test_negative_diameter_names_the_key_and_the_range(delta_flume) -> None:
    with pytest.raises(ConfigError, match=r"riser\.outer_diameter: must be in \(0, 10\] \[m\], "
                                          r"got -0\.028"):
        delta_flume.replace(**{"riser.outer_diameter": -0.028})


@pytest.mark.parametrize("action, reason", [
    (lambda s: s.set_current((math.nan, 0.1)), "non_finite"),
    (lambda s: s.set_current([[0.0, 0.1, 0.0], [5.0, math.nan, 0.0]]), "non_finite"),
    (lambda s: s.set_current(nodal(s, math.inf)), "non_finite"),
    (lambda s: s.set_flow_rate(math.nan), "non_finite"),
    (lambda s: s.set_top_tension(-math.inf), "non_finite"),
    (lambda s: s.set_flow_rate("lots"), "invalid"),
    (lambda s: s.set_current((10.0, 0.01)), "absurd_current"),
    (lambda s: s.set_current([[0.0, 0.1, 0.0], [5.0, 10.0, 0.5]]), "absurd_current"),
    (lambda s: s.set_current(nodal(s, 10.5)), "absurd_current"),
], ids=["vector", "profile", "nodal", "flow", "tension", "flow-text", "vector-fast",
        "profile-fast", "nodal-fast"])
def test_the_core_names_the_rejection_reason(delta_flume, action, reason) -> None:
    """The node counts a rejected input under the reason the core's error carries: one
    finiteness check and one speed limit (10 m/s, just beyond it here) for every input."""
    sim = Simulator(delta_flume.replace(**{"solver.n_elements": 10}))
    with pytest.raises(ValueError) as err:
        action(sim)
    assert reason_of(err.value) == reason


def test_unknown_key_names_the_key(delta_flume) -> None:
    with pytest.raises(ConfigError, match=r"riser\.lenght: unknown configuration key"):
        delta_flume.replace(**{"riser.lenght": 13.0})


def test_slack_riser_is_refused_at_construction(delta_flume) -> None:
    """Top tension 100 N against 158 N of submerged weight: T_e < 0 at the bottom."""
    with pytest.raises(TensionError, match=r"effective tension .* not positive"):
        Simulator(delta_flume.replace(**{"riser.top_tension": 100.0}))


def test_divergent_configured_flow_is_refused_at_construction(delta_flume) -> None:
    sim = Simulator(delta_flume.replace(**{"solver.n_elements": 30}))
    with pytest.raises(DivergenceError, match="divergence"):
        Simulator(delta_flume.replace(**{"solver.n_elements": 30,
                                         "flow.rate": divergent_flow(sim)}))


def test_contents_heavier_than_the_pipe(delta_flume) -> None:
    """mass_per_length including contents below the contents' own mass is refused by name."""
    from riser_ros.model import Riser
    with pytest.raises(ValueError, match=r"riser\.mass_per_length"):
        Riser(delta_flume.replace(**{"riser.mass_per_length": 0.1}))


@pytest.mark.parametrize("speed, refused", [(10.0, False), (10.5, True), (-0.1, True)])
def test_a_scenario_current_has_the_same_speed_limit(speed, refused) -> None:
    """A scripted current beyond the 10 m/s every input is held to is refused when the
    scenario is read, not published and rejected later."""
    from riser_ros.model.runs.schedule import scenario_from_dict
    data = {"current": [{"t": 0.0, "speed": speed}]}
    if not refused:
        assert scenario_from_dict(data).at(0.0)[0] == (speed, 0.0)
        return
    with pytest.raises(CurrentError, match=r"current\[0\] speed .* outside \[0, 10\] m/s") as err:
        scenario_from_dict(data)
    assert reason_of(err.value) == "absurd_current"


def test_an_unknown_key_names_the_nearest_known_key(delta_flume) -> None:
    with pytest.raises(ConfigError, match=r"riser\.lenght: unknown configuration key "
                                          r"\(did you mean riser\.length\?\)"):
        delta_flume.replace(**{"riser.lenght": 13.0})
    with pytest.raises(ConfigError) as err:
        delta_flume.replace(**{"riser.zzzzzz": 13.0})
    assert "did you mean" not in str(err.value)


#: The yield load of the Delta Flume wall [N]: 355 MPa x EA / E (config/riser.yaml's inputs:
#: EA 5.88 MN, E 100 GPa, so 5.88e-5 m^2 of wall): 20874 N.
_RISER = load_config(Path(__file__).resolve().parent.parent / "config" / "riser.yaml").riser
YIELD_LOAD = _RISER.yield_stress * _RISER.axial_stiffness / _RISER.youngs_modulus


@pytest.mark.parametrize("key, value, match", [
    # 1e300 N overflowed the solver before there was a limit
    ("riser.top_tension", 1e8, rf"riser\.top_tension: .* beyond the limit {YIELD_LOAD:.0f} N"),
    ("riser.top_tension", YIELD_LOAD + 1.0, rf"beyond the limit {YIELD_LOAD:.0f} N"),
    ("node.publish_rate", 1e-9, r"node\.publish_rate: must be in \(0\.5, 1000\]"),
    ("node.diagnostics_rate", 1e-9, r"node\.diagnostics_rate: must be in \(0\.05, 100\]"),
])
def test_physical_and_pacing_limits_are_refused_by_name(delta_flume, key, value, match) -> None:
    with pytest.raises(ConfigError, match=match):
        delta_flume.replace(**{key: value})
    # a configured max_top_tension replaces the yield load
    assert delta_flume.replace(**{"riser.max_top_tension": 2000.0,
                                  "riser.top_tension": 2000.0}).riser.top_tension == 2000.0


@pytest.mark.parametrize("top, action", [
    (1000.0, lambda s: s.set_top_tension(1e300)),
    (1000.0, lambda s: s.set_top_tension(YIELD_LOAD + 1.0)),
    (12000.0, lambda s: s.set_tension_variation(9000.0, 10.0)),  # 21000 N > the yield load
], ids=["1e300", "just-beyond", "variation-peak"])
def test_a_top_tension_beyond_the_yield_load_is_rejected_as_absurd(delta_flume, top, action):
    sim = Simulator(delta_flume.replace(**{"solver.n_elements": 10, "riser.top_tension": top}))
    with pytest.raises(ValueError) as err:
        action(sim)
    assert reason_of(err.value) == "absurd_tension"
    assert sim.top_tension == top and sim.config.riser.tension_amplitude == 0.0


def test_a_finite_but_absurd_state_is_named():
    """Beyond the riser's length, or beyond yield on either side of the wall (the Delta Flume
    wall: A_s = 2.5e-5 m^2, I = 2.988e-10 m^4, D_s = 28 mm by default)."""
    from riser_ros.model import Config
    from riser_ros.model.solver.plausibility import implausibility
    from riser_ros.model.structure.effective_tension import LineProperties
    p = LineProperties.from_config(Config())
    n = 5
    zeros2, wall = np.zeros((n, 2)), np.full(n, 1000.0)
    disp = np.zeros((n, 3))
    assert implausibility(p, disp, wall, zeros2) is None
    disp[2, 0] = 13.2
    assert "displacement of 13.2 m, larger than the riser's length 13.12 m" in (
        implausibility(p, disp, wall, zeros2))
    m = np.zeros((n, 2))
    m_yield = (355e6 - 1000.0 / 2.5e-5) * 2.988e-10 / (0.5 * 0.028)   # [N m]
    m[1, 1] = 0.999 * m_yield
    assert implausibility(p, np.zeros((n, 3)), wall, m) is None
    m[1, 1] = 1.001 * m_yield
    assert "beyond the yield stress" in implausibility(p, np.zeros((n, 3)), wall, m)
    assert "beyond the yield stress" in implausibility(p, np.zeros((n, 3)), -wall * 1e4, zeros2)
