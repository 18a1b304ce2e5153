"""The sweep file: a base config, a duration and transient, and the load cases to run (no ROS).

A YAML mapping (``config/sweep.yaml``)::

    base: riser.yaml            # the base parameter file, relative to the sweep file
    duration: 60.0              # [s] simulated per case
    transient: 10.0             # [s] skipped by the statistics (analysis.transient)
    sample_rate: 50.0           # [Hz] output samples per simulated second (optional)
    set:                        # dotted overrides for every case (optional)
      viv.enabled: true
    # and exactly one of:
    product:                    # the cartesian product of dotted-key values
      current.speed: [0.2, 0.4, 0.6]
      riser.top_tension: [800.0, 1200.0]
    cases:                      # an explicit list
      - {name: calm, set: {current.speed: 0.2}, probability: 0.7}
      - {name: sheared, profile: [[0.0, 0.1, 0.0], [13.12, 0.5, 0.0]], probability: 0.3}
    scatter:                    # a current scatter diagram
      speeds: [0.3, 0.6]        # [m/s] bin speeds (rows)
      directions: [0.0, 90.0]   # [deg] bin directions (columns)
      probability: [[0.4, 0.2], [0.3, 0.1]]   # sums to 1
      profile: [[0.0, 0.5], [13.12, 1.0]]     # optional shape (z [m], factor [-]) of the speed

A case's ``profile`` is the ``current.profile`` of that case, as (z [m], c_x, c_y [m/s]) rows;
a scatter ``profile`` is scaled by each bin's speed and turned to its direction. The file's
structure, the keys (every dotted key must be a configuration key) and the base config with
``set`` are checked by :func:`load_sweep`, which raises :class:`SweepError` naming the key
before anything runs; a value that one case's config refuses is that case's error (its row
says so) and the other cases go on.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..model.bounded_yaml import load_file
from ..model.config import Config, ConfigError, declarations, load_config, to_dict
from ..model.runs import MAX_CASES, RunSizeError, check_run_size

__all__ = ["SweepError", "Case", "Sweep", "load_sweep", "sweep_from_dict", "case_key",
           "PROBABILITY_TOLERANCE", "MAX_CASES"]

#: How far the probabilities of a scatter diagram (or of a case list) may sum from 1 [-]:
#: tables are usually printed to 3 or 4 decimals.
PROBABILITY_TOLERANCE = 1e-3
_TOP = {"base", "duration", "transient", "sample_rate", "set", "product", "cases", "scatter"}
_CASE = {"name", "set", "profile", "probability"}
_SCATTER = {"speeds", "directions", "probability", "profile"}


class SweepError(ValueError):
    """A sweep file that cannot run; the message names the offending key."""


@dataclass(frozen=True)
class Case:
    """One load case: index, name, dotted overrides ``{key: value}`` (the profile included as
    ``current.profile``), probability of occurrence [-] (None when the sweep gives none) and
    the scatter bin's speed [m/s] and direction [deg] (None outside a scatter diagram)."""

    index: int
    name: str
    overrides: dict[str, Any]
    probability: float | None = None
    speed: float | None = None
    direction: float | None = None


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep: source path, base config (with ``set`` and the transient applied),
    duration [s], sample rate [Hz], the cases, the override keys that vary between cases (the
    table's columns) and the kind (product, cases or scatter)."""

    source: str
    base: Config
    duration: float
    sample_rate: float
    cases: list[Case]
    columns: list[str]
    kind: str
    has_probabilities: bool = False
    notes: list[str] = field(default_factory=list)


def _keys() -> set[str]:
    return {name for name, _, _ in declarations()}


def _number(value: Any, key: str, low: float = 0.0, strict: bool = True) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or value < low or (strict and value == low):
        raise SweepError(f"{key}: must be a number {'>' if strict else '>='} {low:g}, "
                         f"got {value!r}")
    return float(value)


def _overrides(value: Any, key: str, known: set[str]) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise SweepError(f"{key}: must be a mapping of dotted keys to values, got {value!r}")
    for k in value:
        if k not in known:
            raise SweepError(f"{key}.{k}: unknown configuration key (dotted names as in "
                             "docs/configuration.md, e.g. current.speed)")
    return dict(value)


def _rows(value: Any, key: str, width: int) -> list[list[float]]:
    if not isinstance(value, (list, tuple)) or not value:
        raise SweepError(f"{key}: must be a non-empty list of rows of {width} numbers")
    rows = []
    for i, row in enumerate(value):
        if (not isinstance(row, (list, tuple)) or len(row) != width
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) for v in row)):
            raise SweepError(f"{key}[{i}]: must be {width} finite numbers, got {row!r}")
        rows.append([float(v) for v in row])
    return rows


