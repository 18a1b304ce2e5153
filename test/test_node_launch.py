"""launch/riser.launch.py parses and wires the documented arguments and executables.

``launch``/``launch_ros`` are not installable from the registries used here, so the file is
checked statically with the ast module.
"""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LAUNCH = REPO / "launch" / "riser.launch.py"


def _calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, "id", getattr(n.func, "attr", None)) == name]


def _kw(call, key):
    for kw in call.keywords:
        if kw.arg == key:
            return kw.value
    return None


def test_launch_file_parses_and_declares_its_arguments():
    tree = ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))
    funcs = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert "generate_launch_description" in funcs
    declared = [c.args[0].value for c in _calls(tree, "DeclareLaunchArgument")]
    assert {"params_file", "use_sim_time"} <= set(declared)
    # the default parameter file is the installed one
    share = _calls(tree, "get_package_share_directory")
    assert share and share[0].args[0].value == "riser_ros"
    text = LAUNCH.read_text()
    assert "'config', 'riser.yaml'" in text


def test_launch_file_starts_the_declared_executables():
    tree = ast.parse(LAUNCH.read_text())
    nodes = _calls(tree, "Node")
    executables = {_kw(n, "executable").value for n in nodes}
    assert executables == {"riser_node", "riser_scenario"}
    assert all(_kw(n, "package").value == "riser_ros" for n in nodes)
    setup = (REPO / "setup.py").read_text()
    for exe in executables:
        assert f"{exe} = riser_ros." in setup
    # riser_node is named as in the parameter file's top-level key
    node = next(n for n in nodes if _kw(n, "executable").value == "riser_node")
    assert _kw(node, "name").value == "riser_node"
    assert (REPO / "config" / "riser.yaml").read_text().count("riser_node:") == 1


def test_package_xml_is_well_formed_and_ament_python():
    """colcon reads package.xml with catkin_pkg; a file that is not well-formed XML (a double
    hyphen inside a comment, say) makes colcon build the package as plain Python, without the
    AMENT_PREFIX_PATH hook ros2 run and launch need. Parsed with catkin_pkg itself (colcon's
    own parser) and checked for the ament_python build type and the core exec_depends."""
    from catkin_pkg.package import parse_package
    pkg = parse_package(REPO / "package.xml")
    assert pkg.name == "riser_ros"
    assert [e.content for e in pkg.exports if e.tagname == "build_type"] == ["ament_python"]
    assert {d.name for d in pkg.exec_depends} >= {"python3-numpy", "python3-scipy",
                                                    "rclpy", "std_msgs"}
