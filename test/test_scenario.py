"""The scenario schedule arithmetic (riser_ros.model.runs.schedule), without ROS."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from riser_ros.model.runs.schedule import Channel, Event, load_scenario, scenario_from_dict

REPO = Path(__file__).resolve().parents[1]


def test_steps_hold_and_nothing_before_the_first_event():
    ch = Channel([Event(2.0, (1.0,)), Event(5.0, (3.0,))])
    assert ch.value(1.999) is None
    assert ch.value(2.0) == (1.0,)
    assert ch.value(4.9) == (1.0,)
    assert ch.value(5.0) == (3.0,)
    assert ch.value(1e6) == (3.0,)


def test_ramps_are_linear_from_where_the_value_was():
    ch = Channel([Event(0.0, (1.0,)), Event(10.0, (3.0,), ramp=4.0),
                  Event(12.0, (0.0,), ramp=2.0)])
    assert ch.value(10.0) == (1.0,)
    assert ch.value(11.0) == pytest.approx((1.5,), abs=1e-15)
    # the third event starts mid-ramp, from 2.0 at t = 12 s, down to 0 at 14 s
    assert ch.value(12.0) == pytest.approx((2.0,), abs=1e-15)
    assert ch.value(13.0) == pytest.approx((1.0,), abs=1e-15)
    assert ch.value(20.0) == (0.0,)
    assert ch.end_time == 14.0


def test_a_first_ramp_starts_from_zero():
    ch = Channel([Event(1.0, (0.4, -0.2), ramp=2.0)])
    assert ch.value(2.0) == pytest.approx((0.2, -0.1), abs=1e-15)


def test_scenario_dict_currents_ramp_as_vectors_and_loop():
    sc = scenario_from_dict({
        "rate": 20.0, "loop": True, "period": 10.0,
        "current": [{"t": 0.0, "speed": 1.0, "direction": 0.0},
                    {"t": 2.0, "speed": 1.0, "direction": 90.0, "ramp": 2.0}],
        "flow": [{"t": 1.0, "rate": 0.002}]})
    c, q = sc.at(3.0)
    # halfway between (1, 0) and (0, 1) as vectors: (0.5, 0.5), speed 0.707, not 1 at 45 deg
    assert c == pytest.approx((0.5, 0.5), abs=1e-15)
    assert q == 0.002
    assert sc.at(0.5) == ((1.0, 0.0), None)
    c13, q13 = sc.at(13.0)
    assert c13 == pytest.approx(c, abs=1e-12) and q13 == q
    assert sc.rate == 20.0 and sc.cycle == 10.0


def test_the_shipped_scenario_file():
    sc = load_scenario(REPO / "config" / "scenario.yaml")
    assert sc.rate == 10.0 and not sc.loop
    # t = 35 s: halfway through the ramp from 0.5 m/s at 0 deg to 0.8 m/s at 30 deg
    c, q = sc.at(35.0)
    assert c == pytest.approx(((0.5 + 0.8 * math.cos(math.radians(30))) / 2,
                               0.8 * math.sin(math.radians(30)) / 2), abs=1e-12)
    assert q == pytest.approx(0.002, abs=1e-15)
    assert sc.at(22.5)[1] == pytest.approx(0.001, abs=1e-15)
    assert sc.at(1000.0) == ((0.3, 0.0), 0.0)


@pytest.mark.parametrize("data, fragment", [
    ({"current": [{"t": -1.0, "speed": 0.5}]}, ">= 0"),
    ({"current": [{"t": 0.0}]}, "current[0].speed"),
    ({"current": [{"t": 0.0, "speed": 0.5, "gust": 1}]}, "unknown"),
    ({"flow": [{"t": 0.0, "rate": math.nan}]}, "flow[0].rate"),
    ({"loop": "yes"}, "loop"),
    ({"rate": 0.0}, "rate"),
    ({"wind": []}, "unknown"),
])
def test_bad_scenarios_name_the_entry(data, fragment):
    with pytest.raises(ValueError, match=None) as err:
        scenario_from_dict(data)
    assert fragment in str(err.value)
