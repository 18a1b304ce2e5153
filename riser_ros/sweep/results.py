"""A sweep's results: the case table (Parquet and CSV) and the long-term fatigue summary.

:func:`case_rows` flattens each case into one row: index, name, key, status, error,
probability, the case's largest current speed ``speed_ms`` [m/s] and direction
``direction_deg`` [deg], one column per varied override (its value in the case's config),
the scalar ``riser sim --json`` keys (``max_rms_a_over_d_crossflow``, ...), the worst node's
fatigue life, per node the damage rate [1/year] and life [year] (lists; in the CSV as
JSON text), and with VIV the case's VIV response metrics as ``viv_<metric>`` columns
(:class:`~riser_ros.analysis.viv_response.VivResponse`). :func:`long_term_fatigue` weighs each case's damage rate per node and hot spot by
its probability of occurrence: D_lt = sum_i p_i D_i [1/year], worst hot spot per node, life =
1 / (DFF D_lt) [year]. Failed cases are left out and their probability reported as missing.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from .spec import Sweep

__all__ = ["case_rows", "long_term_fatigue", "write_tables", "SCALAR_KEYS"]

#: Summary keys copied as they are [SI].
SCALAR_KEYS = ("duration_s", "steps", "transient_s", "samples", "samples_analysed",
               "max_bending_moment_Nm", "max_stress_Pa", "wall_s", "realtime_factor")
_DIRECTIONAL = ("max_displacement_m", "max_rms_a_over_d", "dominant_frequency_hz",
                "dominant_mode")


def _speed_direction(cfg: dict | None) -> tuple[float | None, float | None]:
    if cfg is None:
        return None, None
    cur = cfg["current"]
    prof = np.asarray(cur["profile"], float).reshape(-1, 3)
    if prof.size:
        s = np.hypot(prof[:, 1], prof[:, 2])
        i = int(np.argmax(s))
        return float(s[i]), float(math.degrees(math.atan2(prof[i, 2], prof[i, 1])))
    return float(cur["speed"]), float(cur["direction"])


def _column_value(cfg: dict | None, key: str, raw: Any) -> Any:
    if cfg is not None:
        section, name = key.split(".", 1)
        return cfg[section][name]
    return raw


def case_rows(sweep: Sweep, results: list[dict], configs: list[dict | None]) -> list[dict]:
    """One flat row per case (see the module docstring), in case order."""
    rows = []
    for case, res, cfg in zip(sweep.cases, results, configs):
        speed, direction = _speed_direction(cfg)
        row: dict[str, Any] = {"case": case.index, "name": case.name, "key": res["key"],
                               "status": res["status"], "error": res.get("error"),
                               "probability": case.probability, "speed_ms": speed,
                               "direction_deg": direction}
        for col in sweep.columns:
            row[col] = _column_value(cfg, col, case.overrides.get(col))
        for k in SCALAR_KEYS:
            row[k] = res.get(k)
        for k in _DIRECTIONAL:
            for d in ("inline", "crossflow"):
                row[f"{k}_{d}"] = (res.get(k) or {}).get(d)
        fat = res.get("fatigue")
        if fat:
            life = np.asarray(fat["life_years"], float)
            worst = int(np.argmin(life))
            row.update(min_life_years=float(life[worst]),
                       worst_elevation_m=float(fat["elevation_m"][worst]),
                       damage_rate_per_year=list(fat["damage_rate_per_year"]),
                       life_years=list(fat["life_years"]))
        else:
            row.update(min_life_years=None, worst_elevation_m=None,
                       damage_rate_per_year=None, life_years=None)
        for k, v in (res.get("viv_response") or {}).items():
            row[f"viv_{k}"] = v
        row["mean_top_tension_N"] = res.get("mean_top_tension_N")
        row["warnings"] = "; ".join(res.get("warnings", []))
        row["recording"] = res.get("recording")
        rows.append(row)
    return rows


def long_term_fatigue(sweep: Sweep, results: list[dict], dff: float) -> dict | None:
    """The long-term damage rate per node sum_i p_i D_i [1/year] (worst hot spot of the sum)
    and life [year] with ``dff``; None when the sweep gives no probabilities or no case
    has a fatigue result. Cases of other meshes than the first are refused (ValueError)."""
    if not sweep.has_probabilities:
        return None
    total = None
    elevation = None
    covered = 0.0
    missing = []
    for case, res in zip(sweep.cases, results):
        fat = res.get("fatigue") if res["status"] == "ok" else None
        if not fat:
            missing.append(case.index)
            continue
        spots = np.asarray(fat["rate_per_year_spots"], float)
        if total is None:
            total, elevation = np.zeros_like(spots), np.asarray(fat["elevation_m"], float)
        if spots.shape != total.shape:
            raise ValueError(f"case {case.index}: {spots.shape[0]} nodes, not "
                             f"{total.shape[0]}: the long-term sum needs one mesh")
        total += float(case.probability) * spots
        covered += float(case.probability)
    if total is None:
        return None
    rate = total.max(axis=1)
    with np.errstate(divide="ignore"):
        life = np.where(rate > 0, 1.0 / (dff * rate), np.inf)
    worst = int(np.argmax(rate))
    return {"elevation_m": elevation.tolist(), "damage_rate_per_year": rate.tolist(),
            "life_years": life.tolist(), "hot_spot": np.argmax(total, axis=1).tolist(),
            "dff": dff, "probability_covered": covered,
            "probability_missing": max(0.0, 1.0 - covered), "cases_missing": missing,
            "worst": {"node": worst, "elevation_m": float(elevation[worst]),
                      "damage_rate_per_year": float(rate[worst]),
                      "life_years": float(life[worst])}}


def _csv_cell(v: Any) -> Any:
    if isinstance(v, (list, tuple)):
        return json.dumps(v)
    return "" if v is None else v


def write_tables(rows: list[dict], out: Path) -> tuple[Path, Path]:
    """``out/results.parquet`` (pyarrow; lists as list<double>) and ``out/results.csv``."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    columns = list(dict.fromkeys(c for r in rows for c in r))   # every row's, in order
    data = {}
    for c in columns:
        values = [r.get(c) for r in rows]
        if any(isinstance(v, (list, tuple)) for v in values):
            data[c] = pa.array([None if v is None else [float(x) for x in np.ravel(v)]
                                for v in values], pa.list_(pa.float64()))
        elif any(isinstance(v, float) for v in values) and all(
                v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
                for v in values):
            data[c] = pa.array([None if v is None else float(v) for v in values], pa.float64())
        elif all(v is None for v in values):
            data[c] = pa.array(values, pa.string())
        else:
            try:
                data[c] = pa.array(values)
            except (pa.ArrowInvalid, pa.ArrowTypeError):
                data[c] = pa.array([None if v is None else str(v) for v in values])
    parquet = out / "results.parquet"
    pq.write_table(pa.table(data), parquet)
    path = out / "results.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([_csv_cell(r.get(c)) for c in columns])
    return parquet, path
