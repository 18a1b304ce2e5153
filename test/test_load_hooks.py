"""The load-hook API of the one step loop: a hook's nodal load enters the step as a load, the
drag scale multiplies the Morison drag at the Gauss points, DOF loads of several hooks compose
in any order and last one step.

(The step loop of issue 8 was first checked bit for bit against reference runs of the code it
replaced, commit fde8fb1. The element-integrated current loads of issue 9 change those runs by
design, by up to 3 mm; the exact integration is verified by its own convergence tests in
test_current_integration.py, and the reference, which would now have to be regenerated from
the code under test, was retired.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from riser_ros.model import LoadHook, Simulator, load_config

from conftest import PLAIN

CONFIG = Path(__file__).resolve().parent.parent / "config" / "riser.yaml"


def small_sim(*overrides: str) -> Simulator:
    cfg = load_config(CONFIG, [*PLAIN, "solver.n_elements=20", "solver.dt=0.001",
                                         "viv.enabled=false", *overrides])
    return Simulator(cfg)


class ConstantLoad:
    """A hook adding a fixed nodal load (2, n_nodes) [N/m] and counting its calls."""

    def __init__(self, load: np.ndarray) -> None:
        self.load = load
        self.calls: list[tuple[str, float]] = []

    def before_solve(self, sim: Simulator, force: np.ndarray) -> None:
        force += self.load
        self.calls.append(("before", sim.time))

    def after_solve(self, sim: Simulator) -> None:
        self.calls.append(("after", sim.time))


def test_hook_load_is_a_nodal_load():
    """From rest in still water a hook adding q = 0.2 N/m in y over the whole span: until the
    waves from the pinned ends reach midspan (L / 2 over sqrt(T / m), 0.34 s) midspan moves as
    a free mass, y = q t^2 / (2 m), m the structural, contents and added mass per length;
    at t = 0.1 s within 1 % (drag and Rayleigh damping take about 0.2 % each); x stays 0.
    The hook sees t_n before the solve and t_{n+1} after it; once removed it is not called."""
    sim = small_sim("current.speed=0.0")
    sim.reset("rest")
    q = 0.2
    load = np.zeros((2, sim.riser.n_nodes))
    load[1] = q
    hook = ConstantLoad(load)
    assert isinstance(hook, LoadHook)    # structural: two methods, no base class
    sim.add_hook(hook)
    assert sim.hooks == (hook,)
    with pytest.raises(ValueError):
        sim.add_hook(hook)
    sim.step(100)
    cfg = sim.config
    outer_area = np.pi / 4 * cfg.riser.outer_diameter**2
    m = cfg.riser.mass_per_length + cfg.hydro.added_mass_coefficient * cfg.fluid.water_density \
        * outer_area   # mass_per_length includes the contents in config/riser.yaml
    assert cfg.riser.mass_includes_contents
    mid = sim.riser.n_nodes // 2
    t = sim.time
    assert t == pytest.approx(0.1)
    assert sim.displacements[mid, 1] == pytest.approx(q * t**2 / (2 * m), rel=0.01)
    assert np.all(sim.displacements[:, 0] == 0.0)
    assert hook.calls[:2] == [("before", 0.0), ("after", pytest.approx(0.001))]
    sim.remove_hook(hook)
    sim.step(1)
    assert len(hook.calls) == 200 and sim.hooks == ()
    with pytest.raises(ValueError):
        sim.remove_hook(hook)
    with pytest.raises(TypeError):
        sim.add_hook(object())


class Spy:
    """A hook keeping a copy of the current loads at the Gauss points (2, n_g) [N/m] and of
    the nodal loads (2, n_nodes) [N/m] it is handed."""

    force: np.ndarray | None = None
    points: np.ndarray | None = None

    def before_solve(self, sim: Simulator, force: np.ndarray) -> None:
        self.force = force.copy()
        self.points = sim.op.point_force.copy()

    def after_solve(self, sim: Simulator) -> None:
        pass


def test_drag_scale_multiplies_the_morison_drag():
    """The current loads of the first step from rest under the configured current (0.5 m/s in
    x on the lower 45 %) with a drag scale s_j from 0.5 to 2 along the interior nodes are the
    Morison drag s(z) 1/2 rho_w C_D D_o |c| c at the step's Gauss points, s linear between the
    nodes and 1 at the pinned ends, c the band, both computed here from the configuration,
    within 1 % of its largest value (the structure's predicted velocity v* = (1 - af) dt a_0
    takes 0.3 %); zero in y; the nodal loads handed to hooks hold no drag."""
    sim = small_sim()
    sim.reset("rest")
    ni = sim.riser.n_nodes - 2
    scale = np.linspace(0.5, 2.0, ni)
    sim.set_drag_scale(scale)
    np.testing.assert_array_equal(sim.drag_scale, scale)
    spy = Spy()
    sim.add_hook(spy)
    sim.step(1)
    cfg = sim.config
    k = 0.5 * cfg.fluid.water_density * cfg.hydro.drag_coefficient * cfg.riser.outer_diameter
    z = sim.drag_points
    c = np.where((z >= cfg.current.z_min) & (z <= cfg.current.z_max), cfg.current.speed, 0.0)
    s = np.interp(z, sim.riser.z, np.concatenate([[1.0], scale, [1.0]]))
    expected = s * k * np.abs(c) * c
    peak = np.abs(expected).max()
    err = np.abs(spy.points[0] - expected).max()
    assert 0 < err < 0.01 * peak
    assert np.all(spy.points[1] == 0.0)
    assert np.all(spy.force == 0.0)
    print(f"\n  max |f - s k |c| c| / max |s k |c| c| = {err / peak:.2e}")
    with pytest.raises(ValueError):
        sim.set_drag_scale(np.ones(3))
    with pytest.raises(ValueError):
        sim.set_drag_scale(np.full(ni, np.nan))
    assert not sim.drag_scale.flags.writeable
    assert not sim.interior_velocity.flags.writeable
    assert not sim.interior_displacement.flags.writeable


class DofLoad:
    """A hook adding a fixed DOF load (2, n) [N, N m] into ``sim.dof_force`` for ``steps``
    steps."""

    adds_dof_loads = True

    def __init__(self, load: np.ndarray, steps: int) -> None:
        self.load, self.steps = load, steps

    def before_solve(self, sim: Simulator, force: np.ndarray) -> None:
        if self.steps > 0:
            dof = sim.dof_force
            dof += self.load
            self.steps -= 1

    def after_solve(self, sim: Simulator) -> None:
        pass


def test_dof_loads_compose_in_any_order_and_last_one_step():
    """Two hooks adding DOF loads give the same state whichever is added first (the step zeroes
    ``dof_force`` before the hooks; a sum of two terms onto zero is exact in either order); a
    load added in one step acts in that step only (dof_force is zero after the next one); and
    it acts: the kicked node moves in the direction of the kick, the other plane's in its own.
    (The DOF loads' physics is verified through the hooks that use them: test_top_motion.py,
    test_parametric.py.)"""
    def run(order):
        sim = small_sim("current.speed=0.0")
        sim.reset("rest")
        n = sim.n
        loads = [np.zeros((2, n)), np.zeros((2, n))]
        mid = sim.riser.n_nodes // 2
        loads[0][0, 2 * mid - 1] = 10.0     # x translation DOF of the midspan node [N]
        loads[1][1, 2 * mid - 1] = -4.0     # y [N]
        for i in order:
            sim.add_hook(DofLoad(loads[i], 1))
        sim.step(1)
        return sim, mid
    a, mid = run((0, 1))
    b, _ = run((1, 0))
    np.testing.assert_array_equal(a.buf, b.buf)
    v = a.velocities[mid]
    assert v[0] > 0 and v[1] < 0 and v[0] / -v[1] == pytest.approx(2.5, rel=1e-9)
    a.step(1)
    assert not np.any(a.dof_force)
