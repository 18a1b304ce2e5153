"""Issue 20, defect 2: an input whose static state is implausible is refused as an input.

A band current of 5 m/s on the Delta Flume riser leaves a static fibre stress of 443 MPa
against its 355 MPa yield, a flow of 0.999 U_cd a static deflection beyond the riser's length:
the node reset into that same static state 40-50 times a second, with no outputs. The core now
refuses such inputs (reason ``implausible_static_state``) before they touch the state, and the
admitted current is derived from the riser (the largest band current whose static state stays
below yield), checked here against an independent finite-difference model. ``riser static``
and ``riser sim`` refuse such a configuration with one line and exit 2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fd_reference import FDRiser
from numpy.testing import assert_array_equal
from test_statics import fd_line, stepped_current

from riser_ros.cli import main
from riser_ros.model import Simulator
from riser_ros.model.solver.input_guard import reason_of
from riser_ros.model.solver.plausibility import implausibility

N_EL = 100
#: The rejection reason (riser_ros.model.solver.static_admission.REASON).
REASON = "implausible_static_state"


@pytest.fixture(scope="module")
def sim(delta_flume) -> Simulator:
    return Simulator(delta_flume.replace(**{"solver.n_elements": N_EL,
                                            "solver.kernel": "numpy"}))


def test_the_band_current_limit_is_where_an_independent_fd_model_reaches_yield(
        delta_flume, sim, transverse_mass, submerged_weight):
    """The static moment grows as c^2 (drag k |c| c on a linear structure at rest); the FD
    model (test/fd_reference.py, 1600 intervals) gives M = EI u'' at 1 m/s over the band, and
    with the wall tension's share |T_w| / A of the stress the speed at which the fibre stress
    |T_w| / A + |M| D_s / (2 I) reaches yield. Spec: 1 % (the FE nodal moments of 100 cubic
    elements against FD second differences); regression bound 1e-4 (measured 1.4e-6)."""
    cfg = delta_flume.replace(**{"current.speed": 1.0})
    fd = FDRiser(fd_line(cfg, transverse_mass(cfg), submerged_weight(cfg)), 16 * N_EL)
    u = fd.static(stepped_current(cfg, fd.z))
    moment = np.zeros_like(u)
    moment[1:-1] = cfg.riser.bending_stiffness * (u[2:] - 2 * u[1:-1] + u[:-2]) / fd.h**2
    p = sim.riser.props
    axial = np.abs(np.interp(fd.z, sim.riser.z, sim.wall_tension)) / p.wall_area
    bending = np.abs(moment) * 0.5 * p.structural_diameter / p.second_moment
    ok = bending > 0
    c_fd = math.sqrt(np.min((p.yield_stress - axial[ok]) / bending[ok]))
    c_lim = sim.band_current_limit()
    print(f"\n  admitted band current {c_lim:.5f} m/s, FD {c_fd:.5f} m/s "
          f"({abs(c_lim / c_fd - 1):.1e})")
    assert 1.0 < c_lim < 10.0                      # a real limit, below the absurd 10 m/s
    assert c_lim == pytest.approx(c_fd, rel=1e-2)   # spec
    assert c_lim == pytest.approx(c_fd, rel=1e-4)   # regression


@pytest.mark.parametrize("factor, plausible", [(0.999, True), (1.001, False)])
def test_the_limit_is_the_edge_of_plausibility(sim, factor, plausible):
    """Just below the derived limit the static state is plausible and the input accepted;
    just above, the plausibility check of model/solver/plausibility.py fails and it is refused."""
    c = factor * sim.band_current_limit()
    fresh = Simulator(sim.config)
    if plausible:
        fresh.set_current_speed(c)
        st = fresh.static_state()
        assert implausibility(fresh.riser.props, st.displacement, st.wall_tension,
                              st.bending_moment) is None
    else:
        with pytest.raises(ValueError) as err:
            fresh.set_current_speed(c)
        assert reason_of(err.value) == REASON
        assert "beyond the yield stress" in str(err.value)


def _flow(sim, fraction):
    """fraction x U_cd as a flow rate [m^3/s] (U_cd with the present tension)."""
    return fraction * sim.riser.critical_flow_speed() * sim.riser.props.inner_area


#: (label, setup applied to both simulators, the refused action, text of the cause)
IMPLAUSIBLE = [
    ("band current 5 m/s", None, lambda s: s.set_current_speed(5.0), "yield"),
    ("band current 9.9 m/s", None, lambda s: s.set_current((9.9, 0.0)), "riser's length"),
    ("profile peaking at 6 m/s", None,
     lambda s: s.set_current([[0.0, 6.0, 0.0], [13.12, 0.0, 0.0]]), "yield"),
    ("flow 0.999 U_cd", None, lambda s: s.set_flow_rate(_flow(s, 0.999), ramp_time=0.0),
     "larger than the riser's length"),
    ("flow 0.99 U_cd under 0.5 m/s", None,
     lambda s: s.set_flow_rate(_flow(s, 0.99), ramp_time=0.0), "yield"),
    ("C_D 10 under 3 m/s", lambda s: s.set_current_speed(3.0),
     lambda s: s.set_coefficients(drag_coefficient=10.0), "riser's length"),
]


@pytest.mark.parametrize("label, setup, action, why", IMPLAUSIBLE,
                         ids=[c[0] for c in IMPLAUSIBLE])
def test_an_input_with_an_implausible_static_state_is_refused_and_changes_nothing(
        delta_flume, label, setup, action, why):
    """Refused with the reason and the real cause; the simulator is where it was and steps on
    exactly as a twin that never saw the input."""
    cfg = delta_flume.replace(**{"solver.n_elements": 30})
    sim, twin = Simulator(cfg), Simulator(cfg)
    for s in (sim, twin):
        if setup is not None:
            setup(s)
        s.step(50)
    before = (sim.displacements.copy(), sim.current, sim.flow_rate, sim.config.hydro)
    with pytest.raises(ValueError) as err:
        action(sim)
    assert reason_of(err.value) == REASON, err.value
    assert why in str(err.value) and "implausible" in str(err.value)
    assert_array_equal(sim.displacements, before[0])
    assert_array_equal(sim.current, before[1])
    assert sim.flow_rate == before[2] and sim.config.hydro == before[3]
    sim.step(100)
    twin.step(100)
    assert_array_equal(sim.displacements, twin.displacements)


@pytest.mark.parametrize("command", ["static", "sim"])
@pytest.mark.parametrize("override", ["current.speed=5.0", "flow.rate=0.0124"])
def test_riser_static_and_sim_refuse_an_implausible_configuration(delta_flume, capsys, command,
                                                                  override):
    """`riser static` printed a 19.7 m deflection and `riser sim` ran: both now exit 2 with one
    line naming the cause (0.0124 m^3/s is 0.999 U_cd of the Delta Flume riser)."""
    from conftest import PLAIN
    from test_node_harness import CONFIG
    extra = ["--duration", "1", "--no-record", "--quiet"] if command == "sim" else []
    plain = [a for kv in PLAIN for a in ("--set", kv)]   # the riser without its top spring
    rc = main([command, str(CONFIG), "--set", override, "--set", "solver.n_elements=30", *plain,
               *extra])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and "implausible" in err, err


@pytest.mark.parametrize("inputs", [
    {"current": (0.8, 0.3)},
    {"current": [[0.0, 0.2, 0.0], [6.0, 1.5, -0.4], [13.12, 0.0, 0.0]]},
    {"current": (1.0, 0.0), "top_tension": 1500.0, "flow_rate": 0.004},
])
def test_the_admission_solves_the_static_state_of_model_statics(sim, inputs):
    """The admission keeps its factorisations (model/solver/static_admission.py); its static state
    is model/structure/statics.py's solve_static for the same inputs (to round-off: 1e-11 of the
    largest value), so the two cannot drift apart unnoticed."""
    from riser_ros.model.loads.current_field import CurrentField
    from riser_ros.model.structure.statics import solve_static
    c = sim.config.current
    field = CurrentField.from_input(sim.riser.z, inputs["current"], c.z_min, c.z_max)
    top = inputs.get("top_tension", sim.top_tension)
    u = sim.riser.props.flow_speed(inputs.get("flow_rate", 0.0))
    disp, wall, moments = sim._admission.state(sim.riser, field, top, u, sim.drag_factor)
    ref = solve_static(sim.riser, field, top, u, sim.drag_factor)
    for mine, theirs in ((disp, ref.displacement), (wall, ref.wall_tension),
                         (moments, ref.bending_moment)):
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-11 * np.abs(theirs).max())
