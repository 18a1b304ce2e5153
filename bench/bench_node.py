"""Benchmark riser_node over real DDS (prints figures; not a test).

    python bench/bench_node.py [--duration 60] [--fast-duration 10] [--config config/riser.yaml]

Phase 1 runs the node at real time (realtime_factor 1, 50 Hz publishing, dt = 1 ms, the default
config) for ``--duration`` seconds. Over the first two thirds: the achieved real-time factor
(simulated time over wall time, from /diagnostics), the publish-period jitter at a subscriber
(p50 and p99 of |inter-arrival time - 20 ms|), the node's CPU share (utime + stime from
/proc/<pid>/stat of the node and its recording process over wall time, in % of one core) and the node's step-time statistics. Over the
last third: the latency from a current message to the first output reflecting it: the riser
is reset to its static state under an x current (where v = 0 exactly), then a current with a
small y component is published, and the first displacements message with v != 0 is timed.
Phase 2 runs at realtime_factor 0 for ``--fast-duration`` seconds and reports how many times
faster than real time the node runs with publishing on. Phase 3 measures the node's CPU share
(its recording process included) with recording on and off, with the recording in its own
process and in a writer thread, with the events executor (the default) and the
single-threaded one (recording on: the CPU target's row, printed last as a table row), and
with live fatigue on and off (the default config, and with VIV at 0.6 m/s), in
``--rounds`` interleaved pairs of ``--record-duration`` seconds each.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "test"))
from ros_domain import new_domain  # noqa: E402  (a domain id no other process holds or uses)

PERIOD = 0.02  # [s] at 50 Hz


def start_node(domain: int, config: Path, params: dict[str, str]) -> subprocess.Popen:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    cmd = [sys.executable, "-m", "riser_ros.ros.node", "--ros-args", "--params-file", str(config)]
    params = {"recording.directory": tempfile.mkdtemp(prefix="riser_bench_runs_"), **params}
    for k, v in params.items():
        cmd += ["-p", f"{k}:={v}"]
    return subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


BASELINE = """
import sys, time
dur = float(sys.argv[1]); t = time.monotonic(); end = t + dur; out = []
while t < end:
    time.sleep(0.02); n = time.monotonic(); out.append(abs(n - t - 0.02)); t = n
