#!/usr/bin/env python3
"""Cost of the live mode monitor (riser_ros.model.viv.monitor) at the node's output rate.

    python bench/bench_viv_monitor.py [--repeats 7] [--elements 100] [--window 10]

The Delta Flume riser (config/riser.yaml) in VIV at 0.6 m/s (dt = 0.5 ms) is run once for
window + 2 s, sampled at node.publish_rate (50 Hz); those samples are then fed to fresh
monitors. Prints the medians over the repeats of: the monitor's construction, which computes
the modes (once per run) [ms]; one sample added [us]; one update over a full window [ms] (5
per repeat, after a warm-up); the share of one core the monitor takes at 50 samples and
viv.monitor_rate updates per simulated second at real time [%]. numpy's BLAS threads matter
on a loaded machine: compare with OPENBLAS_NUM_THREADS=1.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a checkout
from riser_ros.model import Simulator, load_config  # noqa: E402
from riser_ros.model.viv.monitor import VivMonitor  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--elements", type=int, default=100)
    ap.add_argument("--window", type=float, default=10.0, help="viv.monitor_window [s]")
    args = ap.parse_args()
    cfg = load_config(ROOT / "config" / "riser.yaml",
                      [f"solver.n_elements={args.elements}", "solver.dt=0.0005",
                       "viv.enabled=true", "current.speed=0.6",
                       f"viv.monitor_window={args.window}"])
    rate = cfg.node.publish_rate
    sim = Simulator(cfg)
    every = int(round(1.0 / (rate * sim.dt)))
    samples = []
    for _ in range(int((args.window + 2.0) * rate) + 1):
        samples.append((sim.time, sim.displacements, sim.current))
        sim.step(every)
    VivMonitor(cfg, sim.riser).update(0.0, samples[0][2])   # warm up (scipy's first calls)
    build, add, update = [], [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        mon = VivMonitor(cfg, sim.riser)
        build.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for t, d, _ in samples:
            mon.add(t, d)
        add.append((time.perf_counter() - t0) / len(samples))
        t, _, c = samples[-1]
        for _ in range(5):
            t0 = time.perf_counter()
            state = mon.update(t, c)
            update.append(time.perf_counter() - t0)
    b, a, u = (statistics.median(x) for x in (build, add, update))
    share = rate * a + cfg.viv.monitor_rate * u
    print(f"{args.elements} elements, window {args.window:g} s ({state.samples} samples at "
          f"{rate:g} Hz), medians of {args.repeats}:")
    print(f"  construction (the modes) {b * 1e3:.1f} ms; add {a * 1e6:.2f} us per sample; "
          f"update {u * 1e3:.2f} ms (fastest {min(update) * 1e3:.2f} ms)")
    print(f"  at {rate:g} samples and {cfg.viv.monitor_rate:g} update per simulated second, "
          f"real time: {share * 100:.3f} % of one core")
    print(f"  last state: crossflow {state.row('crossflow')}, inline {state.row('inline')}")


if __name__ == "__main__":
    main()