def _values(value: Any, key: str) -> list[Any]:
    if not isinstance(value, (list, tuple)) or not value:
        raise SweepError(f"{key}: must be a non-empty list of values, got {value!r}")
    return list(value)


def _check_sum(total: float, key: str) -> None:
    if abs(total - 1.0) > PROBABILITY_TOLERANCE:
        raise SweepError(f"{key}: probabilities sum to {total:.6g}, not 1 (within "
                         f"{PROBABILITY_TOLERANCE:g})")


def _label(over: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in over.items() if k != "current.profile") or "base"


def _too_many(n: int, max_cases: int, what: str) -> None:
    if n > max_cases:
        raise SweepError(f"{what}: {n} cases, more than {max_cases} (riser sweep "
                         "--max-cases N for more)")


def _product(spec: Any, known: set[str], max_cases: int = MAX_CASES
             ) -> tuple[list[Case], list[str]]:
    grid = _overrides(spec, "product", known)
    if not grid:
        raise SweepError("product: must name at least one dotted key with a list of values")
    lists = {k: _values(v, f"product.{k}") for k, v in grid.items()}
    _too_many(math.prod(len(v) for v in lists.values()), max_cases, "product")
    cases = [Case(i, _label(dict(zip(lists, combo))), dict(zip(lists, combo)))
             for i, combo in enumerate(itertools.product(*lists.values()))]
    return cases, list(lists)


def _case_list(spec: Any, known: set[str], max_cases: int = MAX_CASES
               ) -> tuple[list[Case], list[str], bool]:
    if not isinstance(spec, list) or not spec:
        raise SweepError("cases: must be a non-empty list of cases")
    _too_many(len(spec), max_cases, "cases")
    cases, columns, probs = [], [], []
    for i, c in enumerate(spec):
        key = f"cases[{i}]"
        if not isinstance(c, Mapping):
            raise SweepError(f"{key}: must be a mapping (name, set, profile, probability)")
        extra = set(c) - _CASE
        if extra:
            raise SweepError(f"{key}.{sorted(extra)[0]}: unknown key (known: "
                             f"{', '.join(sorted(_CASE))})")
        over = _overrides(c.get("set"), f"{key}.set", known)
        if "profile" in c:
            over["current.profile"] = _rows(c["profile"], f"{key}.profile", 3)
        p = c.get("probability")
        probs.append(None if p is None else _number(p, f"{key}.probability", strict=False))
        name = c.get("name", _label(over))
        if not isinstance(name, str) or not name:
            raise SweepError(f"{key}.name: must be a non-empty string")
        cases.append(Case(i, name, over, probs[-1]))
        columns += [k for k in over if k not in columns]
    given = [p is not None for p in probs]
    if any(given) and not all(given):
        raise SweepError(f"cases[{given.index(False)}].probability: give a probability for "
                         "every case or for none")
    if all(given):
        _check_sum(sum(probs), "cases.probability")
    return cases, columns, all(given)


def _scatter(spec: Any, max_cases: int = MAX_CASES) -> tuple[list[Case], list[str]]:
    if not isinstance(spec, Mapping):
        raise SweepError("scatter: must be a mapping (speeds, directions, probability)")
    extra = set(spec) - _SCATTER
    if extra:
        raise SweepError(f"scatter.{sorted(extra)[0]}: unknown key (known: "
                         f"{', '.join(sorted(_SCATTER))})")
    for k in ("speeds", "directions", "probability"):
        if k not in spec:
            raise SweepError(f"scatter.{k}: missing")
    speeds = [_number(v, f"scatter.speeds[{i}]", strict=False)
              for i, v in enumerate(_values(spec["speeds"], "scatter.speeds"))]
    dirs = [_number(v, f"scatter.directions[{i}]", low=-360.0, strict=False)
            for i, v in enumerate(_values(spec["directions"], "scatter.directions"))]
    _too_many(len(speeds) * len(dirs), max_cases, "scatter")
    table = _rows(spec["probability"], "scatter.probability", len(dirs))
    if len(table) != len(speeds):
        raise SweepError(f"scatter.probability: {len(table)} rows for {len(speeds)} speeds "
                         f"(rows: speeds, columns: directions)")
    for i, row in enumerate(table):
        for j, p in enumerate(row):
            _number(p, f"scatter.probability[{i}][{j}]", strict=False)
    _check_sum(sum(map(sum, table)), "scatter.probability")
    shape = _rows(spec["profile"], "scatter.profile", 2) if "profile" in spec else None
    cases = []
    for i, s in enumerate(speeds):
        for j, d in enumerate(dirs):
            if shape is None:
                over: dict[str, Any] = {"current.speed": s, "current.direction": d}
            else:
                c, sn = math.cos(math.radians(d)), math.sin(math.radians(d))
                over = {"current.profile": [[z, f * s * c, f * s * sn] for z, f in shape]}
            name = f"speed={s:g} m/s, direction={d:g} deg"
            cases.append(Case(len(cases), name, over, table[i][j], s, d))
    return cases, ["current.speed", "current.direction"]


