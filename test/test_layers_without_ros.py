"""The layers under ``riser_ros/ros/`` import no ROS: every module of riser_ros.model,
riser_ros.recording, riser_ros.analysis, riser_ros.sweep and riser_ros.live, and riser_ros.cli,
imports in a fresh interpreter whose import system refuses every ROS package (and mcap_ros2, an
optional decoder)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BLOCKED = ("rclpy", "rosidl_runtime_py", "rosidl_parser", "rosidl_generator_py", "std_msgs",
           "geometry_msgs", "visualization_msgs", "rosgraph_msgs", "diagnostic_msgs",
           "builtin_interfaces", "rcl_interfaces", "std_srvs", "ament_index_python",
           "mcap_ros2")

SCRIPT = r"""
import importlib, json, pkgutil, sys

BLOCKED = set(json.loads(sys.argv[1]))


class Refuse:
    def find_spec(self, name, path=None, target=None):
        top = name.partition(".")[0]
        if top in BLOCKED or top.startswith("rosidl_"):
            raise ImportError(f"{name} is blocked")
        return None


sys.meta_path.insert(0, Refuse())
import riser_ros
names = ["riser_ros.cli"]
for pkg in ("model", "recording", "analysis", "sweep", "live"):
    mod = importlib.import_module(f"riser_ros.{pkg}")
    names.append(mod.__name__)
    names += [m.name for m in pkgutil.iter_modules(mod.__path__, mod.__name__ + ".")]
for name in names:
    importlib.import_module(name)
loaded = sorted({m.partition(".")[0] for m in sys.modules} & BLOCKED)
print(json.dumps({"imported": names, "blocked_loaded": loaded}))
"""


def test_model_recording_analysis_and_cli_import_without_ros():
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    env.pop("AMENT_PREFIX_PATH", None)
    res = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(BLOCKED)], env=env,
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.splitlines()[-1])
    assert out["blocked_loaded"] == []
    imported = set(out["imported"])
    for name in ("riser_ros.recording.run_format", "riser_ros.recording.run_recorder",
                 "riser_ros.recording.cdr", "riser_ros.analysis.replay",
                 "riser_ros.live.server",
                 "riser_ros.analysis.dataset", "riser_ros.model.simulator"):
        assert name in imported
    # the guard itself works: a ROS import in that interpreter fails
    probe = subprocess.run([sys.executable, "-c", SCRIPT.split("import riser_ros")[0]
                            + "import riser_ros.ros.interface", json.dumps(BLOCKED)], env=env,
                           capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert probe.returncode != 0 and "is blocked" in probe.stderr
