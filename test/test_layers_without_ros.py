"""The layers under ``riser_ros/ros/`` import no ROS: every module of riser_ros.model (its
subpackages too), riser_ros.recording, riser_ros.analysis, riser_ros.sweep and riser_ros.live,
and riser_ros.cli, imports in a fresh interpreter whose import system refuses every ROS package
(and mcap_ros2, an optional decoder).

And the core imports nothing above it: no module under riser_ros/model imports from
recording/, analysis/, sweep/, live/, ros/ or cli, by an absolute or a relative import
(``from ...recording import x`` in a subpackage), read from the sources.
"""

from __future__ import annotations

import ast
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
    names += [m.name for m in pkgutil.walk_packages(mod.__path__, mod.__name__ + ".")]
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
                 "riser_ros.analysis.dataset", "riser_ros.model.solver.simulator",
                 "riser_ros.model.solver.step_kernel", "riser_ros.model.viv.synchronisation",
                 "riser_ros.model.fatigue.monitor", "riser_ros.model.runs.run"):
        assert name in imported
    # the guard itself works: a ROS import in that interpreter fails
    probe = subprocess.run([sys.executable, "-c", SCRIPT.split("import riser_ros")[0]
                            + "import riser_ros.ros.interface", json.dumps(BLOCKED)], env=env,
                           capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert probe.returncode != 0 and "is blocked" in probe.stderr


#: The layers above the core (riser_ros.<name>).
ABOVE_THE_MODEL = ("recording", "analysis", "sweep", "live", "ros", "cli")


def imported_modules(source: str, module: str, is_package: bool = False) -> set[str]:
    """The dotted names a module's source imports (``import a.b``, ``from a import b``, relative
    imports resolved from ``module``, the module's dotted name; ``is_package`` for an
    __init__.py), anywhere in it: each ``from`` import gives its module and module.name for
    every imported name (a name may be a submodule)."""
    package = module.split(".") if is_package else module.split(".")[:-1]
    out: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                if node.level - 1 >= len(package):
                    raise ValueError(f"{module}: relative import beyond the top package")
                base = package[:len(package) - (node.level - 1)]
                target = ".".join(base + (node.module.split(".") if node.module else []))
            else:
                target = node.module
            out.add(target)
            out.update(f"{target}.{a.name}" for a in node.names)
    return out


def upward_imports(source: str, module: str, is_package: bool = False) -> set[str]:
    """The imports of riser_ros.<layer above the model> in a module's source."""
    return {name for name in imported_modules(source, module, is_package)
            if name.split(".")[0] == "riser_ros" and len(name.split(".")) > 1
            and name.split(".")[1] in ABOVE_THE_MODEL}


def test_the_import_reader_resolves_relative_imports():
    """The reader on sources whose imports are known: relative ones from a subpackage's module
    and from a package's __init__, absolute ones, names that are modules, lazy imports."""
    src = ("from ...recording import run_format\n"
           "from ..viv.synchronisation import ON\n"
           "from . import kernel_cache\n"
           "import riser_ros.ros.node\n"
           "def f():\n    from riser_ros import cli\n")
    names = imported_modules(src, "riser_ros.model.solver.step_kernel")
    assert {"riser_ros.recording", "riser_ros.recording.run_format",
            "riser_ros.model.viv.synchronisation", "riser_ros.model.solver.kernel_cache",
            "riser_ros.ros.node", "riser_ros.cli"} <= names
    assert upward_imports(src, "riser_ros.model.solver.step_kernel") == {
        "riser_ros.recording", "riser_ros.recording.run_format", "riser_ros.ros.node",
        "riser_ros.cli"}
    assert upward_imports("from ...analysis import x\n", "riser_ros.model.viv",
                          is_package=True) == {"riser_ros.analysis", "riser_ros.analysis.x"}
    assert upward_imports("from ..sweep import x\n", "riser_ros.model.config") == {
        "riser_ros.sweep", "riser_ros.sweep.x"}
    assert upward_imports("from .runs.run import run_simulation\n", "riser_ros.model",
                          is_package=True) == set()
    # two dots from a subpackage's __init__ stay in the model
    assert upward_imports("from ..analysis import x\n", "riser_ros.model.viv",
                          is_package=True) == set()


def test_no_module_of_the_model_imports_a_layer_above_it():
    model = ROOT / "riser_ros" / "model"
    files = sorted(model.rglob("*.py"))
    assert len(files) > 40
    found = {}
    for path in files:
        rel = path.relative_to(ROOT).with_suffix("")
        is_package = rel.name == "__init__"
        dotted = ".".join(rel.parent.parts if is_package else rel.parts)
        up = upward_imports(path.read_text(encoding="utf-8"), dotted, is_package)
        if up:
            found[str(path.relative_to(ROOT))] = sorted(up)
    assert not found, f"the model imports layers above it: {found}"
