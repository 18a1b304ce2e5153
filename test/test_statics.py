"""Static deflection against closed forms and an independent finite-difference model
(docs/physics.md §12).

A uniform load q = 1/2 rho_w C_D D_o c^2 [N/m] comes from a uniform current c [m/s] over the
whole length. For uniform tension T [N] the pinned–pinned solution of EI w'''' - T w'' = q is
w(z) = (q/T) [z (L - z)/2 - (1 - cosh(k (z - L/2)) / cosh(kL/2)) / k^2], k = sqrt(T/EI), so
w(L/2) = (q/T) [L^2/8 - (1 - sech(kL/2))/k^2] and EI w''(L/2) = -(q/k^2) (1 - sech(kL/2)); the
zero-tension limits are 5 q L^4 / (384 EI) and -q L^2 / 8.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from fd_reference import FDLine, FDRiser
from numpy.testing import assert_allclose

from riser_ros.model import Riser
from riser_ros.model.structure.outputs import bending_moments


def uniform_drag(cfg, speed: float) -> float:
    """q = 1/2 rho_w C_D D_o c^2 [N/m] for a current speed [m/s]."""
    return (0.5 * cfg.fluid.water_density * cfg.hydro.drag_coefficient
            * cfg.riser.outer_diameter * speed**2)


def whole_length_current(riser: Riser, speed: float, direction_deg: float = 0.0) -> np.ndarray:
    """Nodal current (n_nodes, 2) [m/s] of one speed and direction everywhere."""
    th = math.radians(direction_deg)
    return np.tile([speed * math.cos(th), speed * math.sin(th)], (riser.n_nodes, 1))


@pytest.mark.parametrize("top_tension, speed", [(405.0, 0.5), (1000.0, 0.5), (1610.0, 1.0),
                                                (50.0, 0.3)])
def test_uniform_load_with_tension(weightless, top_tension: float, speed: float) -> None:
    """Midspan deflection within 0.1 % and midspan bending moment within 0.5 % of the closed
    form (100 elements, uniform tension). The 50 N case has kL = 17, where the bending term
    (1 - sech(kL/2))/k^2 is 5 % of L^2/8. Measured: deflection 6e-11, moment 1e-6 at most
    (Hermite nodal values are nearly exact for this load)."""
    cfg = weightless.replace(**{"riser.top_tension": top_tension})
    riser = Riser(cfg)
    st = riser.static_state(current=whole_length_current(riser, speed))
    q, t, ei, length = uniform_drag(cfg, speed), top_tension, cfg.riser.bending_stiffness, \
        cfg.riser.length
    k = math.sqrt(t / ei)
    sech = 1.0 / math.cosh(k * length / 2)
    mid = riser.n_nodes // 2
    assert_allclose(riser.z[mid], length / 2, rtol=1e-12)
    u_mid = q / t * (length**2 / 8 - (1 - sech) / k**2)
    m_mid = -q / k**2 * (1 - sech)
    assert_allclose(st.displacement[mid, 0], u_mid, rtol=1e-3)     # spec: 0.1 %
    assert_allclose(st.displacement[mid, 0], u_mid, rtol=1e-8)     # regression: measured 5.7e-11
    assert_allclose(st.bending_moment[mid, 0], m_mid, rtol=5e-3)   # spec: 0.5 %
    assert_allclose(st.bending_moment[mid, 0], m_mid, rtol=1e-4)   # regression: measured 9.9e-7
    assert_allclose(st.displacement[:, 1], 0.0, atol=1e-15)


@pytest.mark.parametrize("speed", [0.3, 1.0])
def test_zero_tension_beam_limit(delta_flume, speed: float) -> None:
    """K_b + K_g(0) with the consistent load: midspan 5 q L^4 / (384 EI) within 0.1 % and
    moment -q L^2 / 8 within 0.1 % (a Simulator refuses zero tension, so the assembled
    matrices are used directly). Measured: 2e-11 and 6.7e-5 (= (2/3)(h/L)^2, the q h^2/12
    offset of element-end moments that nodal averaging does not remove)."""
    riser = Riser(delta_flume)
    q = uniform_drag(delta_flume, speed)
    k = (riser.bending + riser.geometric(np.zeros(riser.n_nodes))).tocsc()
    u = spla.splu(k).solve(riser.load @ np.full(riser.n_nodes, q))
    mid = riser.n_nodes // 2
    ei, length = delta_flume.riser.bending_stiffness, delta_flume.riser.length
    # u_i sits at index 2 i - 1 of the free DOFs (riser.py's layout)
    assert_allclose(u[2 * mid - 1], 5 * q * length**4 / (384 * ei), rtol=1e-3)  # spec: 0.1 %
    # regression: measured 1.9e-11
    assert_allclose(u[2 * mid - 1], 5 * q * length**4 / (384 * ei), rtol=2e-9)
    moment = bending_moments(riser, u[:, None])[:, 0]
    assert_allclose(moment[mid], -q * length**2 / 8, rtol=1e-3)
    assert_allclose(moment[[0, -1]], 0.0, atol=0.0)


# -- the stepped current of config/riser.yaml against finite differences ----------------------
def fd_line(cfg, m_t: float, w_s: float) -> FDLine:
    """The FD model of a contents-inclusive config: T(z) = T_top - w_s (L - z) [N]."""
    length, t_top = cfg.riser.length, cfg.riser.top_tension
    k = 0.5 * cfg.fluid.water_density * cfg.hydro.drag_coefficient * cfg.riser.outer_diameter
    return FDLine(length=length, bending_stiffness=cfg.riser.bending_stiffness, mass=m_t,
                  tension=lambda z: t_top - w_s * (length - np.asarray(z)), drag_factor=k)


def stepped_current(cfg, z: np.ndarray) -> np.ndarray:
    """The config's band: current.speed [m/s] for z_min <= z <= z_max [m] (inclusive), still
    water above; (len(z),) in-line component."""
    c = cfg.current
    return np.where((z >= c.z_min - 1e-9) & (z <= c.z_max + 1e-9), c.speed, 0.0)


def sharp_step_current(cfg, z: np.ndarray) -> np.ndarray:
    """The config's band as a finite-difference grid carries a sharp step: current.speed
    [m/s] inside, still water outside, and at a grid node on an edge the speed whose drag is
    the mean of the two sides (speed / sqrt 2), the second-order collocation of a jump."""
    c = cfg.current
    u = stepped_current(cfg, z)
    on_edge = np.isclose(z, c.z_max, atol=1e-9) | (np.isclose(z, c.z_min, atol=1e-9)
                                                   & (c.z_min > 0))
    u[on_edge] = c.speed / math.sqrt(2.0)
    return u


def test_stepped_current_against_finite_differences(delta_flume, transverse_mass,
                                                    submerged_weight) -> None:
    """Lower 45 % in a 0.5 m/s current, 100 elements (the drag integrated over each element
    with the band as given): midspan and maximum deflection within 0.5 % of an FD grid of
    1600 intervals carrying the sharp step (:func:`sharp_step_current`; its own
    discretisation, O(h^2)). Measured: 4.4e-9 midspan, 5.5e-5 maximum (the FE maximum is
    the largest of its nodes, 0.13 m apart)."""
    riser = Riser(delta_flume)
    u_fe = riser.static_state().displacement[:, 0]
    fd = FDRiser(fd_line(delta_flume, transverse_mass(delta_flume),
                         submerged_weight(delta_flume)), 16 * riser.n_elements)
    u_fd = fd.static(sharp_step_current(delta_flume, fd.z))
    mid, top = abs(u_fe[riser.n_nodes // 2] / u_fd[fd.n // 2] - 1), abs(u_fe.max() / u_fd.max() - 1)
    print(f"\n  FE - FD: midspan {mid:.1e}, maximum {top:.1e}")
    assert mid < 5e-3 and top < 5e-3     # spec: 0.5 %
    assert mid < 1e-6 and top < 1e-3     # regression: 200x and 18x the measured


def test_fine_mesh_converges_to_sharp_step(delta_flume, transverse_mass, submerged_weight) -> None:
    """At 800 elements the FE (the band integrated as given) agrees with an FD grid of 1600
    intervals carrying nodal drag, which smears the step over one FD interval, within 0.5 %."""
    cfg = delta_flume.replace(**{"solver.n_elements": 800})
    riser = Riser(cfg)
    u_fe = riser.static_state().displacement[:, 0]
    fd = FDRiser(fd_line(cfg, transverse_mass(cfg), submerged_weight(cfg)), 1600)
    u_fd = fd.static(stepped_current(cfg, fd.z))
    assert_allclose(u_fe[riser.n_nodes // 2], u_fd[fd.n // 2], rtol=5e-3)
    assert_allclose(u_fe.max(), u_fd.max(), rtol=5e-3)
