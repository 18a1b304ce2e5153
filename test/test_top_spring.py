"""The top tensioner spring (``riser.top_spring``; riser_ros.model.structure.statics,
.tension_variation; docs/physics.md "Tension that varies").

Closed form: a weightless riser (g = 0, so T_e = T all along) in a current over its whole
length carries the uniform drag q = 1/2 rho C_D D U^2 [N/m]. Its static deflection is that of
a tensioned pinned-pinned beam, kappa = sqrt(T / EI):

    w(z) = (q / 2T) z (L - z) + (q / (T kappa^2)) [cosh(kappa (z - L/2)) / cosh(kappa L/2) - 1],

so dL(T) = 1/2 int_0^L w'^2 dz (by quadrature of the closed-form slope, independent of the
elements), and the top tension is the root of T = T_0 + k_s dL(T), k_s = (1/k + L/EA)^-1.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from riser_ros.model import Simulator, load_config
from riser_ros.model.structure.statics import geometric_shortening, series_stiffness

CONFIG = Path(__file__).resolve().parent.parent / "config" / "riser.yaml"


def weightless(*extra: str):
    return load_config(CONFIG, ["fluid.gravity=0.0", "viv.enabled=false", "current.z_max=-1.0",
                                "solver.n_elements=200", *extra])


def shortening(q: float, tension: float, length: float, ei: float) -> float:
    """dL [m] of the closed-form deflection under q [N/m] at tension T [N]."""
    kap = math.sqrt(tension / ei)

    def slope(z: float) -> float:
        return (q / (2 * tension) * (length - 2 * z)
                + q / (tension * kap) * math.sinh(kap * (z - length / 2))
                / math.cosh(kap * length / 2))
    return 0.5 * quad(lambda z: slope(z) ** 2, 0.0, length, epsabs=0, epsrel=1e-13,
                      limit=200)[0]


@pytest.mark.parametrize("speed, spring", [(0.5, 11400.0), (0.9, 11400.0), (0.9, 38100.0)])
def test_the_static_bow_raises_the_tension_by_the_spring_closed_form(speed, spring):
    cfg = weightless(f"current.speed={speed}", f"riser.top_spring={spring}")
    r = cfg.riser
    q = 0.5 * cfg.fluid.water_density * cfg.hydro.drag_coefficient * r.outer_diameter * speed**2
    k_s = 1.0 / (1.0 / spring + r.length / r.axial_stiffness)
    t0 = r.top_tension
    exact = brentq(lambda t: t - t0 - k_s * shortening(q, t, r.length, r.bending_stiffness),
                   t0, 10 * t0, xtol=1e-12 * t0)
    sim = Simulator(cfg)
    st = sim.static_state()
    # spec: dT = k_s dL to 1e-6 of dT, against the closed form (the elements' dL converges
    # at h^4; measured <= 2e-9); regression 1e-8
    for tol in (1e-6, 1e-8):
        assert st.top_tension - t0 == pytest.approx(exact - t0, rel=tol)
    # and the model's own fixed point: dT = k_s dL(u) of its displacement field to 1e-9
    assert series_stiffness(sim.riser) == pytest.approx(k_s, rel=1e-15)
    assert st.top_tension - t0 == pytest.approx(
        k_s * geometric_shortening(sim.riser, st.transverse), rel=1e-9)
    # the simulator starts there: matrices built at it, tension output equal
    assert sim.built_top_tension == pytest.approx(st.top_tension, rel=1e-14)
    np.testing.assert_allclose(sim.effective_tension, st.top_tension, rtol=1e-12)


def test_no_spring_keeps_the_tension_constant():
    cfg = weightless("current.speed=0.9", "riser.top_spring=0.0")
    sim = Simulator(cfg)
    assert sim.static_state().top_tension == cfg.riser.top_tension
    assert not any(type(h).__name__ == "TensionVariation" for h in sim.hooks)
    sim.advance(1.0)
    np.testing.assert_array_equal(sim.effective_tension, cfg.riser.top_tension)


@pytest.mark.parametrize("kernel", ["compiled", "numpy"])
def test_the_static_state_is_kept_and_a_current_step_settles_on_the_new_one(kernel):
    """From the static state at 0.5 m/s the riser stays (the spring's dynamic share is that of
    the statics); after a step to 0.8 m/s it settles on the new static state, tension and
    shape (within 1e-4 after 30 s: the in-line motion is drag-damped in a few seconds)."""
    cfg = load_config(CONFIG, ["viv.enabled=false", "current.speed=0.5",
                               f"solver.kernel={kernel}", "solver.dt=0.001"])
    sim = Simulator(cfg)
    d0, t0 = sim.displacements, sim.present_top_tension
    sim.advance(2.0)
    np.testing.assert_allclose(sim.displacements, d0, atol=1e-9 * np.abs(d0).max())
    assert sim.present_top_tension == pytest.approx(t0, rel=1e-10)
    sim.set_current_speed(0.8)
    target = sim.static_state()
    assert target.top_tension > t0 + 1.0
    sim.advance(30.0)
    d = sim.displacements
    np.testing.assert_allclose(d[:, :2], target.displacement[:, :2],
                               atol=1e-4 * np.abs(target.displacement).max())
    assert sim.present_top_tension == pytest.approx(target.top_tension, rel=1e-4)


def test_with_the_axial_feedback_the_bar_carries_the_spring():
    """With riser.axial_tension_feedback the spring acts on the bar's top, k (dL - dw_top):
    the same static tension (to 1e-6) holds dynamically from the static start."""
    cfg = load_config(CONFIG, ["viv.enabled=false", "current.speed=0.8",
                               "riser.axial_tension_feedback=true"])
    sim = Simulator(cfg)
    t_static = sim.static_state().top_tension
    sim.advance(2.0)
    assert sim.effective_tension[-1] == pytest.approx(t_static, rel=1e-6)


@pytest.mark.parametrize("kernel", ["compiled", "numpy"])
def test_a_vessel_offset_step_that_blows_up_is_a_non_finite_state_and_a_reset_recovers(kernel):
    """A 0.3 m step of the top pin with top.ramp_time 0 (an infinite top velocity) drives the
    Delta Flume riser with its spring non-finite within a few steps; the spring's top tension
    then is NaN. That must surface as NonFiniteStateError (which the node answers with one
    reset), not as a refused input raised from every later step (the node then stepped
    nothing, forever). The reset lands on the static state under the new offset: the top pin
    at exactly 0.3 m, and the run goes on finite."""
    from riser_ros.model.solver.simulator import NonFiniteStateError
    sim = Simulator(load_config(CONFIG, ["current.speed=0.3", f"solver.kernel={kernel}"]))
    sim.set_top_offset(0.3, 0.0)
    with pytest.raises(NonFiniteStateError):
        sim.advance(3.0)
    sim.reset()
    sim.advance(2.0)
    d = sim.displacements
    assert np.all(np.isfinite(d))
    assert d[-1, 0] == pytest.approx(0.3, abs=1e-12)


def test_the_spring_fixed_point_ends_at_the_rounding_floor():
    """The NDP riser (config/ndp_riser.yaml, 3.5 kN/m spring) at 1.9 m/s with the generic
    set's C_D: the secant bracket of T = T_0 + k_s dL(T) closed to a few ulps while the residual,
    at the rounding floor of the shortening, stayed above 1e-12 T_0, and the static solve
    raised 'did not converge' (one case of the NDP validation sweep failed on it). It returns
    the root: T - T_0 - k_s dL within 1e-9 T_0 (the bracket's width is ulps; the floor of the
    shortening's rounding is about 1e-12 T_0)."""
    cfg = load_config(CONFIG.parent / "ndp_riser.yaml",
                      ["viv.enabled=true", "viv.coefficients=generic", "current.speed=1.9"])
    riser = Simulator(cfg).riser
    st = riser.static_state()
    t0 = cfg.riser.top_tension
    k = series_stiffness(riser)
    dl = geometric_shortening(riser, st.transverse)
    assert st.top_tension - t0 - k * dl == pytest.approx(0.0, abs=1e-9 * t0)
    assert st.top_tension > t0
