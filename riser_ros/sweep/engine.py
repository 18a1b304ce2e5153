"""Running a sweep's cases on Dask distributed: a LocalCluster or an existing scheduler.

:func:`run_sweep` builds every case's config (a value the config refuses makes that case's
row ``failed`` without running it), keys each case by the hash of its full config
(:func:`~riser_ros.sweep.spec.case_key`; identical cases run once), and submits one task per
key (:func:`~riser_ros.sweep.case.run_case`) under the key ``riser-case-<hash>``. With no
scheduler address it starts a ``LocalCluster`` of ``workers`` processes with one thread each
(the model holds the GIL); with one it connects to a cluster started with ``dask scheduler``
and ``dask worker``. Each finished case is appended to ``DIR/cases.jsonl`` (one JSON line per
key, flushed and synced) as it arrives; ``resume`` reads that journal back and does not rerun
the keys in it. A worker that dies mid-task has its tasks rescheduled by the scheduler on
another worker (Dask's own recovery); results are collected per key, so a task that
completes twice is counted once. A task that kills its worker
``distributed.scheduler.allowed-failures`` + 1 times is reported as failed (``KilledWorker``)
and left out of the journal, so ``--resume`` tries it again.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..model.config import ConfigError, to_dict
from .case import case_task, run_case
from .spec import Sweep, case_key

__all__ = ["ClusterError", "SweepRun", "run_sweep", "JOURNAL_NAME", "read_journal", "case_configs"]

#: The journal of finished cases in the output directory, one JSON object per line.
JOURNAL_NAME = "cases.jsonl"


@dataclass
class SweepRun:
    """What :func:`run_sweep` did: the per-case results in case order (each a
    :func:`~riser_ros.sweep.case.run_case` dict with the case's index and name), how many
    distinct cases ran and were reused from the journal, the configs (plain dicts, None when
    refused), the number of workers, each worker's peak resident memory [bytes], the
    dashboard address (or None), the scheduler address, the wall time [s] and the part of it
    spent before the first task was submitted (starting or reaching the cluster, importing the
    package on the workers) [s] and from then to the last result [s]."""

    results: list[dict]
    ran: int
    reused: int
    configs: list[dict | None]
    workers: int
    memory_per_worker_bytes: dict[str, int] = field(default_factory=dict)
    dashboard: str | None = None
    scheduler: str | None = None
    wall_s: float = 0.0
    startup_s: float = 0.0
    compute_s: float = 0.0


class ClusterError(OSError):
    """The Dask cluster cannot run the cases (its workers cannot import the package)."""


def case_configs(sweep: Sweep) -> list[tuple[dict | None, str | None, str]]:
    """(config as a plain dict or None, error or None, key) of each case, in case order."""
    out = []
    for case in sweep.cases:
        try:
            cfg = sweep.base.replace(**case.overrides)
        except (ConfigError, ValueError) as exc:
            text = json.dumps(case.overrides, sort_keys=True, default=str)
            digest = hashlib.sha256(text.encode()).hexdigest()[:16]
            out.append((None, f"ConfigError: {exc}", f"invalid-{digest}"))
            continue
        out.append((to_dict(cfg), None, case_key(cfg, sweep.duration, sweep.sample_rate)))
    return out


def read_journal(path: Path) -> dict[str, dict]:
    """The finished cases of a journal by key (a torn last line is ignored)."""
    done: dict[str, dict] = {}
    if not path.is_file():
        return done
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and "key" in row:
            done[row["key"]] = row
    return done


def _peak_rss() -> int:
    """The peak resident memory of this process [bytes] (Linux: ru_maxrss in KiB)."""
    import resource
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def _warm() -> None:
    """Import what a case needs (run on each worker before the first task)."""
    import riser_ros.analysis.fatigue  # noqa: F401
    import riser_ros.sweep.case  # noqa: F401


def _dashboard_available() -> bool:
    return importlib.util.find_spec("bokeh") is not None


def _client(workers: int | None, scheduler: str | None):
    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler, timeout="30s"), None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0",   # any free port (HTTP, dashboard)
                           silence_logs=40)   # logging.ERROR
    return Client(cluster), cluster


def _say(progress: bool, text: str) -> None:
    if progress:
        import sys
        print(text, file=sys.stderr, flush=True)


def run_sweep(sweep: Sweep, out_dir: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, record: bool = False, resume: bool = False,
              progress: bool = True, on_result: Callable[[dict, Any], None] | None = None
              ) -> SweepRun:
    """Run the cases of ``sweep`` (see the module docstring), the journal and recordings in
    ``out_dir``. ``on_result(result, client)`` is called after each finished case is
    journalled (tests use it to kill a worker or interrupt). KeyboardInterrupt cancels the
    pending tasks, keeps the journal and propagates."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    journal = out / JOURNAL_NAME
    record_dir = str((out / "runs").resolve()) if record else None
    configs = case_configs(sweep)
    done = read_journal(journal) if resume else {}
    if record:   # a case journalled without its recording runs again
        done = {k: r for k, r in done.items() if r.get("recording") or r["status"] != "ok"}
    if not resume:
        journal.write_text("")
    tasks: dict[str, dict] = {}
    for case, (cfg, err, key) in zip(sweep.cases, configs):
        if err is None and key not in done and key not in tasks:
            tasks[key] = case_task(case.index, case.name, key, cfg, sweep.duration,
                                   sweep.sample_rate, record_dir)
    reused = len({k for _, err, k in configs if err is None and k in done})
    t0 = time.perf_counter()
    run = SweepRun([], 0, reused, [c for c, _, _ in configs], 0)
    got: dict[str, dict] = dict(done)
    if tasks:
        _run_tasks(tasks, got, journal, run, workers, scheduler, progress, on_result)
    run.ran = len(tasks)
    for case, (cfg, err, key) in zip(sweep.cases, configs):
        if err is not None:
            res = {"index": case.index, "name": case.name, "key": key, "status": "failed",
                   "error": err, "recording": None}
        else:
            res = dict(got[key], index=case.index, name=case.name)
        run.results.append(res)
    run.wall_s = time.perf_counter() - t0
    return run


def _run_tasks(tasks: dict[str, dict], got: dict[str, dict], journal: Path, run: SweepRun,
               workers: int | None, scheduler: str | None, progress: bool,
               on_result: Callable | None) -> None:
    from distributed import as_completed

    from ..analysis.progress import TextProgress
    t0 = time.perf_counter()
    client, cluster = _client(workers, scheduler)
    try:
        run.scheduler = client.scheduler.address
        run.workers = len(client.scheduler_info(n_workers=-1)["workers"])
        if cluster is not None and _dashboard_available():
            run.dashboard = client.dashboard_link
        elif scheduler:
            run.dashboard = client.dashboard_link if _dashboard_available() else None
        _say(progress, f"riser sweep: {len(tasks)} cases on {run.workers} workers at "
                       f"{run.scheduler}; dashboard: "
                       f"{run.dashboard or 'none (pip install bokeh to serve one)'}")
        try:   # import the package on every worker once, and say so if it cannot
            client.run(_warm)
        except Exception as exc:
            raise ClusterError(f"the Dask workers cannot run riser_ros ({type(exc).__name__}: "
                               f"{exc}); install the package where the workers run") from None
        run.startup_s = time.perf_counter() - t0
        bar = TextProgress(len(tasks), "riser sweep", enabled=progress, period=0.5,
                           unit="cases")
        futures = {client.submit(run_case, t, key=f"riser-case-{k}", pure=False): k
                   for k, t in tasks.items()}
        ac = as_completed(futures)
        n_done = 0
        seen: set[str] = set()
        with journal.open("a") as fh:
            try:
                while not ac.is_empty():
                    batch = ac.next_batch(block=False)
                    if not batch:
                        time.sleep(0.1)
                        bar.update(n_done, bar.note)
                        continue
                    for fut in batch:
                        key = futures[fut]
                        if key in seen:   # each key is counted once
                            continue
                        seen.add(key)
                        try:
                            res = fut.result()
                        except Exception as exc:   # KilledWorker, lost scheduler: not journalled
                            t = tasks[key]
                            res = {"index": t["index"], "name": t["name"], "key": key,
                                   "status": "failed", "recording": None,
                                   "error": f"{type(exc).__name__}: {exc}".splitlines()[0]}
                        else:
                            fh.write(json.dumps(res) + "\n")
                            fh.flush()
                            os.fsync(fh.fileno())
                        got[key] = res
                        n_done += 1
                        bar.update(n_done, f"last: {res['name']} ({res['status']})")
                        if on_result is not None:
                            on_result(res, client)
            except BaseException:
                bar.close()
                client.cancel(list(futures))
                raise
        bar.close()
        run.compute_s = time.perf_counter() - t0 - run.startup_s
        try:
            run.memory_per_worker_bytes = {str(k): int(v)
                                           for k, v in client.run(_peak_rss).items()}
        except Exception:   # a worker leaving at the end must not lose the results
            run.memory_per_worker_bytes = {}
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
