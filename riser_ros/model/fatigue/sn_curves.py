"""S-N curves: cycles to failure against stress range, and Miner's sum.

The DNV curves are DNV-RP-C203 "Fatigue design of offshore steel structures", Edition April 2016:
Table 2-1 (in air), Table 2-2 (in seawater with cathodic protection), Table 2-4 (free corrosion),
held in ``sn_curves_dnv.csv`` beside this module (its header gives the transcription source).
The code's constants are for stress ranges in MPa,

    log10 N = log_a1 - m1 log10(S [MPa])   for N <= n_switch (S above the slope change),
    log10 N = log_a2 - m2 log10(S [MPa])   for N >  n_switch,

with n_switch = 1e7 in air and 1e6 in seawater with CP; free corrosion is a single slope.
Every function here takes stress in Pa.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Environments of the DNV table, the values of ``fatigue.environment``.
ENVIRONMENTS = ("air", "seawater_cp", "free_corrosion")

_TABLE = Path(__file__).with_name("sn_curves_dnv.csv")
_PA_PER_MPA = 1.0e6


@dataclass(frozen=True)
class SNCurve:
    """A bilinear (or, with m2 = m1, log_a2 = log_a1, single-slope) S-N curve.

    log_a1, log_a2: log10 of the intercepts for stress range in MPa [-]; m1, m2: slopes [-];
    n_switch: cycles at the slope change [-] (``math.inf`` for a single slope); name: a label.
    """

    log_a1: float
    m1: float
    log_a2: float
    m2: float
    n_switch: float = math.inf
    name: str = "user"

    @classmethod
    def single_slope(cls, log_a: float, m: float, name: str = "user") -> SNCurve:
        """A one-segment curve log10 N = log_a - m log10(S [MPa])."""
        return cls(log_a, m, log_a, m, math.inf, name)

    @property
    def switch_stress_range(self) -> float:
        """Stress range at the slope change [Pa] (0 for a single slope): where the first
        segment reaches n_switch cycles."""
        if not math.isfinite(self.n_switch):
            return 0.0
        return _PA_PER_MPA * 10.0 ** ((self.log_a1 - math.log10(self.n_switch)) / self.m1)

    def cycles_to_failure(self, stress_range) -> np.ndarray:
        """N [-] for stress ranges [Pa] (any shape); a zero range never fails (inf)."""
        s = np.abs(np.asarray(stress_range, dtype=float)) / _PA_PER_MPA
        with np.errstate(divide="ignore"):
            log_s = np.log10(s)
        upper = s * _PA_PER_MPA >= self.switch_stress_range
        log_n = np.where(upper, self.log_a1 - self.m1 * log_s, self.log_a2 - self.m2 * log_s)
        return 10.0**log_n

    def damage(self, ranges, counts) -> float:
        """Miner's sum D = sum n_i / N(S_i) [-] of cycles of ranges [Pa] and counts [-]
        (same shape; half cycles count 0.5)."""
        counts = np.asarray(counts, dtype=float)
        if counts.size == 0:
            return 0.0
        return float(np.sum(counts / self.cycles_to_failure(ranges)))


def _read_table() -> dict[tuple[str, str], SNCurve]:
    lines = [ln for ln in _TABLE.read_text().splitlines() if ln and not ln.startswith("#")]
    table = {}
    for row in csv.DictReader(lines):
        env, cls = row["environment"], row["sn_class"]
        m1, log_a1 = float(row["m1"]), float(row["log_a1"])
        name = f"DNV-RP-C203 {cls} ({env})"
        if row["n_switch"]:
            curve = SNCurve(log_a1, m1, float(row["log_a2"]), float(row["m2"]),
                            float(row["n_switch"]), name)
        else:
            curve = SNCurve.single_slope(log_a1, m1, name)
        table[(env, cls)] = curve
    return table


_DNV: dict[tuple[str, str], SNCurve] | None = None


def dnv_curve(sn_class: str, environment: str = "seawater_cp") -> SNCurve:
    """The DNV-RP-C203 (2016) curve of class ``sn_class`` (B1, B2, C, C1, C2, D, E, F, F1, F3,
    G, W1, W2, W3) in ``environment`` (air | seawater_cp | free_corrosion)."""
    global _DNV
    if _DNV is None:
        _DNV = _read_table()
    if environment not in ENVIRONMENTS:
        raise ValueError(f"environment must be one of {ENVIRONMENTS}, got {environment!r}")
    try:
        return _DNV[(environment, sn_class.upper())]
    except KeyError:
        classes = sorted({c for _, c in _DNV})
        raise ValueError(f"S-N class must be one of {classes}, got {sn_class!r}") from None


def dnv_classes() -> list[str]:
    """The classes of the DNV table, in the table's order."""
    dnv_curve("D", "air")
    assert _DNV is not None
    return list(dict.fromkeys(c for _, c in _DNV))


def user_curve(spec: dict) -> SNCurve:
    """A curve from ``fatigue.sn_user``: {log_a1, m1, log_a2, m2, n_switch} (stress in MPa as
    the DNV constants); without log_a2/m2/n_switch it is single-slope."""
    log_a1, m1 = float(spec["log_a1"]), float(spec["m1"])
    if spec.get("n_switch") in (None, "", math.inf):
        return SNCurve.single_slope(log_a1, m1)
    return SNCurve(log_a1, m1, float(spec["log_a2"]), float(spec["m2"]), float(spec["n_switch"]))
