"""Live fatigue: the streaming monitor the node and ``riser sim`` run, against closed forms, the
offline rainflow count (the ``rainflow`` package called directly) and ``riser analyze``.

S-N constants: DNV-RP-C203 (April 2016) Table 2-2, class F1 in seawater with cathodic
protection: m1 = 3, log a1 = 11.299 for N <= 1e6; m2 = 5, log a2 = 14.832 above (stress in MPa).
"""

import math

import numpy as np
import pytest
import rainflow

from riser_ros.model import Config
from riser_ros.model.fatigue.damage import SECONDS_PER_YEAR
from riser_ros.model.fatigue.monitor import FatigueMonitor
from riser_ros.model.runs.run import run_simulation
from riser_ros.model.structure.effective_tension import LineProperties

F1_CP = {"m1": 3.0, "log_a1": 11.299, "m2": 5.0, "log_a2": 14.832, "n_switch": 1e6}
RATE = 50.0  # [Hz] output samples


def f1_cp_cycles(s_mpa: float) -> float:
    """Cycles to failure of F1 in seawater with CP at range s [MPa] (Table 2-2)."""
    n1 = 10.0 ** (F1_CP["log_a1"] - F1_CP["m1"] * math.log10(s_mpa))
    if n1 <= F1_CP["n_switch"]:
        return n1
    return 10.0 ** (F1_CP["log_a2"] - F1_CP["m2"] * math.log10(s_mpa))


def feed(monitor: FatigueMonitor, wall: np.ndarray, moments: np.ndarray, t: np.ndarray):
    """Feed samples (n_s, n) [N], (n_s, n, 2) [N m] at times t (n_s,) [s]; the updates."""
    states = []
    for i, ti in enumerate(t):
        monitor.add(wall[i], moments[i])
        if monitor.due(ti):
            states.append(monitor.update(ti))
    return states


@pytest.mark.parametrize("s_mpa, regression", [(100.0, 1e-9), (30.0, 1e-9)])
def test_constant_amplitude_sine_gives_the_closed_form_rate(s_mpa, regression):
    """M_x = M0 cos(2 pi f t) on a Delta Flume section: range S = M0 D_s / I at theta = 0 (and
    180 deg); one cycle closes per period, so the rate over the window is f / N(S) per second
    (spec 1 %: one cycle in the 300 s window would be 0.7 %; the window holds whole periods
    here, measured 1e-15)."""
    cfg = Config().replace(**{"fatigue.rate_window": 300.0})
    p = LineProperties.from_config(cfg)
    f, duration = 0.5, 400.0
    m0 = s_mpa * 1e6 * p.second_moment / p.structural_diameter
    t = np.arange(int(duration * RATE) + 1) / RATE
    n = 3
    moments = np.zeros((t.size, n, 2))
    moments[:, 1, 0] = m0 * np.cos(2 * np.pi * f * t)   # the middle node bends in x-z
    wall = np.full((t.size, n), 500.0)
    states = feed(FatigueMonitor(cfg, n), wall, moments, t)
    assert len(states) == int(duration) + 1             # at 0, 1, ..., 400 s
    last = states[-1]
    expected = f / f1_cp_cycles(s_mpa) * SECONDS_PER_YEAR
    err = abs(last.rate_per_year[1] / expected - 1.0)
    assert err < 0.01 and err < regression, err
    assert last.angle_deg[1] in (0.0, 180.0)
    assert last.worst_node == 1
    assert last.worst_life_years == pytest.approx(1.0 / last.rate_per_year[1], rel=1e-12)
    # damage since the start: every full period but the last open one closed
    cycles = f * duration - 1.0
    assert last.damage[1] == pytest.approx(cycles / f1_cp_cycles(s_mpa), rel=1.0 / cycles)
    # constant tension: the end nodes never cycle
    assert last.rate_per_year[0] == 0.0 and last.damage[2] == 0.0


