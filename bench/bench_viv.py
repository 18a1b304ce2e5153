#!/usr/bin/env python3
"""VIV benchmark: the cost of a step with VIV against the same step without.

    python bench/bench_viv.py [--repeats 9] [--steps 10000] [--speed 0.5]

The Delta Flume riser (config/riser.yaml: lower 45 % in the current, the top spring off so
that only VIV differs), 100 elements, dt = 0.5 ms, both kernels (compiled first): no VIV; the
synchronisation model with the default set (config/riser.yaml's), with the generic set and
Chaplin's drag amplification, with the C_v table of thorsen2016; the Facchinetti wake
oscillator. All time the public ``Simulator.step`` (VIV is a load hook of it), interleaved
round-robin so that a change in the machine's load affects every case alike. Prints the median
steps per second, microseconds per step, the real-time factor and the cost ratio to the step
without VIV (target: at most 1.4 with the compiled kernel).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a checkout
from riser_ros.model import Simulator, load_config  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DT = 0.0005
N_ELEMENTS = 100
CASES = [("no VIV", ["viv.enabled=false"]),
         ("synchronisation (default set)", []),
         ("synchronisation generic + chaplin", ["viv.coefficients=generic",
                                                "viv.drag_amplification=chaplin"]),
         ("synchronisation thorsen2016 table", ["viv.coefficients=thorsen2016"]),
         ("facchinetti", ["viv.model=facchinetti", "viv.drag_amplification=none"])]


def simulator(overrides: list[str]) -> Simulator:
    cfg = load_config(ROOT / "config" / "riser.yaml",
                      [f"solver.n_elements={N_ELEMENTS}", f"solver.dt={DT}",
                       "riser.top_spring=0.0", *overrides])
    sim = Simulator(cfg)
    sim.step(2000)  # warm up, and past the start of the response
    return sim


def rates(sims: list[Simulator], steps: int, repeats: int) -> list[float]:
    """Median steps per CPU second [1/s] of each simulator (the thread's CPU time, so that the
    time the machine gives other processes does not count), the repeats interleaved
    round-robin."""
    samples: list[list[float]] = [[] for _ in sims]
    for _ in range(repeats):
        for sim, out in zip(sims, samples):
            t0 = time.thread_time()      # CPU time: a loaded machine's waits excluded
            sim.step(steps)
            out.append(steps / (time.thread_time() - t0))
    return [statistics.median(s) for s in samples]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--speed", type=float, default=0.5, help="current speed [m/s]")
    a = ap.parse_args()
    print(f"Delta Flume riser, {N_ELEMENTS} elements, dt = {DT * 1e3:g} ms, current "
          f"{a.speed} m/s over the lower 45 %; median of {a.repeats} interleaved runs")
    for kernel, steps in (("compiled", a.steps), ("numpy", max(a.steps // 10, 200))):
        sims = [simulator([f"current.speed={a.speed}", f"solver.kernel={kernel}", *ov])
                for _, ov in CASES]
        measured = rates(sims, steps, a.repeats)
        print(f" {kernel} kernel ({steps} steps a run):")
        for (name, _), r in zip(CASES, measured):
            print(f"  {name:34s} {r:10.0f} steps/s  {1e6 / r:6.1f} us/step  real-time "
                  f"x{r * DT:6.1f}  cost x{measured[0] / r:4.2f} of no VIV")


if __name__ == "__main__":
    main()
