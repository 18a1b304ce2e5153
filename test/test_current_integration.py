"""Current loads integrated over the elements with the current as given (docs/physics.md §6).

The Delta Flume riser (config/riser.yaml: 0.5 m/s on z <= z_max, C_D 1.2, 1000 N). The
reference of a mesh study is the Richardson extrapolation (order 2) of the two finest meshes;
the maximum of a static deflection is that of the finite-element solution, the Hermite cubic
of each element (written out here), not the largest nodal value. A current given as nodal
values (linear between nodes, the way the loads were computed before) is the control: it
smears a band edge over an element and converges at first order only, so these tests can fail.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import PLAIN
from numpy.testing import assert_allclose
from scipy.integrate import quad

from riser_ros.model import Riser, Simulator, load_config, solve_static
from riser_ros.model.config_fields import ConfigError
from riser_ros.model.loads.current_field import CurrentField, CurrentQuadrature

CONFIG = Path(__file__).resolve().parent.parent / "config" / "riser.yaml"
L = 13.12
MESHES = (50, 100, 200, 400, 800)
#: band edges: on a node of every mesh (0.4 L = node 20 of 50), and inside an element of each
EDGES = {"edge on a node": 0.4 * L, "edge inside an element": 0.4537 * L}
#: relative round-off floor of a static solution: the sparse solve's round-off, measured as the
#: scatter of the converged maxima over 50..1600 elements, 3e-9
ROUND_OFF = 1e-8


def config(n_el: int, z_max: float, *extra: str):
    return load_config(CONFIG, [*PLAIN, f"solver.n_elements={n_el}", f"current.z_max={z_max}",
                                "viv.enabled=false", *extra])


def cubic_maximum(riser: Riser, transverse: np.ndarray) -> float:
    """The largest value [m] of the Hermite cubic interpolant of one plane's free DOFs (n_t,)
    [m, rad], searched on 4001 points of each element next to the largest nodal value."""
    n = riser.n_nodes
    full = np.zeros(2 * n)
    full[np.setdiff1d(np.arange(2 * n), [0, 2 * n - 2])] = transverse
    u, th, h = full[0::2], full[1::2], riser.h
    x = np.linspace(0.0, 1.0, 4001)
    e0 = int(np.argmax(u))
    best = -np.inf
    for e in range(max(e0 - 1, 0), min(e0, n - 2) + 1):
        val = ((1 - 3 * x**2 + 2 * x**3) * u[e] + h[e] * (x - 2 * x**2 + x**3) * th[e]
               + (3 * x**2 - 2 * x**3) * u[e + 1] + h[e] * (x**3 - x**2) * th[e + 1])
        best = max(best, float(val.max()))
    return best


def relative_errors(values: np.ndarray) -> np.ndarray:
    """|v - ref| / |ref| with ref the Richardson extrapolation (order 2) of the last two."""
    ref = values[-1] + (values[-1] - values[-2]) / 3.0
    return np.abs(values - ref) / abs(ref)


def slope(errors: np.ndarray, meshes=MESHES) -> float:
    """Least-squares log-log slope of errors against the element size [-]."""
    return float(-np.polyfit(np.log(meshes), np.log(errors), 1)[0])


def static_maxima(z_max: float, nodal: bool = False) -> np.ndarray:
    out = []
    for n in MESHES:
        riser = Riser(config(n, z_max))
        current = riser.config.current
        field = CurrentField.band(L, current.speed, 0.0, current.z_min, current.z_max)
        if nodal:   # the band sampled at the nodes, linear between them: the old loads
            field = CurrentField.nodal(riser.z, field.values(riser.z))
        out.append(cubic_maximum(riser, solve_static(riser, field).transverse[:, 0]))
    return np.array(out)


@pytest.mark.parametrize("where", sorted(EDGES))
def test_static_maximum_converges_at_second_order_or_better(where):
    """Static maximum in-line deflection, 50..800 elements: every halving of h divides the
    error by at least 2^1.9 (or it is at round-off, ROUND_OFF); at 100 elements within 0.05 %
    of the converged value. Measured: 4.4e-8 at 50 and 7e-10 at 100 elements on a node, 3e-9
    and 4e-10 inside an element, then round-off. The nodal control is about 1 % off at 100
    elements with a slope of 1.1 to 1.2."""
    e = relative_errors(static_maxima(EDGES[where]))
    print(f"\n  {where}: relative errors {np.array2string(e, precision=2)}")
    for coarse, fine in zip(e[:-1], e[1:]):
        assert fine <= max(coarse / 2**1.9, ROUND_OFF)
    assert e[1] < 5e-4                      # spec: 0.05 % at 100 elements
    assert e[1] < ROUND_OFF                 # regression: measured <= 3e-9
    control = relative_errors(static_maxima(EDGES[where], nodal=True))
    print(f"  nodal control: {np.array2string(control, precision=2)}, slope "
          f"{slope(control[:-2], MESHES[:-2]):.2f}")
    assert control[1] > 5e-4 and slope(control[:-2], MESHES[:-2]) < 1.5


def sudden_band_response(z_max: float, n_el: int, ramp: float, nodal: bool = False) -> float:
    """In-line displacement [m] at z = 0.3 L (a node of every mesh) 0.5 s after a band
    current of 0.5 m/s is applied to the riser at rest (at once, or ramped over ``ramp`` [s],
    which adds the inertia of the accelerating current)."""
    sim = Simulator(config(n_el, z_max, "current.speed=0.0"), start="rest")
    field = CurrentField.band(L, 0.5, 0.0, 0.0, z_max)
    if nodal:
        field = CurrentField.nodal(sim.riser.z, field.values(sim.riser.z))
    sim.set_current(field, ramp_time=ramp)
    sim.advance(0.5)
    return float(sim.displacements[int(round(0.3 * n_el)), 0])


@pytest.mark.parametrize("ramp", [0.0, 0.3], ids=["sudden", "ramped 0.3 s"])
@pytest.mark.parametrize("where", sorted(EDGES))
def test_response_to_a_band_current_converges_at_second_order(where, ramp):
    """Displacement at 0.3 L, t = 0.5 s (dt 1 ms) after a band current is switched on (or
    ramped, with its inertia) from rest: log-log slope >= 1.9 over 50..400 elements against
    the Richardson value of 400/800, within 0.05 % at 100 elements. Measured: slopes 3.5 to
    5.5, errors at 100 elements 1e-7 to 3e-7. The nodal control converges at first order."""
    z_max = EDGES[where]
    e = relative_errors(np.array([sudden_band_response(z_max, n, ramp) for n in MESHES]))
    s = slope(e[:-1], MESHES[:-1])
    print(f"\n  {where}, ramp {ramp} s: errors {np.array2string(e, precision=2)}, "
          f"slope {s:.2f}")
    assert s >= 1.9
    assert e[1] < 5e-4                      # spec
    assert e[1] < 3e-5                      # regression: 100 x the measured 3e-7
    control = relative_errors(np.array([sudden_band_response(z_max, n, ramp, nodal=True)
                                        for n in MESHES[:4]]))
    assert control[1] > 100 * e[1] and slope(control[:-1], MESHES[:3]) < 1.5


def test_bins_equal_a_band_per_bin():
    """A profile read as bins (z 1, 3, 5, 7 m: edges at 2, 4, 6 m, inside elements) is the
    sum of one band per bin: the static problem is linear in the load k |c| c and the bins
    do not overlap, so the static states of the four bands, each from the configuration keys
    current.speed, direction, z_min, z_max, add up to that of the profile, both planes, to
    round-off (1e-12 of the largest DOF; measured 2e-13)."""
    table = np.array([[1.0, 0.3, 0.0], [3.0, 0.4, 0.3], [5.0, 0.0, 0.2], [7.0, -0.4, 0.1]])
    cuts = [0.0, 2.0, 4.0, 6.0, L]
    bins = config(100, -1.0, "current.profile_interpolation=bins",
                  "current.profile=[" + ", ".join(repr(float(v)) for v in table.ravel()) + "]")
    profile = Riser(bins).static_state().transverse
    total = np.zeros_like(profile)
    for k, (_, cx, cy) in enumerate(table):
        band = config(100, cuts[k + 1], f"current.z_min={cuts[k]}",
                      f"current.speed={float(np.hypot(cx, cy))!r}",
                      f"current.direction={float(np.degrees(np.arctan2(cy, cx)))!r}")
        total += Riser(band).static_state().transverse
    err = np.abs(profile - total).max() / np.abs(profile).max()
    print(f"\n  bins against the sum of bands: {err:.1e}")
    assert err < 1e-12
    linear = Riser(bins.replace(**{"current.profile_interpolation": "linear"}))
    assert np.abs(linear.static_state().transverse - profile).max() > 0.01 * np.abs(
        profile).max()                       # the key changes what is read


def test_quadrature_integrates_a_turning_profile():
    """DOF loads int N_i k |c| c dz of a linear profile whose direction turns (0.1 -> (0.6,
    0.3) -> (0, 0.5) m/s at 0, 5, 13.12 m; |c| c is not a polynomial), 50 elements, against
    scipy's adaptive quad per element piece, both planes: within 1e-6 of the largest load
    (3 Gauss points per piece; measured 1.2e-8)."""
    riser = Riser(config(50, -1.0))
    table = np.array([[0.0, 0.1, 0.0], [5.0, 0.6, 0.3], [L, 0.0, 0.5]])
    field = CurrentField.profile(L, table)
    q = CurrentQuadrature(riser.z, field.breaks)
    k = 7.0
    c = field.values(q.z)
    got = q.load @ (k * np.hypot(c[:, 0], c[:, 1])[:, None] * c)       # (n_t, 2) [N]

    def current(z):
        return np.array([np.interp(z, table[:, 0], table[:, j]) for j in (1, 2)])
    n = riser.n_nodes
    free = np.full(2 * n, -1)
    free[np.setdiff1d(np.arange(2 * n), [0, 2 * n - 2])] = np.arange(2 * n - 2)
    want = np.zeros_like(got)
    for e, (za, zb) in enumerate(zip(riser.z[:-1], riser.z[1:])):
        h = zb - za
        shapes = (lambda x: 1 - 3 * x**2 + 2 * x**3, lambda x: h * (x - 2 * x**2 + x**3),
                  lambda x: 3 * x**2 - 2 * x**3, lambda x: h * (x**3 - x**2))
        for i, shape in enumerate(shapes):
            row = free[2 * e + i]
            if row < 0:
                continue
            for plane in (0, 1):
                def integrand(z):
                    cz = current(z)
                    return shape((z - za) / h) * k * np.hypot(*cz) * cz[plane]
                pts = [5.0] if za < 5.0 < zb else None
                want[row, plane] += quad(integrand, za, zb, points=pts, epsabs=1e-14)[0]
    err = np.abs(got - want).max() / np.abs(want).max()
    print(f"\n  quadrature against quad: {err:.1e}")
    assert err < 1e-6


def test_profile_interpolation_key():
    """current.profile_interpolation admits linear and bins; anything else is an error that
    names the key."""
    assert load_config(CONFIG).current.profile_interpolation == "linear"
    with pytest.raises(ConfigError, match="current.profile_interpolation"):
        load_config(CONFIG, ["current.profile_interpolation=nearest"])


def test_simulator_keeps_the_static_state_of_a_mid_element_band():
    """Started at the static state of a band whose edge is inside an element, the step holds
    it: the element-integrated drag of the step and of the statics are the same (1e-10 of the
    deflection after 2 s; measured 1e-13), and the nodal ``current`` output is the band at the
    nodes."""
    sim = Simulator(config(100, 0.4537 * L))
    d0 = sim.displacements.copy()
    sim.advance(2.0)
    assert np.abs(sim.displacements - d0).max() < 1e-10 * np.abs(d0).max()
    inside = sim.riser.z <= 0.4537 * L
    assert_allclose(sim.current[inside, 0], 0.5)
    assert np.all(sim.current[~inside] == 0.0)
