"""The sweep file (riser_ros.sweep.spec): cases of a product, a list and a scatter diagram,
their keys, and the errors a bad file gets before anything runs (no Dask here)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from riser_ros.cli import main
from riser_ros.model import load_config
from riser_ros.sweep import SweepError, case_key, load_sweep, sweep_from_dict

ROOT = Path(__file__).resolve().parent.parent
BASE = load_config(ROOT / "config" / "riser.yaml")


def _sweep(**body):
    return sweep_from_dict({"duration": 4.0, **body}, base=BASE)


def test_product_is_the_cartesian_product_of_the_values():
    sw = _sweep(product={"current.speed": [0.2, 0.4, 0.6],
                         "riser.top_tension": [800.0, 1200.0]}, transient=1.0)
    assert len(sw.cases) == 6
    combos = {(c.overrides["current.speed"], c.overrides["riser.top_tension"])
              for c in sw.cases}
    assert combos == {(s, t) for s in (0.2, 0.4, 0.6) for t in (800.0, 1200.0)}
    assert sw.columns == ["current.speed", "riser.top_tension"]
    assert sw.base.analysis.transient == 1.0 and not sw.has_probabilities


def test_scatter_cases_carry_their_bin_and_probability():
    sw = _sweep(scatter={"speeds": [0.3, 0.6], "directions": [0.0, 90.0],
                         "probability": [[0.4, 0.1], [0.3, 0.2]]})
    got = {(c.speed, c.direction): c.probability for c in sw.cases}
    assert got == {(0.3, 0.0): 0.4, (0.3, 90.0): 0.1, (0.6, 0.0): 0.3, (0.6, 90.0): 0.2}
    assert all(c.overrides == {"current.speed": c.speed, "current.direction": c.direction}
               for c in sw.cases)
    assert sw.has_probabilities


def test_a_scatter_profile_is_scaled_by_the_speed_and_turned_to_the_direction():
    sw = _sweep(scatter={"speeds": [0.5], "directions": [30.0], "probability": [[1.0]],
                         "profile": [[0.0, 0.2], [13.12, 1.0]]})
    prof = sw.cases[0].overrides["current.profile"]
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    expected = [0.0, 0.1 * c, 0.1 * s, 13.12, 0.5 * c, 0.5 * s]
    assert [v for row in prof for v in row] == pytest.approx(expected, rel=1e-15, abs=1e-17)


def test_a_case_list_with_a_profile_and_probabilities():
    sw = _sweep(cases=[{"name": "a", "set": {"current.speed": 0.4}, "probability": 0.25},
                       {"profile": [[0.0, 0.1, 0.0], [13.12, 0.5, 0.0]], "probability": 0.75}])
    assert [c.name for c in sw.cases] == ["a", "base"]
    assert sw.cases[1].overrides == {"current.profile": [[0.0, 0.1, 0.0], [13.12, 0.5, 0.0]]}
    assert sw.has_probabilities and sw.columns == ["current.speed", "current.profile"]


@pytest.mark.parametrize("body, key", [
    ({"product": {"current.sped": [0.2]}}, "product.current.sped"),
    ({"product": {"current.speed": 0.2}}, "product.current.speed"),
    ({"product": {"current.speed": [0.2]}, "set": {"viv.enable": True}}, "set.viv.enable"),
    ({"product": {"current.speed": [0.2]}, "set": {"solver.n_elements": 1}},
     "set.solver.n_elements"),
    ({"scatter": {"speeds": [0.2, 0.4], "directions": [0.0],
                  "probability": [[0.5], [0.4]]}}, "scatter.probability"),
    ({"scatter": {"speeds": [0.2, 0.4], "directions": [0.0], "probability": [[1.0]]}},
     "scatter.probability"),
    ({"scatter": {"speeds": [-0.2], "directions": [0.0], "probability": [[1.0]]}},
     "scatter.speeds[0]"),
    ({"cases": [{"set": {"current.speed": 0.2}, "probability": 0.5}, {"probability": 0.4}]},
     "cases.probability"),
    ({"cases": [{"set": {"current.speed": 0.2}, "probability": 0.5}, {}]},
     "cases[1].probability"),
    ({"cases": [{"profile": [[0.0, 0.1]]}]}, "cases[0].profile[0]"),
    ({"cases": [{"sett": {}}]}, "cases[0].sett"),
    ({"product": {"current.speed": [0.2]}, "scatter": {}}, "product, cases, scatter"),
    ({"product": {"current.speed": [0.2]}, "duration": -1.0}, "duration"),
    ({"product": {"current.speed": [0.2]}, "extra": 1}, "extra"),
])
def test_bad_sweep_files_name_the_key(body, key):
    with pytest.raises(SweepError) as err:
        _sweep(**body)
    assert str(err.value).startswith(key), str(err.value)


def test_the_cli_refuses_a_bad_file_in_one_line_before_anything_runs(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"base": str(ROOT / "config" / "riser.yaml"),
                                    "duration": 4.0, "product": {"riser.top_tensoin": [1.0]}}))
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("riser sweep: error: product.riser.top_tensoin: unknown")
    assert len(err.splitlines()) == 1 and not out.exists()


def test_the_sample_sweep_file_loads():
    sw = load_sweep(ROOT / "config" / "sweep.yaml")
    assert sw.kind == "scatter" and len(sw.cases) == 8
    assert sum(c.probability for c in sw.cases) == pytest.approx(1.0, abs=1e-12)
    assert sw.base.viv.enabled and sw.base.analysis.transient == 20.0


def test_the_key_is_the_full_config():
    sw = _sweep(product={"current.speed": [0.2, 0.2000001]})
    a, b = (sw.base.replace(**c.overrides) for c in sw.cases)
    assert case_key(a, 4.0, 50.0) == case_key(sw.base.replace(**{"current.speed": 0.2}),
                                              4.0, 50.0)
    assert len({case_key(a, 4.0, 50.0), case_key(b, 4.0, 50.0), case_key(a, 5.0, 50.0),
                case_key(a, 4.0, 25.0)}) == 4


def test_the_sweep_package_imports_without_ros():
    """riser_ros.sweep sits beside riser_ros.analysis: every module imports in an interpreter
    whose import system refuses rclpy, the message packages and rosidl."""
    import json
    import os
    import subprocess
    import sys
    script = (
        "import importlib, pkgutil, sys\n"
        "class Refuse:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        top = name.partition('.')[0]\n"
        "        if top in ('rclpy', 'std_msgs', 'geometry_msgs', 'ament_index_python',\n"
        "                   'mcap_ros2') or top.startswith('rosidl_'):\n"
        "            raise ImportError(name + ' is blocked')\n"
        "sys.meta_path.insert(0, Refuse())\n"
        "import riser_ros.sweep as s\n"
        "names = [m.name for m in pkgutil.iter_modules(s.__path__, 'riser_ros.sweep.')]\n"
        "for n in names:\n"
        "    importlib.import_module(n)\n"
        "import json; print(json.dumps(names))\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    res = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, timeout=120, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert {"riser_ros.sweep.engine", "riser_ros.sweep.case"} <= set(
        json.loads(res.stdout.splitlines()[-1]))
