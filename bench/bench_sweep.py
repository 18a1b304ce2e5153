"""Benchmark of ``riser sweep`` on Dask distributed: speed-up, overhead per case, memory.

    python bench/bench_sweep.py [--cases 16] [--duration 60] [--repeat 1]

A product sweep of ``--cases`` current speeds (0.2 .. 0.8 m/s) on the settings of
config/sweep.yaml (Delta Flume riser, VIV, 60 elements, dt = 0.5 ms), ``--duration`` simulated
seconds each, run on a LocalCluster of 1 worker and of 2 workers (interleaved, ``--repeat``
times). Prints:

- the wall time of each sweep [s] and the speed-up 1 worker / 2 workers (target >= 1.8 on a
  2-core machine);
- the overhead per case: the time from the first submission to the last result of a
  1-worker sweep of ``--cases`` short cases (``--overhead-duration``), per case, less the
  mean time of the same cases run in this process with no Dask, interleaved
  ``--overhead-repeat`` times [s] (target <= 0.3 s; the cluster's start-up, a few seconds
  once per sweep, is printed apart);
- each worker's peak resident memory [MiB].

Wall-clock figures move with the load of the machine (other processes on these cores): quote
medians and the ratios of interleaved runs.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from riser_ros.sweep import run_sweep, sweep_from_dict
from riser_ros.sweep.case import case_task, run_case
from riser_ros.sweep.engine import case_configs

ROOT = Path(__file__).resolve().parent.parent


def _sweep(cases: int, duration: float):
    return sweep_from_dict({
        "base": str(ROOT / "config" / "riser.yaml"), "duration": duration, "transient": 20.0,
        "set": {"viv.enabled": True, "solver.n_elements": 60, "solver.dt": 0.0005},
        "product": {"current.speed": [round(float(v), 4)
                                      for v in np.linspace(0.2, 0.8, cases)]}})


def _bare(sweep) -> list[float]:
    """Each case of ``sweep`` run in this process with no Dask: the times [s]."""
    times = []
    for case, (cfg, err, key) in zip(sweep.cases, case_configs(sweep)):
        assert err is None, err
        t0 = time.perf_counter()
        res = run_case(case_task(case.index, case.name, key, cfg, sweep.duration,
                                 sweep.sample_rate))
        assert res["status"] == "ok", res["error"]
        times.append(time.perf_counter() - t0)
    return times


def _sweep_run(sweep, workers: int):
    with tempfile.TemporaryDirectory() as tmp:
        run = run_sweep(sweep, tmp, workers=workers, progress=False)
    assert all(r["status"] == "ok" for r in run.results)
    return run


def _mib(run) -> str:
    return ", ".join(f"{v / 2**20:.0f}" for v in run.memory_per_worker_bytes.values())


def overhead(cases: int, duration: float, repeat: int) -> tuple[float, float]:
    """Per-case overhead of a 1-worker sweep against the same cases run bare, interleaved,
    and its dispatch part (per case less the time inside the task) [s], medians."""
    sweep = _sweep(cases, duration)
    diffs, dispatch = [], []
    for rep in range(repeat):
        bare = _bare(sweep)
        run = _sweep_run(sweep, 1)
        task = [r["task_s"] for r in run.results]
        per_case = run.compute_s / cases
        diffs.append(per_case - float(np.mean(bare)))
        dispatch.append(per_case - float(np.mean(task)))
        print(f"[{rep}] {cases} cases of {duration:g} s: bare {np.mean(bare):.3f} s per case, "
              f"1-worker sweep {per_case:.3f} s per case (task {np.mean(task):.3f} s, "
              f"start-up {run.startup_s:.2f} s not included): overhead {diffs[-1]:+.3f} s, "
              f"of which dispatch (sweep - task) {dispatch[-1]:+.3f} s", flush=True)
    return statistics.median(diffs), statistics.median(dispatch)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=16)
    ap.add_argument("--duration", type=float, default=60.0, help="simulated per case [s]")
    ap.add_argument("--repeat", type=int, default=1, help="interleaved 1/2-worker pairs")
    ap.add_argument("--overhead-duration", type=float, default=2.0,
                    help="simulated per case in the overhead runs [s]")
    ap.add_argument("--overhead-repeat", type=int, default=3)
    args = ap.parse_args()
    over, dispatch = overhead(args.cases, args.overhead_duration, args.overhead_repeat)
    sweep = _sweep(args.cases, args.duration)
    ratios, compute_ratios = [], []
    for rep in range(args.repeat):
        runs = {}
        for workers in (1, 2):
            runs[workers] = run = _sweep_run(sweep, workers)
            task = [r["task_s"] for r in run.results]
            print(f"[{rep}] {args.cases} cases of {args.duration:g} s on {workers} worker(s): "
                  f"wall {run.wall_s:.2f} s (start-up {run.startup_s:.2f} s, cases "
                  f"{run.compute_s:.2f} s), task median {statistics.median(task):.3f} s, "
                  f"peak memory per worker {_mib(run)} MiB", flush=True)
        ratios.append(runs[1].wall_s / runs[2].wall_s)
        compute_ratios.append(runs[1].compute_s / runs[2].compute_s)
        print(f"[{rep}] speed-up 1 -> 2 workers: {ratios[-1]:.2f} x wall, "
              f"{compute_ratios[-1]:.2f} x without the cluster start-up", flush=True)
    print(f"median speed-up {statistics.median(ratios):.2f} x wall, "
          f"{statistics.median(compute_ratios):.2f} x without start-up (target >= 1.8); "
          f"median overhead per case {over:+.3f} s, dispatch {dispatch:+.3f} s (target "
          f"<= 0.3 s)")


if __name__ == "__main__":
    main()
