"""One load case of a sweep, as a task: build its config, run the model, summarise (no ROS).

:func:`run_case` is what a Dask worker executes (and what ``--workers 1`` or a bare loop
executes in the same way): it rebuilds the case's :class:`~riser_ros.model.config.Config`
from its plain-dict form, runs :func:`~riser_ros.model.runs.run.run_simulation` from the static
state for the sweep's duration with no input events (the case's current, flow and tension
are its config), and returns a :class:`CaseResult` dict: the ``riser sim --json`` summary
(:func:`~riser_ros.model.runs.run.summarise`), the fatigue damage per node and hot spot
(:func:`~riser_ros.analysis.fatigue.fatigue_of_arrays`, the same count as ``riser fatigue``
on the case's recording), with VIV on its VIV response metrics
(:func:`~riser_ros.analysis.viv_response.viv_response_of_run`), and, with a recording
directory, the MCAP path. A case that
raises (divergence, a refused value, a non-finite state) returns status ``failed`` with the
error, so the sweep goes on. Only ``wall_s`` and ``realtime_factor`` depend on the machine.
"""

from __future__ import annotations

import os
import time
import warnings
from typing import Any

import numpy as np

from ..analysis.viv_response import viv_response_of_run
from ..model import RunResult, run_simulation, summarise
from ..model.config import from_dict

__all__ = ["run_case", "TIMING_KEYS", "case_task"]

#: Summary keys that depend on the machine and the load, not on the case [s, -].
TIMING_KEYS = ("wall_s", "realtime_factor", "task_s", "worker")


def case_task(index: int, name: str, key: str, config: dict, duration: float,
              sample_rate: float, record_dir: str | None = None) -> dict:
    """The plain, picklable description of a case's task (see :func:`run_case`)."""
    return {"index": index, "name": name, "key": key, "config": config,
            "duration": duration, "sample_rate": sample_rate, "record_dir": record_dir}


def _record(cfg, result: RunResult, name: str, directory: str) -> str:
    from ..recording.run_recorder import RunArrays, record_arrays
    inputs: dict[str, tuple[np.ndarray, np.ndarray]] = {
        "flow_rate": (np.zeros(1), np.array([result.flow_rate[0]])),
        "top_tension": (np.zeros(1), np.array([cfg.riser.top_tension]))}
    if not cfg.current.profile:
        speed = np.hypot(result.current[0, :, 0], result.current[0, :, 1])
        inputs["current"] = (np.zeros(1), result.current[0, int(np.argmax(speed))][None, :])
    run = RunArrays(result.time, result.displacement, result.elevation,
                    result.bending_moment, result.tension, inputs)
    return str(record_arrays(run, cfg, name, directory))


def _fatigue(cfg, result: RunResult) -> dict[str, Any]:
    from ..analysis.fatigue import fatigue_of_arrays
    fat = fatigue_of_arrays(cfg, result.elevation, result.time, result.bending_moment,
                            result.tension[:, :, 1])
    if fat is None:
        return {"fatigue": None}
    rows = np.arange(fat.damage.shape[0])
    return {"fatigue": {
        "duration_s": fat.duration_s, "dff": float(cfg.fatigue.dff),
        "sn_curve": fat.settings["sn_curve"],
        "elevation_m": fat.elevation.tolist(),
        "damage": fat.damage[rows, fat.worst_spot].tolist(),
        "damage_rate_per_year": fat.rate_per_year[rows, fat.worst_spot].tolist(),
        "life_years": fat.life_years.tolist(),
        # per node and hot spot, for the long-term sum over cases [1/year]
        "rate_per_year_spots": fat.rate_per_year.tolist()}}


def run_case(task: dict) -> dict:
    """Run one case (a :func:`case_task` dict) and return its result: index, name, key,
    status ("ok" or "failed"), error (None or one line), the summary keys of ``riser sim
    --json``, ``fatigue`` (per node: elevation_m [m], damage [-] over the analysed window,
    damage_rate_per_year [1/year] and life_years [year] at each node's worst hot spot;
    rate_per_year_spots (n, n_p) [1/year]), recording (path or None), task_s [s] and the
    worker's process id."""
    t0 = time.perf_counter()
    out: dict[str, Any] = {"index": task["index"], "name": task["name"], "key": task["key"],
                           "status": "ok", "error": None, "recording": None}
    try:
        cfg = from_dict(task["config"])
        with warnings.catch_warnings(record=True) as caught:   # kept in the row, not printed
            warnings.simplefilter("always")
            result = run_simulation(cfg, task["duration"], [], sample_rate=task["sample_rate"],
                                    live_fatigue=False)   # counted from the samples below
        out.update(summarise(cfg, result))
        out["warnings"] += [m for m in dict.fromkeys(str(w.message) for w in caught)
                            if m not in out["warnings"]]
        out.update(_fatigue(cfg, result))
        out["viv_response"] = (viv_response_of_run(cfg, result).as_dict() if cfg.viv.enabled
                               else None)
        if task.get("record_dir"):
            out["recording"] = _record(cfg, result, f"case_{task['index']:04d}",
                                       task["record_dir"])
    except Exception as exc:   # any failure of the case is its row's error
        text = str(exc).splitlines()[0] if str(exc) else ""
        out.update(status="failed", error=f"{type(exc).__name__}: {text}")
    out["task_s"] = time.perf_counter() - t0
    out["worker"] = os.getpid()
    return out