out.sort(); print(out[len(out) // 2] * 1e3, out[int(0.99 * (len(out) - 1))] * 1e3)
"""


def baseline_jitter(duration: float) -> subprocess.Popen:
    """A plain time.sleep(20 ms) loop in its own process: the machine's own timer jitter
    (p50, p99 of |interval - 20 ms| [ms] on its stdout)."""
    return subprocess.Popen([sys.executable, "-c", BASELINE, str(duration)],
                            stdout=subprocess.PIPE, text=True)


def cpu_seconds(pid: int) -> float:
    """utime + stime of a process and of its live child processes (the recording's, with
    recording.writer: process) [s] from /proc/<pid>/stat."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    total = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            children = (task / "children").read_text().split()
        except OSError:
            continue
        for child in children:
            try:
                total += cpu_seconds(int(child))
            except OSError:
                pass            # it ended in between
    return total


class Probe:
    """The benchmark's client node: displacements, diagnostics, current, reset."""

    def __init__(self, domain: int) -> None:
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = Node("riser_bench", context=self.ctx)
        self.exe = SingleThreadedExecutor(context=self.ctx)
        self.exe.add_node(self.node)
        self.disp: list[tuple[float, np.ndarray]] = []
        self.diag: list[tuple[float, dict]] = []
        self.node.create_subscription(Float64MultiArray, "displacements", self._on_disp,
                                      QoSProfile(depth=100))
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 10)
        self.current = self.node.create_publisher(Vector3Stamped, "current", 10)
        self.reset = self.node.create_client(Trigger, "/riser_node/reset")

    def _on_disp(self, msg) -> None:
        self.disp.append((time.monotonic(), np.asarray(msg.data).reshape(-1, 3)))

    def _on_diag(self, msg) -> None:
        self.diag.append((time.monotonic(), {kv.key: kv.value for kv in msg.status[0].values}))

    def spin(self, seconds: float, until=None) -> bool:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            if until is not None and until():
                return True
            self.exe.spin_once(timeout_sec=0.001)
        return until() if until is not None else True

    def send_current(self, x: float, y: float) -> float:
        msg = Vector3Stamped()
        msg.vector.x, msg.vector.y = x, y
        t = time.monotonic()
        self.current.publish(msg)
        return t

    def call_reset(self) -> bool:
        fut = self.reset.call_async(Trigger.Request())
        return self.spin(3.0, fut.done)

    def close(self) -> None:
        self.exe.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def sim_rate(diag: list[tuple[float, dict]], t0: float, t1: float) -> float:
    """Simulated over wall time between the first and last diagnostics in [t0, t1]."""
    window = [(t, float(d["simulated time [s]"])) for t, d in diag if t0 <= t <= t1]
    if len(window) < 2:
        return float("nan")
    (ta, sa), (tb, sb) = window[0], window[-1]
    return (sb - sa) / (tb - ta)


def latency_probes(probe: Probe, until: float) -> list[float]:
    """Current -> first reflecting output [s], repeated until wall time ``until``."""
    out = []
    while time.monotonic() < until - 1.0:
        probe.send_current(0.5, 0.0)
        probe.spin(0.2)
        if not probe.call_reset():
            continue
        k = len(probe.disp)
        if not probe.spin(1.0, lambda: len(probe.disp) > k + 2
                          and not probe.disp[-1][1][:, 1].any()):
            continue
        probe.spin(random.uniform(0.0, PERIOD))   # send at a random phase of the timer
        k = len(probe.disp)
        t_send = probe.send_current(0.5, 0.05)
        if probe.spin(2.0, lambda: any(d[:, 1].any() for _, d in probe.disp[k:])):
            t_out = next(t for t, d in probe.disp[k:] if d[:, 1].any())
            out.append(t_out - t_send)
        probe.spin(0.3)
    return out


def run_realtime(config: Path, duration: float) -> dict:
    domain = new_domain()
    proc = start_node(domain, config, {"node.realtime_factor": "1.0",
                                       "node.publish_rate": "50.0", "solver.dt": "0.001"})
    probe = Probe(domain)
    try:
        if not probe.spin(30.0, lambda: len(probe.disp) > 10 and len(probe.diag) > 1):
            raise RuntimeError("the node did not start publishing")
        t0, cpu0 = time.monotonic(), cpu_seconds(proc.pid)
        t_mid = t0 + duration * 2.0 / 3.0
        base = baseline_jitter(t_mid - t0)
        probe.spin(t_mid - time.monotonic())
        t1, cpu1 = time.monotonic(), cpu_seconds(proc.pid)
        base_p50, base_p99 = (float(v) for v in base.communicate(timeout=30)[0].split())
        latencies = latency_probes(probe, t0 + duration)
    finally:
        probe.close()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    arrivals = np.array([t for t, _ in probe.disp if t0 <= t <= t1])
    dev = np.abs(np.diff(arrivals) - PERIOD) * 1e3
    d_last = [d for t, d in probe.diag if t0 <= t <= t1]
    lat = np.array(latencies) * 1e3
    return {
        "duration_s": t1 - t0,
        "realtime_factor": sim_rate(probe.diag, t0, t1),
        "jitter_p50_ms": float(np.percentile(dev, 50)),
        "jitter_p99_ms": float(np.percentile(dev, 99)),
        "messages": int(arrivals.size),
        "expected_messages": int(round((t1 - t0) / PERIOD)),
        "baseline_sleep_jitter_p50_ms": base_p50, "baseline_sleep_jitter_p99_ms": base_p99,
        "node_tick_interval_max_ms": max((float(d["longest interval between ticks [ms]"])
                                          for d in d_last), default=float("nan")),
        "cpu_percent_of_one_core": 100.0 * (cpu1 - cpu0) / (t1 - t0),
        "step_time_p50_us": float(np.median([float(d["step time p50 [us]"]) for d in d_last])),
        "step_time_p99_us": float(np.median([float(d["step time p99 [us]"]) for d in d_last])),
        "overrun_steps": int(d_last[-1]["overrun steps total"]) if d_last else -1,
        "latency_samples": int(lat.size),
        "latency_mean_ms": float(lat.mean()) if lat.size else float("nan"),
        "latency_p50_ms": float(np.percentile(lat, 50)) if lat.size else float("nan"),
        "latency_max_ms": float(lat.max()) if lat.size else float("nan"),
    }


def run_fast(config: Path, duration: float) -> dict:
    domain = new_domain()
    proc = start_node(domain, config, {"node.realtime_factor": "0.0",
                                       "node.publish_rate": "50.0"})
    probe = Probe(domain)
    try:
        if not probe.spin(30.0, lambda: len(probe.diag) > 1):
            raise RuntimeError("the node did not start publishing")
        t0, k0 = time.monotonic(), len(probe.disp)
        probe.spin(duration)
        t1 = time.monotonic()
    finally:
        probe.close()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    return {"duration_s": t1 - t0, "times_real_time": sim_rate(probe.diag, t0, t1),
            "messages_per_s_at_subscriber": (len(probe.disp) - k0) / (t1 - t0)}


def cpu_on_off(config: Path, duration: float, key: str, rounds: int = 1,
               extra: dict[str, str] | None = None,
               values: tuple[str, str] = ("true", "false")) -> dict:
    """The node's CPU share at 50 Hz, real time, with parameter ``key`` at values[0] ("on")
    and values[1] ("off") [% of one core]: ``rounds`` interleaved pairs of runs of
    ``duration`` [s]; medians."""
    runs: dict[str, list[float]] = {v: [] for v in values}
    for _ in range(rounds):
        for value in values:
            domain = new_domain()
            proc = start_node(domain, config, {"node.realtime_factor": "1.0",
                                               "node.publish_rate": "50.0", key: value,
                                               **(extra or {})})
            probe = Probe(domain)
            try:
                if not probe.spin(30.0, lambda: len(probe.disp) > 10):
                    raise RuntimeError("the node did not start publishing")
                probe.spin(5.0)   # past start-up (VIV grows, first fatigue updates)
                t0, cpu0 = time.monotonic(), cpu_seconds(proc.pid)
                probe.spin(duration)
                t1, cpu1 = time.monotonic(), cpu_seconds(proc.pid)
            finally:
                probe.close()
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=10)
            runs[value].append(100.0 * (cpu1 - cpu0) / (t1 - t0))
    on, off = values
    return {"on": float(np.median(runs[on])), "off": float(np.median(runs[off])),
            "runs_on": runs[on], "runs_off": runs[off]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="real-time phase [s]")
    ap.add_argument("--fast-duration", type=float, default=10.0,
                    help="realtime_factor 0 phase [s]")
    ap.add_argument("--config", type=Path, default=REPO / "config" / "riser.yaml")
    ap.add_argument("--record-duration", type=float, default=20.0,
                    help="each of the recording and fatigue on/off phases [s]")
    ap.add_argument("--rounds", type=int, default=2,
                    help="interleaved on/off pairs per switch (medians are printed)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = ap.parse_args(argv)
    rt = run_realtime(args.config, args.duration)
    fast = run_fast(args.config, args.fast_duration)
    d, k = args.record_duration, args.rounds
    rec = cpu_on_off(args.config, d, "recording.enabled", k)
    writer = cpu_on_off(args.config, d, "recording.writer", k, values=("process", "thread"))
    executor = cpu_on_off(args.config, d, "node.executor", k,
                          values=("events", "single_threaded"))   # the default: recording on
    fat = cpu_on_off(args.config, d, "fatigue.enabled", k)
    fat_viv = cpu_on_off(args.config, d, "fatigue.enabled", k,
                         {"viv.enabled": "true", "current.speed": "0.6"})
    if args.json:
        print(json.dumps({"realtime": rt, "as_fast_as_possible": fast, "recording": rec,
                          "recording_writer": writer, "executor": executor,
                          "fatigue": fat, "fatigue_viv": fat_viv}, indent=2))
        return 0
    print(f"real time, 50 Hz, dt = 1 ms, {args.config.name} ({rt['duration_s']:.1f} s measured)")
    print(f"  achieved real-time factor      {rt['realtime_factor']:.4f}")
    print(f"  publish jitter |dt - 20 ms|    p50 {rt['jitter_p50_ms']:.3f} ms, "
          f"p99 {rt['jitter_p99_ms']:.3f} ms over {rt['messages']} messages "
          f"({rt['expected_messages']} periods)")
    print(f"  machine baseline (sleep loop)  p50 {rt['baseline_sleep_jitter_p50_ms']:.3f} ms, "
          f"p99 {rt['baseline_sleep_jitter_p99_ms']:.3f} ms; node's longest tick interval "
          f"{rt['node_tick_interval_max_ms']:.1f} ms")
    print(f"  node CPU                       {rt['cpu_percent_of_one_core']:.1f} % of one core")
    print(f"  step time (node)               p50 {rt['step_time_p50_us']:.1f} us, "
          f"p99 {rt['step_time_p99_us']:.1f} us; overrun steps {rt['overrun_steps']}")
    print(f"  current -> first output        mean {rt['latency_mean_ms']:.1f} ms, p50 "
          f"{rt['latency_p50_ms']:.1f} ms, max {rt['latency_max_ms']:.1f} ms "
          f"({rt['latency_samples']} samples)")
    print(f"as fast as possible, publishing on ({fast['duration_s']:.1f} s)")
    print(f"  times faster than real time    {fast['times_real_time']:.1f}")
    print(f"  displacements at a subscriber  {fast['messages_per_s_at_subscriber']:.0f} /s")
    print(f"switches at 50 Hz, real time ({d:.0f} s each, median of {k} interleaved pairs)")
    for label, r in (("recording on / off", rec),
                     ("recording process / thread", writer),
                     ("executor events / single", executor),
                     ("live fatigue on / off", fat),
                     ("fatigue on / off, VIV 0.6 m/s", fat_viv)):
        print(f"  node CPU, {label:<30} {r['on']:.1f} % / {r['off']:.1f} % of one core "
              f"(x {r['on'] / r['off']:.3f})")
    print("\n| figure | reference, same run | measured | target |")
    print("| --- | --- | --- | --- |")
    print(f"| node at 50 Hz, default config, recording on, CPU of node + recorder | "
          f"{executor['off']:.1f} % (node.executor: single_threaded) | {executor['on']:.1f} % "
          f"(x {executor['on'] / executor['off']:.2f}) | <= 8 % of one core |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
