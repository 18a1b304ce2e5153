"""``riser sweep``: run a sweep file's cases and write its results to one directory.

``DIR/results.parquet`` and ``DIR/results.csv`` (one row per case,
:func:`~riser_ros.sweep.results.case_rows`), ``DIR/summary.json`` (counts, workers, memory
per worker, the long-term fatigue of :func:`~riser_ros.sweep.results.long_term_fatigue`, the
failed cases with their errors), ``DIR/cases.jsonl`` (the journal ``--resume`` reads), the
plots ``mode_selection.png``, ``rms_a_over_d.png``, ``fatigue_life.png`` and, with
``record``, ``DIR/runs/case_NNNN/case_NNNN_0.mcap``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .engine import run_sweep
from .plots import life_plot, mode_selection_plot, rms_plot
from .results import case_rows, long_term_fatigue, write_tables
from .spec import Sweep

__all__ = ["sweep_and_report", "format_report"]


def _elevation(results: list[dict]) -> np.ndarray | None:
    for r in results:
        if r.get("fatigue"):
            return np.asarray(r["fatigue"]["elevation_m"], float)
    return None


def sweep_and_report(sweep: Sweep, out_dir: str | Path, *, workers: int | None = None,
                     scheduler: str | None = None, record: bool = False,
                     resume: bool = False, progress: bool = True, plots: bool = True,
                     on_result=None) -> dict:
    """Run ``sweep`` (:func:`~riser_ros.sweep.engine.run_sweep`), write the tables, summary
    and plots into ``out_dir`` and return the summary (the content of summary.json)."""
    from ..analysis.summary import json_ready
    out = Path(out_dir)
    run = run_sweep(sweep, out, workers=workers, scheduler=scheduler, record=record,
                    resume=resume, progress=progress, on_result=on_result)
    rows = case_rows(sweep, run.results, run.configs)
    parquet, csv_path = write_tables(rows, out)
    dff = float(sweep.base.fatigue.dff)
    long_term = long_term_fatigue(sweep, run.results, dff)
    files = {"parquet": str(parquet), "csv": str(csv_path),
             "journal": str(out / "cases.jsonl")}
    if plots:
        files["mode_selection"] = str(mode_selection_plot(rows, sweep.columns,
                                                          out / "mode_selection.png"))
        files["rms_a_over_d"] = str(rms_plot(rows, sweep.columns, out / "rms_a_over_d.png"))
        files["fatigue_life"] = str(life_plot(rows, long_term, _elevation(run.results),
                                              out / "fatigue_life.png"))
    failed = [{"case": r["case"], "name": r["name"], "error": r["error"]}
              for r in rows if r["status"] != "ok"]
    summary = {
        "sweep": sweep.source, "kind": sweep.kind, "cases": len(rows),
        "ok": len(rows) - len(failed), "failed": len(failed), "ran": run.ran,
        "reused": run.reused, "duration_s": sweep.duration, "sample_rate_hz": sweep.sample_rate,
        "transient_s": float(sweep.base.analysis.transient), "workers": run.workers,
        "scheduler": run.scheduler, "dashboard": run.dashboard, "wall_s": run.wall_s,
        "memory_per_worker_bytes": run.memory_per_worker_bytes,
        "columns": sweep.columns, "long_term_fatigue": long_term,
        "failed_cases": failed, "files": files}
    summary = json_ready(summary)
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def format_report(summary: dict) -> str:
    """The terminal summary of a sweep."""
    lines = [f"riser sweep ({summary['sweep']}): {summary['cases']} cases, {summary['ok']} ok, "
             f"{summary['failed']} failed; {summary['ran']} run, {summary['reused']} reused "
             f"from the journal; {summary['wall_s']:.1f} s on {summary['workers']} workers"]
    for f in summary["failed_cases"]:
        lines.append(f"  case {f['case']} ({f['name']}): {f['error']}")
    lt = summary.get("long_term_fatigue")
    if lt:
        w = lt["worst"]
        life = "infinite" if w["life_years"] is None else f"{w['life_years']:.4g} years"
        lines.append(f"  long-term fatigue life {life} at z = {w['elevation_m']:.4g} m "
                     f"(DFF {lt['dff']:g}; probability covered {lt['probability_covered']:.4g})")
    mem = summary.get("memory_per_worker_bytes") or {}
    if mem:
        lines.append(f"  memory per worker {max(mem.values()) / 2**20:.0f} MiB (largest)")
    lines.append(f"  results: {summary['files']['parquet']}, {summary['files']['csv']}")
    return "\n".join(lines)