def sweep_from_dict(data: Any, source: str = "<sweep>", base_dir: Path | None = None,
                    base: Config | None = None, max_cases: int | None = None) -> Sweep:
    """The :class:`Sweep` of a parsed sweep file (see the module docstring); ``base`` replaces
    the ``base`` file when given. SweepError naming the key for anything that cannot run."""
    if not isinstance(data, Mapping):
        raise SweepError(f"{source}: a sweep file is a YAML mapping (base, duration, ...)")
    extra = set(data) - _TOP
    if extra:
        raise SweepError(f"{sorted(extra)[0]}: unknown sweep key (known: "
                         f"{', '.join(sorted(_TOP))})")
    kinds = [k for k in ("product", "cases", "scatter") if k in data]
    if len(kinds) != 1:
        raise SweepError("product, cases, scatter: give exactly one of them"
                         + (f" (found {', '.join(kinds)})" if kinds else ""))
    known = _keys()
    limit = MAX_CASES if max_cases is None else int(max_cases)
    if base is None:
        if "base" not in data:
            raise SweepError("base: missing (the base parameter file, e.g. riser.yaml)")
        if not isinstance(data["base"], str):
            raise SweepError(f"base: must be a file name, got {data['base']!r}")
        path = Path(data["base"])
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        if not path.is_file():
            raise SweepError(f"base: no such file {path}")
        try:
            base = load_config(path)
        except ConfigError as exc:
            raise SweepError(f"base: {path}: {exc}") from None
    if "duration" not in data:
        raise SweepError("duration: missing (simulated seconds per case)")
    duration = _number(data["duration"], "duration")
    rate = _number(data.get("sample_rate", 50.0), "sample_rate")
    common = _overrides(data.get("set"), "set", known)
    if "transient" in data:
        common["analysis.transient"] = _number(data["transient"], "transient", strict=False)
    try:
        base = base.replace(**common)
    except ConfigError as exc:
        raise SweepError(f"set.{exc}") from None
    try:    # each case is checked again when it runs (its own n_elements and dt)
        check_run_size(base.solver.n_elements, base.solver.dt, duration, rate)
    except RunSizeError as exc:
        raise SweepError(f"duration: {exc}") from None
    probs = False
    if kinds[0] == "product":
        cases, columns = _product(data["product"], known, limit)
    elif kinds[0] == "cases":
        cases, columns, probs = _case_list(data["cases"], known, limit)
    else:
        cases, columns = _scatter(data["scatter"], limit)
        probs = True
    return Sweep(source, base, duration, rate, cases, columns, kinds[0], probs)


def load_sweep(path: str | Path, max_cases: int | None = None) -> Sweep:
    """Read and check a sweep file (SweepError naming the key if it cannot run); more than
    ``max_cases`` cases (default :data:`MAX_CASES`) is refused before any is made."""
    path = Path(path)
    try:
        data = load_file(path, "sweep file")
    except ConfigError as exc:
        raise SweepError(str(exc)) from None
    return sweep_from_dict(data, str(path), path.parent, max_cases=max_cases)


def case_key(cfg: Config, duration: float, sample_rate: float) -> str:
    """The hash (16 hex digits of SHA-256) that identifies a case's run: its full config,
    duration [s] and sample rate [Hz]; --resume skips the cases whose key is done."""
    text = json.dumps({"config": to_dict(cfg), "duration": duration,
                       "sample_rate": sample_rate}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
