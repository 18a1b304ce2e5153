"""The Facchinetti wake oscillator (``viv.model: facchinetti``) on the finite-element riser
(docs/physics.md §10, §8): frequencies and modes against the natural modes, bounded response,
still water, time-step convergence, reproducibility, rotation of the lift with the current,
the time-step guard and drag amplification. The riser is config/riser.yaml with a constant
top tension (no top spring); the synchronisation model has its own tests
(test_viv_synchronisation.py).

Mesh and length of run: 40 elements (the response modes here are <= 8, four or more elements
per half wave), dt = T_s / 200 at the largest speed, 20-30 s of simulated time with the first
half skipped as start-up (the response settles in a few seconds at these speeds).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from riser_ros.model import Simulator, compute_modes, load_config
from riser_ros.model.loads.hydrodynamics import vandiver_amplification
from riser_ros.model.runs.response import summarise_response
from riser_ros.model.structure.statics import solve_static
from riser_ros.model.viv.time_step import VivTimeStepWarning

CONFIG = Path(__file__).resolve().parent.parent / "config" / "riser.yaml"
D, ST = 0.028, 0.2
N_EL = 40


def shedding_dt(speed: float, per_period: int = 200) -> float:
    """dt = T_s / per_period with T_s = D / (St U) [s]."""
    return D / (ST * speed) / per_period


#: the wake oscillator on config/riser.yaml at a constant top tension
FACCHINETTI = ("viv.model=facchinetti", "viv.drag_amplification=none", "riser.top_spring=0.0")


def make_sim(speed: float, *extra: str, dt: float | None = None) -> Simulator:
    cfg = load_config(CONFIG, [*FACCHINETTI, f"solver.n_elements={N_EL}", "viv.enabled=true",
                               f"current.speed={speed}",
                               f"solver.dt={dt or shedding_dt(speed)}", *extra])
    return Simulator(cfg)


def record(sim: Simulator, duration: float, every: float = 0.005) -> tuple[np.ndarray, float]:
    """Nodal x, y displacements (n_t, n_nodes, 2) [m] every ~``every`` s, and the interval."""
    k = max(1, int(round(every / sim.dt)))
    n = int(duration / (k * sim.dt))
    out = np.zeros((n, sim.riser.n_nodes, 2))
    for i in range(n):
        sim.step(k)
        out[i] = sim.displacements[:, :2]
    return out, k * sim.dt


def crossflow(sim: Simulator, duration: float, transient: float):
    modes = compute_modes(sim.riser, 20)
    disp, dt = record(sim, duration)
    s = summarise_response(disp, sim.current, modes, dt, D, transient,
                           sim.riser.props.transverse_mass)
    return s, modes


def test_uniform_current_locks_on_the_nearest_mode():
    """Current over the whole length at the speeds tuning modes 2, 3, 5, 7: the cross-flow
    response is at that mode's frequency (within 10 %) and that mode carries the energy."""
    base = make_sim(0.3, "current.z_max=-1")
    f_n = compute_modes(base.riser, 20).frequencies_hz
    rows, modes_seen = [], []
    for mode in (2, 3, 5, 7):
        speed = f_n[mode - 1] * D / ST
        sim = make_sim(speed, "current.z_max=-1")
        s, _ = crossflow(sim, 20.0, 10.0)
        c = s["crossflow"]
        f_st = ST * speed / D
        nearest = int(np.argmin(np.abs(f_n - f_st))) + 1
        rows.append((speed, f_st, nearest, f_n[nearest - 1], c.dominant_frequency_hz,
                     c.dominant_mode, c.max_rms_a_over_d))
        assert nearest == mode
        assert c.dominant_frequency_hz == pytest.approx(f_n[nearest - 1], rel=0.10)
        assert c.dominant_mode == nearest
        modes_seen.append(c.dominant_mode)
    print("\n  U [m/s]  f_St [Hz]  nearest mode  f_n [Hz]  f_resp [Hz]  mode  max RMS A/D")
    for r in rows:
        print(f"  {r[0]:7.3f}  {r[1]:9.3f}  {r[2]:12d}  {r[3]:8.3f}  {r[4]:11.3f}  {r[5]:4d}"
              f"  {r[6]:11.3f}")
    assert modes_seen == sorted(modes_seen)


