#!/usr/bin/env python3
"""Start-up benchmark: exec to the first step, and exit after a signal at any moment of it.

    python bench/bench_startup.py [--rounds 3] [--signal-steps 8]

Three entry points, as a user starts them:

- ``make run``: ``python -m riser_ros.ros.demo config/riser.yaml --scenario
  config/scenario.yaml`` (what the Makefile's run target starts after its reinstall, which
  is not timed);
- ``ros2 run``: the installed executable by path, ``<prefix>/lib/riser_ros/riser_node
  --ros-args --params-file config/riser.yaml`` (what ros2 run executes);
- ``riser sim``: ``<prefix>/bin/riser sim config/riser.yaml``.

The first step: for the node, the log time of the first displacements in its recording (the
tick's ROS time, the wall clock; the first output at a subscriber of this process, DDS
discovery included, is printed beside it); for riser sim, its first progress line (printed
at sample 0, just before the first step). A first start after a
fresh install is a start on an empty Numba cache (``NUMBA_CACHE_DIR`` a new directory: the
kernel's cache then lives there); later starts use the installed cache (warm it first with
``riser compile``). References, timed in the same run, interleaved: for the first start, the
compile it no longer waits for (``riser compile`` on an empty cache: what a first start took
before); for later starts, a bare interpreter importing NumPy, SciPy's sparse module and Numba
(the floor any start pays). The signal rows send SIGINT and SIGTERM (alternately) at
``--signal-steps`` instants from 0.05 s to past the first step and time the exit (waitpid);
the reference is a sleeping interpreter's exit on the same signal. Medians; the machine is
shared, so read the ratios first. The last lines are a table ready to paste into docs/performance.md.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "test"))
from ros_domain import new_domain  # noqa: E402

from riser_ros.model.solver.kernel_cache import end_compiles  # noqa: E402

CONFIG = REPO / "config" / "riser.yaml"
SCENARIO = REPO / "config" / "scenario.yaml"
PREFIX = Path(sys.prefix)
FLOOR = "import numpy, scipy.sparse, numba"


def command(entry: str, runs: Path) -> list[str]:
    if entry == "make run":
        return [sys.executable, "-m", "riser_ros.ros.demo", str(CONFIG), "--scenario",
                str(SCENARIO)]
    if entry == "ros2 run":
        return [str(PREFIX / "lib" / "riser_ros" / "riser_node"), "--ros-args",
                "--params-file", str(CONFIG), "-p", f"recording.directory:={runs}"]
    return [str(PREFIX / "bin" / "riser"), "sim", str(CONFIG), "--duration", "600",
            "--directory", str(runs)]


class FirstOutput:
    """A subscriber to ``displacements`` on its own domain: when the first message came."""

    def __init__(self, domain: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Float64MultiArray
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("bench_startup_probe", context=self.ctx)
        self.t: float | None = None
        self.node.create_subscription(
            Float64MultiArray, "displacements", self._on, QoSProfile(
                depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.exe = SingleThreadedExecutor(context=self.ctx)
        self.exe.add_node(self.node)

    def _on(self, msg) -> None:
        if self.t is None:
            self.t = time.monotonic()

    def wait(self, proc: subprocess.Popen, timeout: float) -> float | None:
        end = time.monotonic() + timeout
        while self.t is None and proc.poll() is None and time.monotonic() < end:
            self.exe.spin_once(timeout_sec=0.005)
        return self.t

    def close(self) -> None:
        self.node.destroy_node()
        self.ctx.try_shutdown()


def env_for(domain: int, cache: Path | None) -> dict[str, str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    return env


def _first_tick_ns(work: Path) -> int:
    """Log time of the first displacements a node recorded under ``work`` [ns] (the tick's
    ROS time: the wall clock)."""
    from mcap.reader import make_reader
    files = sorted(work.rglob("*_0.mcap"))
    if not files:
        raise SystemExit(f"no recording under {work}")
    with files[0].open("rb") as fh:
        return min(m.log_time for _, ch, m in make_reader(fh).iter_messages()
                   if ch.topic.endswith("/displacements"))


def to_first_step(entry: str, cache: Path | None, work: Path) -> tuple[float, float]:
    """(seconds from exec to the first step of ``entry``, to its first output at a
    subscriber) [s] (riser sim: its first progress line, both)."""
    domain = new_domain()
    runs = work / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    log = work / "stderr.log"
    probe = FirstOutput(domain) if entry != "riser sim" else None
    t0, wall0 = time.monotonic(), time.time_ns()
    proc = subprocess.Popen(command(entry, runs), env=env_for(domain, cache), cwd=work,
                            stdout=subprocess.DEVNULL, stderr=log.open("w"),
                            start_new_session=True)
    try:
        if probe is not None:
            t = probe.wait(proc, 120.0)
        else:
            t = None
            while proc.poll() is None and time.monotonic() - t0 < 120.0:
                if "riser sim [" in log.read_text():
                    t = time.monotonic()
                    break
                time.sleep(0.002)
        if t is None:
            raise SystemExit(f"{entry} did not start:\n{log.read_text()}")
    finally:
        if probe is not None:
            probe.close()
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    if probe is None:
        return t - t0, t - t0
    return (_first_tick_ns(work) - wall0) * 1e-9, t - t0


def timed(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.monotonic()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.monotonic() - t0


def exit_after(entry: str, delay: float, sig: int, work: Path) -> tuple[float, int]:
    """(seconds from the signal to the exit [s], exit status) of ``entry`` signalled
    ``delay`` [s] after exec (warm cache)."""
    domain = new_domain()
    runs = work / "runs"
    runs.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen(command(entry, runs), env=env_for(domain, None), cwd=work,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    time.sleep(delay)
    t = time.monotonic()
    proc.send_signal(sig)
    proc.wait(timeout=30)
    return time.monotonic() - t, proc.returncode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3, help="interleaved rounds (medians)")
    ap.add_argument("--signal-steps", type=int, default=8, help="signal instants per entry")
    args = ap.parse_args()
    entries = ("make run", "ros2 run", "riser sim")
    first = {e: [] for e in entries}
    later = {e: [] for e in entries}
    seen = {e: [] for e in entries}     # later starts: the first output at a subscriber
    compile_ref, floor_ref = [], []
    with tempfile.TemporaryDirectory(prefix="riser_bench_start_") as tmp:
        root = Path(tmp)
        subprocess.run([str(PREFIX / "bin" / "riser"), "compile", str(CONFIG)], check=True,
                       stdout=subprocess.DEVNULL)        # the installed cache: warm
        for r in range(args.rounds):
            for e in entries:
                cache = root / f"cache_{r}_{e.replace(' ', '_')}"
                cache.mkdir()
                try:
                    first[e].append(to_first_step(e, cache, root / f"first_{r}_{e[:4]}")[0])
                finally:
                    end_compiles(cache)
                    shutil.rmtree(cache, ignore_errors=True)
                step, output = to_first_step(e, None, root / f"later_{r}_{e[:4]}")
                later[e].append(step)
                seen[e].append(output)
                floor_ref.append(timed([sys.executable, "-c", FLOOR], os.environ.copy()))
            cache = root / f"cache_ref_{r}"
            compile_ref.append(timed([str(PREFIX / "bin" / "riser"), "compile", str(CONFIG)],
                                     dict(os.environ, NUMBA_CACHE_DIR=str(cache))))
            shutil.rmtree(cache, ignore_errors=True)
        exits: dict[str, list[tuple[float, float, int, int]]] = {}
        ref_exit = []
        for e in ("ros2 run", "riser sim"):
            reach = statistics.median(later[e]) + 0.5
            exits[e] = []
            for k in range(args.signal_steps):
                delay = 0.05 + k * (reach - 0.05) / max(args.signal_steps - 1, 1)
                sig = (signal.SIGINT, signal.SIGTERM)[k % 2]
                took, status = exit_after(e, delay, sig, root / f"sig_{e[:4]}_{k}")
                exits[e].append((delay, took, sig, status))
                sleeper = subprocess.Popen([sys.executable, "-c",
                                            "import time; time.sleep(60)"],
                                           stderr=subprocess.DEVNULL)
                time.sleep(delay)
                t = time.monotonic()
                sleeper.send_signal(sig)
                sleeper.wait()
                ref_exit.append(time.monotonic() - t)
    med = statistics.median
    print(f"start-up, {args.rounds} interleaved rounds (medians) [s]")
    print(f"  compile on an empty cache (riser compile, the old first start's wait): "
          f"{med(compile_ref):.2f} s; bare interpreter, `{FLOOR}`: {med(floor_ref):.2f} s")
    for e in entries:
        print(f"  {e:9s}  first start (empty cache) {med(first[e]):5.2f} s   later starts "
              f"{med(later[e]):5.2f} s  (x {med(later[e]) / med(floor_ref):.2f} the bare "
              f"imports; first output at a subscriber {med(seen[e]):.2f} s)")
    print("signal at a moment of the start, time to exit [s] (instant, signal, status)")
    for e, rows in exits.items():
        print(f"  {e:9s}  " + ", ".join(f"{d:.2f} {signal.Signals(s).name[3:]} {took:.2f} "
                                       f"({st})" for d, took, s, st in rows))
    worst = {e: max(r[1] for r in rows) for e, rows in exits.items()}
    print("\n| figure | reference, same run | measured | target |")
    print("| --- | --- | --- | --- |")
    print(f"| first start after a fresh install to the first step (make run / ros2 run / "
          f"riser sim) | {med(compile_ref):.1f} s (the compile a start waited for before) | "
          + " / ".join(f"{med(first[e]):.2f} s" for e in entries) + " | <= 2 s |")
    print(f"| later starts (make run / ros2 run / riser sim) | {med(floor_ref):.2f} s "
          f"(bare imports) | " + " / ".join(f"{med(later[e]):.2f} s" for e in entries)
          + " | <= 1 s |")
    print(f"| Ctrl-C / SIGTERM from exec to the first step, to exit (worst of "
          f"{args.signal_steps}; ros2 run / riser sim) | {max(ref_exit):.2f} s (a sleeping "
          f"interpreter) | " + " / ".join(f"{worst[e]:.2f} s" for e in exits) + " | <= 1 s |")


if __name__ == "__main__":
    main()
