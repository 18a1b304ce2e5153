"""The step pacing arithmetic (riser_ros.model.runs.pacing), without ROS."""

from __future__ import annotations

import math
import random

import pytest

from riser_ros.model.runs.pacing import Pacer, steps_per_publish

MS = 1_000_000  # [ns]


def run(pacer, tick_ns):
    """Feed clock readings [ns]; the plans."""
    return [pacer.plan(t) for t in tick_ns]


def test_first_tick_only_sets_the_reference():
    p = Pacer(0.001, 1.0, 2000, 50.0)
    plan = p.plan(5_000 * MS)
    assert (plan.steps, plan.dropped, plan.publish) == (0, 0, True)


@pytest.mark.parametrize("rtf", [1.0, 2.5, 0.3])
def test_jittery_ticks_advance_whole_steps_of_the_elapsed_time(rtf):
    rng = random.Random(7)
    p = Pacer(0.001, rtf, 10_000, 50.0)
    t = 1_000 * MS
    ticks = [t]
    for _ in range(2000):                          # 20 ms +- 6 ms of jitter
        t += int((20 + rng.uniform(-6, 6)) * MS)
        ticks.append(t)
    plans = run(p, ticks)
    elapsed = (ticks[-1] - ticks[0]) * 1e-9
    total = sum(pl.steps for pl in plans)
    # the simulated time follows the clock to within one step, never by the jitter
    assert total == math.floor(elapsed * rtf / 0.001 + 1e-6)
    assert p.steps == total and p.dropped_total == 0
    # and each tick runs the whole steps owed since the previous one, carrying the fraction
    owed = 0.0
    for prev, now, pl in zip(ticks, ticks[1:], plans[1:]):
        owed += (now - prev) * 1e-9 * rtf / 0.001
        assert pl.steps == math.floor(owed + 1e-6)
        owed -= pl.steps


def test_catch_up_is_bounded_and_the_excess_dropped():
    p = Pacer(0.001, 1.0, 2000, 50.0)
    p.plan(0)
    stall = p.plan(5_000 * MS)                    # a 5 s stall owes 5000 steps
    assert (stall.steps, stall.dropped) == (2000, 3000)
    assert p.dropped_total == 3000
    nxt = p.plan(5_020 * MS)                      # no debt carried past the cap
    assert (nxt.steps, nxt.dropped) == (20, 0)


def test_clock_going_backwards_restarts_the_reference():
    p = Pacer(0.001, 1.0, 2000, 50.0)
    p.plan(10_000 * MS)
    assert p.plan(2_000 * MS).steps == 0
    assert p.plan(2_040 * MS).steps == 40


def test_as_fast_as_possible_publishes_on_simulated_boundaries_only():
    p = Pacer(0.001, 0.0, 7, 50.0)                # 20 steps per publish, 7 per tick at most
    plans = run(p, [0] * 6)
    assert [pl.steps for pl in plans] == [7, 7, 6, 7, 7, 6]
    assert [pl.publish for pl in plans] == [False, False, True, False, False, True]
    assert p.timer_period() == 0.0
    p.restart()
    assert p.steps == 0 and p.plan(0).steps == 7


def test_fast_mode_ignores_the_clock():
    a, b = Pacer(0.001, 0.0, 2000, 10.0), Pacer(0.001, 0.0, 2000, 10.0)
    pa = run(a, [0, 1, 2, 3])
    pb = run(b, [0, 10**12, 5, 10**15])
    assert pa == pb and all(pl.steps == 100 and pl.publish for pl in pa)


def test_reconfigure_resyncs_without_debt():
    p = Pacer(0.001, 1.0, 2000, 50.0)
    p.plan(0)
    p.plan(20 * MS)
    p.configure(4.0, 2000, 25.0)
    assert p.timer_period() == pytest.approx(0.04)
    assert p.plan(1_000 * MS).steps == 0          # the reference restarts at a change
    assert p.plan(1_040 * MS).steps == 160        # 40 ms x 4


def test_steps_per_publish():
    assert steps_per_publish(50.0, 0.001) == 20
    assert steps_per_publish(30.0, 0.001) == 33   # 33.3 rounds to 33
    assert steps_per_publish(1000.0, 0.005) == 1  # at least one
    with pytest.raises(ValueError):
        steps_per_publish(0.0, 0.001)
    with pytest.raises(ValueError):
        steps_per_publish(10.0, math.nan)
    with pytest.raises(ValueError):
        Pacer(0.001, -1.0, 10, 50.0)
    with pytest.raises(ValueError):
        Pacer(0.001, 1.0, 0, 50.0)


def test_a_reset_keeps_the_clock_reference():
    """Issue 20, defect 7: a reset (restart) used to drop the clock reference, so the tick
    after it stepped nothing; a reset before every tick froze the simulated time. The time
    a reset takes is now owed as any other."""
    p = Pacer(0.001, 1.0, 2000, 50.0)
    p.plan(0)
    assert p.plan(20 * MS).steps == 20
    for k in range(2, 6):
        p.restart()                               # a reset between every two ticks
        assert p.plan(k * 20 * MS).steps == 20
    assert p.steps == 20                          # counted from the last reset


def test_steps_not_run_are_overrun_in_real_time_and_owed_when_as_fast():
    """Issue 20, defect 8: steps a tick could not run in its wall time (unrun) are dropped
    and counted as overrun in real-time mode, and left to the next ticks when as fast as
    possible (the publish boundaries stay those of the simulated time)."""
    p = Pacer(0.001, 1000.0, 1_000_000, 50.0)
    p.plan(0)
    plan = p.plan(20 * MS)                        # 20 s of simulated time owed
    assert plan.steps == 20_000
    p.unrun(19_000)
    assert p.dropped_total == 19_000 and p.steps == 1000
    f = Pacer(0.001, 0.0, 2000, 50.0)
    assert f.plan(0).steps == 20
    f.unrun(15)
    assert f.dropped_total == 0
    nxt = f.plan(0)
    assert (nxt.steps, nxt.publish) == (15, True)


def test_a_tick_stops_stepping_once_its_wall_time_is_used():
    """run_within on a fake clock (each step takes 1 ms): at most one slice past the budget,
    every step when they fit, and exceptions pass through."""
    from riser_ros.model.runs.tick_budget import FIRST_SLICE, run_within
    clock = [0.0]
    calls = []

    def step(k):
        calls.append(k)
        clock[0] += 1e-3 * k
    done = run_within(step, 1_000_000, 0.5, clock=lambda: clock[0])
    assert sum(calls) == done
    assert 0.5 <= clock[0] <= 0.5 + 1e-3 * FIRST_SLICE
    calls.clear()
    clock[0] = 0.0
    assert run_within(step, 30, 0.5, clock=lambda: clock[0]) == 30 and calls == [30]

    def bad(k):
        raise ArithmeticError("non-finite")
    with pytest.raises(ArithmeticError):
        run_within(bad, 10, 0.5)
