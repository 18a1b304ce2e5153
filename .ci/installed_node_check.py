"""Run riser_node and riser_scenario from a colcon install, as ``ros2 run`` would.

    python .ci/installed_node_check.py INSTALL_BASE

Called by .ci/colcon_route.sh after ``. INSTALL_BASE/setup.bash``. Starts
``INSTALL_BASE/riser_ros/lib/riser_ros/riser_node`` on the installed
``share/riser_ros/config/riser.yaml`` and ``riser_scenario`` on its default (installed)
scenario file, waits for the node's first five /displacements messages over DDS, stops both with
SIGINT and checks: both exit 0 with no traceback, the node imported the installed package
(not the checkout), the recording is complete (summary with messages, metadata.yaml) and the
installed ``riser`` analyses it (``ros2 run riser_ros riser analyze REC``). Exits 1 with a
one-line reason otherwise.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
from ros_domain import new_domain  # noqa: E402

#: Longest wait [s] for the node's first message: a hang detector, not a speed bound. The
#: install's compiled step kernel starts with a cold Numba cache (compiled on first use: tens
#: of seconds on a loaded 2-core machine), and imports alone took 9 s at a load of 10.
STARTUP_TIMEOUT = 240.0


def fail(why: str, *logs: Path) -> None:
    for log in logs:
        print(f"--- {log.name}\n{log.read_text()}", file=sys.stderr)
    print(f"colcon route: {why}", file=sys.stderr)
    sys.exit(1)


def first_messages(domain: int, timeout: float, count: int = 5) -> bool:
    """True once ``count`` /displacements messages arrive on ``domain`` within ``timeout``
    [s]."""
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    rclpy.init()
    got = []
    try:
        node = rclpy.create_node("colcon_route_check")
        node.create_subscription(Float64MultiArray, "displacements", got.append,
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        t_end = time.monotonic() + timeout
        while len(got) < count and time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.1)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return len(got) >= count


def main() -> int:
    install = Path(sys.argv[1]).resolve()
    pkg = install / "riser_ros"
    lib, share = pkg / "lib" / "riser_ros", pkg / "share" / "riser_ros"
    for exe in ("riser_node", "riser_scenario", "riser"):
        if not os.access(lib / exe, os.X_OK):
            fail(f"{lib / exe} is missing or not executable")
    for f in ("package.xml", "config/riser.yaml", "config/scenario.yaml",
              "launch/riser.launch.py"):
        if not (share / f).is_file():
            fail(f"{share / f} is missing")
    if str(pkg) not in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        fail(f"AMENT_PREFIX_PATH does not hold {pkg}: source {install}/setup.bash first")

    domain = new_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    where = subprocess.run([sys.executable, "-c", "import riser_ros; print(riser_ros.__file__)"],
                           env=env, cwd=tempfile.gettempdir(), capture_output=True, text=True)
    if not where.stdout.startswith(str(pkg)):
        fail(f"riser_ros imports from {where.stdout.strip() or where.stderr.strip()}, "
             f"not from {pkg}")
    with tempfile.TemporaryDirectory(prefix="colcon_route_") as tmp:
        tmp = Path(tmp)
        runs = tmp / "runs"
        logs = {name: tmp / f"{name}.log" for name in ("riser_node", "riser_scenario")}
        cmds = {"riser_node": [lib / "riser_node", "--ros-args", "--params-file",
                               share / "config" / "riser.yaml",
                               "-p", f"recording.directory:={runs}"],
                "riser_scenario": [lib / "riser_scenario"]}
        procs = {}
        for name, cmd in cmds.items():
            with logs[name].open("w") as out:
                procs[name] = subprocess.Popen([str(c) for c in cmd], env=env, cwd=tmp,
                                               stdout=out, stderr=subprocess.STDOUT)
        try:
            ok = first_messages(domain, STARTUP_TIMEOUT)
        finally:
            for proc in procs.values():
                if proc.poll() is None:
                    proc.send_signal(signal.SIGINT)
            codes = {}
            for name, proc in procs.items():
                try:
                    codes[name] = proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    codes[name] = f"hung, killed ({proc.wait()})"
        every = list(logs.values())
        if not ok:
            fail(f"not 5 /displacements messages within {STARTUP_TIMEOUT:g} s", *every)
        for name, code in codes.items():
            if code != 0:
                fail(f"{name} ended with {code} on SIGINT, not 0", *every)
            if "Traceback" in logs[name].read_text():
                fail(f"{name} printed a traceback", *every)
        scenario_log = logs["riser_scenario"].read_text()
        if str(share / "config" / "scenario.yaml") not in scenario_log:
            fail("riser_scenario did not default to the installed scenario file", *every)
        files = sorted(runs.glob("*/*.mcap"))
        if len(files) != 1 or not (files[0].parent / "metadata.yaml").is_file():
            fail(f"expected one recording with metadata.yaml in {runs}, found {files}", *every)
        from mcap.reader import make_reader
        with files[0].open("rb") as fh:
            summary = make_reader(fh).get_summary()
        # the elevations, then five topics a sample: at least the samples seen on DDS (the
        # last may be cut: the signal's context shutdown fails a publish mid-tick)
        if summary is None or summary.statistics is None or \
                summary.statistics.message_count < 1 + 5 * 4:
            fail(f"{files[0]} has no summary or lacks the samples published", *every)
        analysed = subprocess.run([str(lib / "riser"), "analyze", str(files[0].parent),
                                   "--no-plots", "--quiet", "--json"],
                                  env=env, cwd=tmp, capture_output=True, text=True)
        if analysed.returncode != 0:
            fail(f"installed riser analyze failed: {analysed.stderr.strip()[-400:]}")
        print(f"colcon route: riser_node and riser_scenario from {lib} ran on domain {domain}, "
              f"stopped cleanly; {summary.statistics.message_count} messages recorded, "
              f"analysed by the installed riser")
    return 0


if __name__ == "__main__":
    sys.exit(main())
