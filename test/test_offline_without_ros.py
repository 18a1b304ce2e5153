"""Defect 2: the offline tools run where no ROS package is installed.

A second virtual environment (``.venv-noros/`` in the checkout, git-ignored, built once and
reused while the pinned versions stay the same) holds numpy, scipy, mcap, zstandard, PyYAML and
matplotlib at the versions of this environment, and the package installed with
``pip install --no-deps`` (so no rclpy, no message packages, no mcap_ros2, no ament index).
There ``riser modes``, ``static``, ``sim`` (recording on), ``analyze`` and ``replay`` must
succeed. Back here, with ROS, the recording is read by mcap-ros2-support's decoder and by the
package's reader, and must hold byte for byte the messages (and the schemas and type hashes
of the installed .msg/.json files) of the same ``riser sim`` run recorded in this
environment. If the environment cannot be built, the test fails (it never skips).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from riser_ros.analysis import load_dataset
from riser_ros.cli import main
from riser_ros.recording import message_definition, read_recording, type_description_hash

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv-noros"
CONFIG = ROOT / "config" / "riser.yaml"
PACKAGES = ("numpy", "scipy", "mcap", "zstandard", "PyYAML", "matplotlib", "rainflow", "numba")
SMALL = ["--set", "solver.n_elements=20", "--set", "solver.dt=0.002"]
SIM = ["--duration", "4", "--current", "0.8,30@1", "--flow", "0.0001@2", "--sample-rate",
       "25", "--quiet", "--record", "--name", "offline"]
ROS_MODULES = ("rclpy", "std_msgs", "geometry_msgs", "visualization_msgs", "rosgraph_msgs",
               "diagnostic_msgs", "builtin_interfaces", "ament_index_python", "mcap_ros2",
               "rosidl_runtime_py")


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{res.stdout}\n{res.stderr}"
    return res


@pytest.fixture(scope="session")
def noros():
    """(python, riser script, clean environment) of the ROS-free virtual environment."""
    pins = "\n".join(f"{p}=={metadata.version(p)}" for p in PACKAGES) + "\nwheel"  # to build
    python = VENV / "bin" / "python"
    stamp = VENV / ".installed"
    if not (python.exists() and stamp.is_file() and stamp.read_text() == pins):
        shutil.rmtree(VENV, ignore_errors=True)
        _run([sys.executable, "-m", "venv", VENV], timeout=120)
        _run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
              *pins.split()], timeout=900)
        stamp.write_text(pins)
    _run([python, "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
          "--no-deps", "--no-build-isolation", "--force-reinstall", ROOT], timeout=300)
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "AMENT_PREFIX_PATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env.update(MPLBACKEND="Agg", PATH=f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}")
    return python, VENV / "bin" / "riser", env


@pytest.fixture(scope="module")
def offline(noros, tmp_path_factory):
    """The five commands in the ROS-free environment: their JSON outputs and the run dir."""
    python, riser, env = noros
    work = tmp_path_factory.mktemp("noros")
    absent = _run([python, "-c", "import importlib.util as u, json; print(json.dumps("
                   f"[m for m in {ROS_MODULES!r} if u.find_spec(m)]))"], env=env, cwd=work)
    assert json.loads(absent.stdout) == [], "the ROS-free environment has ROS modules"
    out = {}
    for name, argv in (("modes", ["modes", CONFIG, *SMALL, "-n", "4"]),
                       ("static", ["static", CONFIG, *SMALL]),
                       ("sim", ["sim", CONFIG, *SMALL, *SIM, "--directory", work / "runs"]),
                       ("analyze", ["analyze", work / "runs" / "offline", "--out",
                                    work / "analysis", "--quiet"]),
                       ("replay", ["replay", work / "runs" / "offline"])):
        res = _run([riser, *argv, "--json"], env=env, cwd=work, timeout=300)
        out[name] = json.loads(res.stdout)
    return out, work / "runs" / "offline"


@pytest.fixture(scope="module")
def with_ros(tmp_path_factory):
    """The same sim recorded here, where ROS is installed."""
    d = tmp_path_factory.mktemp("ros")
    assert main(["sim", str(CONFIG), *SMALL, *SIM, "--directory", str(d)]) == 0
    return d / "offline"


def test_offline_commands_give_this_environments_figures(offline, capsys):
    out, _ = offline
    for name, argv in (("modes", ["modes", str(CONFIG), *SMALL, "-n", "4"]),
                       ("static", ["static", str(CONFIG), *SMALL])):
        assert main(argv + ["--json"]) == 0
        here = json.loads(capsys.readouterr().out)
        assert here == out[name], name      # the same numbers to the last digit
    assert len(out["modes"]["frequencies_hz"]) == 4
    assert out["sim"]["recording"].endswith("offline_0.mcap")
    assert out["replay"]["samples_compared"] > 90           # 4 s at 25 Hz
    for topic, diff in out["replay"]["max_abs_difference"].items():
        assert diff == 0.0, topic                            # replay is exact


def test_recording_without_ros_equals_the_one_with_ros(offline, with_ros):
    """Channels, schemas, type hashes, metadata records and every message's bytes."""
    _, run = offline

    def content(path):
        with open(next(path.glob("*.mcap")), "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            channels = {c.topic: (summary.schemas[c.schema_id].name, c.metadata)
                        for c in summary.channels.values()}
            schemas = {s.name: s.data.decode() for s in summary.schemas.values()}
            records = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        messages = [(m.topic, m.log_time_ns, m.publish_time_ns, bytes(m.message))
                    for m in read_recording(path)]
        return channels, schemas, records, messages

    a, b = content(run), content(with_ros)
    assert a[0] == b[0] and a[1] == b[1]
    assert a[2]["riser_ros"] == b[2]["riser_ros"]
    assert len(a[3]) == len(b[3]) > 0 and a[3] == b[3]
    for name, text in a[1].items():          # the shipped table = the installed files
        assert text == message_definition(name)
    for topic, (type_name, meta) in a[0].items():
        assert meta["topic_type_hash"] == type_description_hash(type_name), topic


def test_recording_without_ros_decodes_with_mcap_ros2_and_the_loader(offline, tmp_path,
                                                                     capsys):
    out, run = offline
    counts: dict[str, int] = {}
    with open(next(run.glob("*.mcap")), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/displacements":
                assert [d.label for d in msg.layout.dim] == ["node", "u_v_w"]
                assert len(msg.data) == 21 * 3
    n_s = out["replay"]["samples_compared"]
    assert counts["/displacements"] == counts["/riser_marker"] == counts["/clock"] == n_s
    ds = load_dataset(run, progress=False)
    assert ds.elevation_source == "node_elevations" and ds.recovery.complete
    assert ds.output("displacements").values.shape == (n_s, 21, 3)
    assert np.all(np.isfinite(ds.output("displacements").values))
    assert main(["analyze", str(run), "--out", str(tmp_path), "--quiet", "--no-plots",
                 "--json"]) == 0
    here = json.loads(capsys.readouterr().out)
    for key in ("max_displacement_m", "max_bending_moment_Nm", "max_stress_Pa"):
        assert here[key] == out["analyze"][key], key
    assert out["analyze"]["max_displacement_m"]["inline"] > 0