def random_history(n_s: int, n: int, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Wide-band moments (n_s, n, 2) [N m] and wall tension (n_s, n) [N] of a Delta Flume section
    (smoothed random walks, tens of MPa)."""
    rng = np.random.default_rng(seed)
    kernel = np.hanning(15) / np.hanning(15).sum()
    raw = rng.normal(size=(n_s + 14, n, 3))
    smooth = np.apply_along_axis(lambda x: np.convolve(x, kernel, "valid"), 0, raw)
    return 500.0 + 50.0 * smooth[:, :, 2], 0.3 * smooth[:, :, :2] * 10


def test_update_cadence_does_not_change_the_count_and_it_matches_offline_rainflow():
    """The same history updated every second and every 20 s closes the same cycles (to
    rounding); with the final residue counted as half cycles that is the offline rainflow count
    (the ``rainflow`` package on the whole history of each hot spot), and without it less (the
    residue holds the largest excursions of this random walk: about 5 % of its damage)."""
    n_s, n = 20_001, 2
    t = np.arange(n_s) / RATE
    wall, moments = random_history(n_s, n)
    fast = FatigueMonitor(Config(), n)
    slow = FatigueMonitor(Config().replace(**{"fatigue.publish_rate": 0.05}), n)
    a, b = feed(fast, wall, moments, t)[-1], feed(slow, wall, moments, t)[-1]
    assert a.time == b.time == t[-1]
    np.testing.assert_allclose(fast.damage, slow.damage, rtol=1e-12, atol=0.0)
    stress = fast.spots.stress(wall, moments)                 # (n_s, n, n_p) [Pa]
    offline = np.zeros(fast.damage.shape)
    for j in range(n):
        for k in range(fast.spots.n_points):
            for rng_pa, count in rainflow.count_cycles(stress[:, j, k]):
                offline[j, k] += count / f1_cp_cycles(rng_pa / 1e6)
    assert np.all(fast.damage < offline)
    np.testing.assert_allclose(fast.damage_with_residue(), offline, rtol=1e-12, atol=0.0)


def test_the_design_fatigue_factor_divides_the_life_and_not_the_rate():
    n_s, n = 5001, 2
    t = np.arange(n_s) / RATE
    wall, moments = random_history(n_s, n, seed=5)
    one = feed(FatigueMonitor(Config(), n), wall, moments, t)[-1]
    three = feed(FatigueMonitor(Config().replace(**{"fatigue.dff": 3.0}), n), wall, moments,
                 t)[-1]
    np.testing.assert_array_equal(one.rate_per_year, three.rate_per_year)
    assert three.worst_life_years == pytest.approx(one.worst_life_years / 3.0, rel=1e-12)
    assert one.worst_life_years == pytest.approx(1.0 / one.rate_per_year.max(), rel=1e-12)


def test_riser_sim_records_fatigue_that_replay_and_analyze_agree_with(tmp_path):
    """An offline VIV run (Delta Flume riser, 0.6 m/s, 40 elements): one fatigue update per
    simulated second; replay recomputes them exactly; the recorded samples counted with their
    residue give ``riser analyze``'s damage (no transient), and the live damage is less."""
    from riser_ros.analysis import load_dataset
    from riser_ros.analysis.fatigue import fatigue_of
    from riser_ros.analysis.replay import replay
    from riser_ros.recording.run_recorder import RunRecorder

    cfg = Config().replace(**{"solver.n_elements": 40, "viv.enabled": True,
                              "current.speed": 0.6, "recording.directory": str(tmp_path)})
    duration = 30.0
    rec = RunRecorder(cfg, np.linspace(0, cfg.riser.length, 41), name="fat",
                      directory=tmp_path)
    ticks = []

    def on_sample(sim, out, i):
        fat = out.fatigue.get(i)
        if fat is not None:
            ticks.append(out.time[i])
        rec.write_outputs(int(round(out.time[i] * 1e9)), out.displacement[i],
                          out.bending_moment[i], out.tension[i, :, 0], out.tension[i, :, 1],
                          sim_time_ns=int(round(out.time[i] * 1e9)),
                          fatigue=None if fat is None else fat.as_array())
    res = run_simulation(cfg, duration, on_sample=on_sample)
    rec.close()
    assert ticks == pytest.approx(np.arange(0.0, duration + 0.5, 1.0), abs=1e-9)
    report = replay(rec.path)
    assert report.max_abs_difference["fatigue"] == 0.0
    ds = load_dataset(rec.path)
    fat = ds.output("fatigue")
    assert fat.values.shape == (len(ticks), 41, 3)
    live = res.fatigue[max(res.fatigue)]
    np.testing.assert_array_equal(fat.values[-1], live.as_array())
    offline = fatigue_of(ds, transient=0.0)
    # the recorded samples through a monitor of our own: its count with the residue is
    # riser analyze's count; the closed cycles alone are what the run published
    mine = FatigueMonitor(cfg, 41)
    wall, moments = ds.output("tension").values[:, :, 1], ds.output("bending_moments").values
    feed(mine, wall, moments, ds.output("tension").time - ds.output("tension").time[0])
    np.testing.assert_allclose(mine.damage_with_residue(), offline.damage, rtol=1e-9, atol=0)
    assert np.all(live.damage <= offline.damage.max(axis=1) * (1 + 1e-12))
    # a growing VIV oscillation closes few cycles: the residue is a large share over 30 s
    worst = offline.worst_node
    assert 0.5 * offline.damage[worst].max() < live.damage[worst] < offline.damage[worst].max()


def test_live_fatigue_can_be_switched_off():
    cfg = Config().replace(**{"solver.n_elements": 20, "fatigue.enabled": False})
    assert run_simulation(cfg, 2.0).fatigue == {}
    on = run_simulation(cfg.replace(**{"fatigue.enabled": True}), 2.0).fatigue
    assert sorted(on) == [0, 50, 100]     # samples at 0, 1 and 2 s at 50 Hz


def test_a_monitor_never_updated_holds_bounded_memory_and_the_same_count():
    """replay feeds every tick to a monitor; a recording without fatigue updates never asks for
    one. The held samples are counted every 4096 (the count does not depend on when), so the
    block stays bounded and the count is the one of a monitor updated every second."""
    n_s, n = 10_001, 2
    t = np.arange(n_s) / RATE
    wall, moments = random_history(n_s, n, seed=7)
    idle, fast = FatigueMonitor(Config(), n), FatigueMonitor(Config(), n)
    for i in range(n_s):
        idle.add(wall[i], moments[i])
        assert idle.pending_samples < 4096
    feed(fast, wall, moments, t)
    np.testing.assert_allclose(idle.damage_with_residue(), fast.damage_with_residue(),
                               rtol=1e-12, atol=0.0)