@pytest.mark.parametrize("speed", [0.4, 0.7, 1.0])
def test_delta_flume_response_is_bounded_and_still_water_is_free(speed):
    sim = make_sim(speed)                       # lower 45 % in the current
    disp, dt = record(sim, 15.0)
    z_max = sim.config.current.z_max
    still = sim.riser.z > z_max + 1e-9
    wet = (sim.riser.z <= z_max) & (sim.riser.z > 0)
    rms = sim.rms_a_over_d
    series_rms = disp[len(disp) // 2:, :, 1].std(axis=0) / D   # current along x
    assert np.all(rms[:, 1] < 1.5) and np.all(series_rms < 1.5)
    assert rms[:, 1].max() > 0.05                # VIV does develop
    q, lift = sim.wake_variable, sim.lift_force
    assert np.all(q[still] == 0.0) and np.all(lift[still] == 0.0)
    assert np.all(q[wet] != 0.0) and np.all(np.abs(lift[wet, 1]) > 0)
    assert np.all(lift[:, 0] == 0.0)             # current along x: lift along y only


def test_time_step_convergence():
    """dt = T_s / 200 and T_s / 400 give the same maximum RMS A/D within 5 %."""
    out = []
    for per in (200, 400):
        sim = make_sim(0.6, dt=shedding_dt(0.6, per))
        s, _ = crossflow(sim, 24.0, 12.0)
        out.append(s["crossflow"].max_rms_a_over_d)
    print("max RMS A/D at T_s/200, T_s/400:", out)
    assert out[1] == pytest.approx(out[0], rel=0.05)


def test_reproducible_and_seed_changes_only_the_transient():
    a, b = make_sim(0.5), make_sim(0.5)
    assert np.array_equal(a.wake_variable, b.wake_variable)
    a.advance(3.0)
    b.advance(3.0)
    assert np.array_equal(a.displacements, b.displacements)
    assert np.array_equal(a.wake_variable, b.wake_variable)
    assert np.array_equal(a.rms_a_over_d, b.rms_a_over_d)
    snapshot = a.displacements
    a.reset()
    a.advance(3.0)
    assert np.array_equal(a.displacements, snapshot)        # a reset replays the run
    other = make_sim(0.5, "viv.seed=11")
    assert not np.array_equal(other.wake_variable, b.wake_variable)
    s_a, _ = crossflow(make_sim(0.5), 24.0, 12.0)
    s_o, _ = crossflow(make_sim(0.5, "viv.seed=11"), 24.0, 12.0)
    for key in ("max_rms_a_over_d", "dominant_frequency_hz"):
        assert getattr(s_o["crossflow"], key) == pytest.approx(
            getattr(s_a["crossflow"], key), rel=0.03)


def test_no_lift_reproduces_the_plain_solver_bit_for_bit():
    """With C_L0 = 0 the VIV loop is the plain drag loop: identical states."""
    cfg = load_config(CONFIG, [*FACCHINETTI, "viv.enabled=false", f"solver.n_elements={N_EL}",
                               f"solver.dt={shedding_dt(0.5)}", "current.speed=0.5"])
    plain = Simulator(cfg)
    viv = Simulator(cfg.replace(**{"viv.enabled": True, "viv.lift_coefficient": 0.0}))
    plain.set_current_speed(0.5, 30.0)
    viv.set_current_speed(0.5, 30.0)
    plain.advance(1.0)
    viv.advance(1.0)
    assert np.array_equal(plain.displacements, viv.displacements)


def rotate90(xy: np.ndarray) -> np.ndarray:
    return np.column_stack([-xy[:, 1], xy[:, 0]])


def test_lift_turns_with_the_current():
    a = make_sim(0.5)
    b = make_sim(0.5, "current.direction=90")
    a.advance(2.0)
    b.advance(2.0)
    scale = np.abs(a.lift_force).max()
    # spec 1e-9 (lift) and 1e-7 (displacement) of the peak; regression 1e-12: measured 2.4e-15
    # and 2e-15 of the peak
    da = a.displacements[:, :2]
    for lift_tol, disp_tol in ((1e-9, 1e-7), (1e-12, 1e-12)):
        np.testing.assert_allclose(b.lift_force, rotate90(a.lift_force), atol=lift_tol * scale)
        np.testing.assert_allclose(b.displacements[:, :2], rotate90(da),
                                   atol=disp_tol * np.abs(da).max())
    # turning the current of a running simulation turns the lift at once
    before = a.lift_force
    a.set_current_speed(0.5, 90.0)
    after = a.lift_force
    np.testing.assert_allclose(after, rotate90(before), atol=1e-12 * scale)
    assert np.abs(after @ np.array([0.0, 1.0])).max() < 1e-12 * scale   # normal to c
    a.advance(1.0)
    wet = np.abs(a.wake_variable) > 0
    assert np.abs(a.lift_force[wet, 1]).max() < 1e-9 * np.abs(a.lift_force[wet, 0]).max()


def test_time_step_guard():
    ok = make_sim(0.5)
    assert ok.viv_warnings == []
    with pytest.warns(VivTimeStepWarning, match="shedding period"):
        coarse = make_sim(0.5, dt=shedding_dt(0.5, 150))
    assert len(coarse.viv_warnings) == 1 and "1/200" in coarse.viv_warnings[0]
    with pytest.warns(VivTimeStepWarning):
        ok.set_current_speed(0.8)                      # T_s / 200 is now below dt
    assert len(ok.viv_warnings) == 1


def test_drag_amplification():
    """Vandiver's factor from the running cross-flow RMS, and the mean in-line deflection it
    brings: within 10 % of the static deflection under the amplified drag."""
    speed = 0.5
    means, sims = {}, {}
    for amp in (False, True):
        sim = make_sim(speed, "current.z_max=-1",
                       f"viv.drag_amplification={'vandiver' if amp else 'none'}",
                       "viv.rms_window=3.0")
        sim.advance(12.0)
        disp, _ = record(sim, 6.0, every=0.01)
        means[amp] = disp[..., 0].mean(axis=0)
        sims[amp] = sim
    sim = sims[True]
    factor = sim.viv.drag_amplification
    expected = 1.0 + 1.043 * (2.0 * sim.rms_a_over_d[:, 1]) ** 0.65
    # refreshed every 8 RMS samples (<= 64 steps, 0.09 s here) from a 3 s running RMS
    np.testing.assert_allclose(factor, expected, rtol=0.01)
    assert factor.max() > 1.3
    np.testing.assert_allclose(sims[False].viv.drag_amplification, 1.0)
    kd0 = 0.5 * 1000.0 * sim.config.hydro.drag_coefficient * D
    base = solve_static(sim.riser, sim.current, sim.top_tension, 0.0, kd0)
    amplified = solve_static(sim.riser, sim.current, sim.top_tension, 0.0, kd0 * factor)
    mid = sim.riser.n_nodes // 2
    static_ratio = amplified.displacement[mid, 0] / base.displacement[mid, 0]
    dynamic_ratio = means[True][mid] / means[False][mid]
    print("in-line mean deflection ratio: dynamic", dynamic_ratio, "static", static_ratio)
    assert dynamic_ratio == pytest.approx(static_ratio, rel=0.10)
    assert np.all(vandiver_amplification(np.zeros(1)) == 1.0)


def test_running_rms_matches_the_time_series():
    sim = make_sim(0.6, "viv.rms_window=2.0")
    disp, _ = record(sim, 20.0)
    last = disp[-int(6.0 / 0.005):, :, 1]          # the last ~3 time constants
    series = last.std(axis=0) / D
    running = sim.rms_a_over_d[:, 1]
    assert sim.rms_a_over_d.shape == (sim.riser.n_nodes, 2)
    assert running.max() == pytest.approx(series.max(), rel=0.05)
