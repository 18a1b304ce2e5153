"""``make run``: riser_node and riser_scenario on a config, with a one-line live status.

    python -m riser_ros.ros.demo [CONFIG] [--scenario FILE] [--duration S]

Starts both executables as child processes (what ``ros2 launch riser_ros riser.launch.py``
does on a full ROS install), subscribes to the node's outputs and prints one status line:
simulated time, achieved real-time factor, largest horizontal displacement and bending
moment. Ctrl-C (or the end of ``--duration``) stops both with SIGINT, which finishes the
recording; its path is printed at the end.

Ctrl-C is how the demo is stopped, so at any moment (even while Python still imports) it ends
quietly with status 0 when nothing failed, 1 when a child failed by itself: under ``make run``
make then reports no error (a non-zero status would print ``make: *** [run] Error 130``), and
make's own exit status is still that of an interrupt (130) for the shell.
"""

from __future__ import annotations

if __name__ == "__main__":  # run as a program: Ctrl-C during the imports ends it quietly
    from . import startup
    startup.early_exit_status = 0  # with status 0, as at any other moment (see main())

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from . import shutdown

ROOT = Path(__file__).resolve().parents[1]


class StatusLine:
    """The latest outputs and diagnostics of riser_node, shown on one console line."""

    def __init__(self) -> None:
        self.max_u = self.max_m = self.t = float("nan")
        self.values: dict[str, str] = {}
        self.samples = 0

    def on_disp(self, msg: Float64MultiArray) -> None:
        d = np.asarray(msg.data).reshape(-1, 3)
        self.max_u = float(np.hypot(d[:, 0], d[:, 1]).max())
        self.samples += 1

    def on_moment(self, msg: Float64MultiArray) -> None:
        mm = np.asarray(msg.data).reshape(-1, 2)
        self.max_m = float(np.hypot(mm[:, 0], mm[:, 1]).max())

    def on_clock(self, msg: Clock) -> None:
        self.t = msg.clock.sec + 1e-9 * msg.clock.nanosec

    def on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name.startswith("riser_node"):
                self.values = {kv.key: kv.value for kv in st.values}

    def text(self) -> str:
        v = self.values
        t = self.t if self.t == self.t else float(v.get("simulated time [s]", "nan"))
        rtf = float(v.get("realtime factor achieved", "nan"))
        return (f"\r  t = {t:8.2f} s  real-time factor {rtf:5.2f}  "
                f"max|u,v| = {self.max_u * 1e3:8.2f} mm  max|M| = {self.max_m:7.3f} N m  "
                f"flow {float(v.get('flow rate [m^3/s]', 'nan')):.2e} m^3/s ")


#: Exit statuses of a child stopped by the user: 0 once running, 128 + signal during its
#: start-up (:mod:`riser_ros.ros.shutdown`), killed by the signal (Popen's -signal) inside
#: Python's own start-up, before any of the package's code could handle it.
STOPPED = {0, 128 + signal.SIGINT, 128 + signal.SIGTERM, -signal.SIGINT, -signal.SIGTERM}


def spawn(cmd: list[str], **kwargs) -> subprocess.Popen:
    """``Popen(cmd)`` with SIGINT and SIGTERM blocked in the child until its
    :mod:`riser_ros.ros.startup` takes them: a Ctrl-C while the child's Python starts up (before
    any of the package's code runs) then waits for that handler instead of printing Python's
    traceback. (The mask of the calling thread is inherited through fork and exec.)"""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, shutdown.STOP_SIGNALS)
    try:
        return subprocess.Popen(cmd, **kwargs)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def main(argv: list[str] | None = None) -> int:
    """0 when Ctrl-C, SIGTERM or the end of ``--duration`` stopped it and both children
    stopped cleanly, 1 when a child failed (a bad configuration, say)."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config", nargs="?", default=str(ROOT / "config" / "riser.yaml"))
    ap.add_argument("--scenario", default=str(ROOT / "config" / "scenario.yaml"))
    ap.add_argument("--duration", type=float, default=0.0,
                    help="stop after this many wall seconds (0: until Ctrl-C)")
    args = ap.parse_args(argv)
    env = dict(os.environ)
    py = sys.executable
    stop = shutdown.init()  # a signal from here on is noted, and ends the loop below
    procs: list[subprocess.Popen] = []
    status = StatusLine()
    mon = None
    try:
        procs.append(spawn([py, "-m", "riser_ros.ros.scenario", "--ros-args", "-p",
                            f"scenario_file:={args.scenario}"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        node = spawn([py, "-m", "riser_ros.ros.node", "--ros-args", "--params-file",
                      args.config], env=env)
        procs.append(node)
        mon = rclpy.create_node("riser_status")
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        mon.create_subscription(Float64MultiArray, "displacements", status.on_disp, qos)
        mon.create_subscription(Float64MultiArray, "bending_moments", status.on_moment, qos)
        mon.create_subscription(DiagnosticArray, "/diagnostics", status.on_diag, qos)
        mon.create_subscription(Clock, "/clock", status.on_clock, qos)
        exe = SingleThreadedExecutor()
        exe.add_node(mon)
        if stop.signum is None:
            print(f"riser_node + riser_scenario on {args.config} (Ctrl-C stops both)")
        t_end = time.monotonic() + args.duration if args.duration > 0 else float("inf")
        last = 0.0
        shutdown.install_rclpy_handlers()  # from here on Ctrl-C shuts the context down
        while (stop.signum is None and mon.context.ok() and time.monotonic() < t_end
               and node.poll() is None):
            exe.spin_once(timeout_sec=0.1)
            if time.monotonic() - last > 0.25 and status.values:
                sys.stdout.write(status.text())
                sys.stdout.flush()
                last = time.monotonic()
        exe.shutdown()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        shutdown.ignore_signals()  # a second Ctrl-C must not cut the children's shutdown short
        sys.stdout.write("\n")
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        codes = []
        for proc in procs:
            try:
                codes.append(proc.wait(timeout=10))
            except subprocess.TimeoutExpired:
                proc.kill()
                codes.append(proc.wait())
        shutdown.finish(mon)
    recording = status.values.get("recording", "")
    if recording.startswith("recording "):
        path = recording[len("recording "):].split(":", 1)[0]
        print(f"recording: {path}")
        riser = Path(sys.executable).parent / "riser"
        cmd = os.path.relpath(riser) if riser.exists() else "riser"
        print(f"  analyse it with: {cmd} analyze {Path(path).parent}")
    elif recording:
        print(f"recording: {recording}")
    failed = [c for c in codes if c not in STOPPED]
    if failed:
        print(f"riser_node or riser_scenario failed (exit status {failed[0]})", file=sys.stderr)
    return 1 if failed else 0

if __name__ == "__main__":
    startup.exit_now(main())   # (Python's finalization skipped: nothing left for it)
