"""Fatigue: rainflow counting, Miner's sum, Dirlik's spectral damage, streaming counts.

The hot-spot stress these count is formed by :class:`riser_ros.model.fatigue.monitor.HotSpots`.
Cycles are counted by the ``rainflow`` package (ASTM E1049-85, section 5.4.4); the damage of the
counted cycles is Miner's sum on an :class:`~riser_ros.model.fatigue.sn_curves.SNCurve`. Dirlik's
closed-form range density (Dirlik 1985) gives the damage rate of a stationary wide-band record
from its power spectral density. Design fatigue factor: life = 1 / (DFF x damage rate).
"""

from __future__ import annotations

import math

import numpy as np
import rainflow

from .sn_curves import SNCurve

#: Seconds in a year of 365.25 days [s].
SECONDS_PER_YEAR = 365.25 * 86400.0


def hot_spot_angles(n_points: int) -> np.ndarray:
    """Angles of n_points hot spots evenly round the circumference, from the x axis (n_points,) [rad]."""
    return 2.0 * np.pi * np.arange(n_points) / n_points


def thickness_factor(thickness: float | None, thickness_ref: float | None, exponent: float) -> float:
    """(t / t_ref)^k [-]; 1 when either thickness [m] is None."""
    if thickness is None or thickness_ref is None:
        return 1.0
    return float((thickness / thickness_ref) ** exponent)


def rainflow_cycles(history) -> tuple[np.ndarray, np.ndarray]:
    """Rainflow cycles of a stress history (n_samples,) [Pa] by ASTM E1049-85: ranges [Pa] and
    counts (1 for full, 0.5 for half cycles) [-], each (n_cycles,)."""
    cycles = list(rainflow.extract_cycles(_turning_points(history).tolist()))
    if not cycles:
        return np.zeros(0), np.zeros(0)
    c = np.asarray([(rng, count) for rng, _, count, _, _ in cycles], dtype=float)
    return c[:, 0], c[:, 1]


def _turning_mask(x: np.ndarray) -> np.ndarray:
    """Along axis 0 of x (n, ...): False at the inner points of strictly monotone runs, which
    are never reversals, and at the repeats of a plateau; the first and last points and the
    first point of each plateau are kept (the ``rainflow`` package drops what is left over),
    so the package sees the same reversals, found in numpy."""
    d = np.diff(x, axis=0)
    edge = np.ones((1,) + x.shape[1:], dtype=bool)
    return np.concatenate([edge, (d[:-1] != 0.0) & (d[:-1] * d[1:] <= 0.0), edge]) if (
        x.shape[0] > 2) else np.ones(x.shape, dtype=bool)


def _turning_points(samples) -> np.ndarray:
    """The samples (n,) less the inner points of monotone runs (see :func:`_turning_mask`)."""
    x = np.asarray(samples, dtype=float).ravel()
    return x[_turning_mask(x)]


def rainflow_damage(history, curve: SNCurve) -> float:
    """Miner's sum of the rainflow cycles of a stress history (n_samples,) [Pa] [-]."""
    return curve.damage(*rainflow_cycles(history))


def hot_spot_damage(stress, curve: SNCurve) -> np.ndarray:
    """Miner's sum of each hot spot's rainflow cycles over a record [-]: stress
    (n_samples, ...) [Pa] -> damage (...) (e.g. (n_nodes, n_points))."""
    x = np.asarray(stress, dtype=float)
    flat = x.reshape(x.shape[0], -1)
    return np.array([rainflow_damage(flat[:, j], curve) for j in range(flat.shape[1])]).reshape(
        x.shape[1:])


def spectral_moments(frequency, psd, orders=(0, 1, 2, 4)) -> dict[int, float]:
    """m_k = integral f^k G(f) df of a one-sided PSD G (n_f,) [Pa^2/Hz] at frequency (n_f,) [Hz];
    m_k in [Pa^2 Hz^k]."""
    f = np.asarray(frequency, dtype=float)
    g = np.asarray(psd, dtype=float)
    return {k: float(np.trapezoid(f**k * g, f)) for k in orders}


def dirlik_range_density(ranges, moments: dict[int, float]) -> np.ndarray:
    """Dirlik's probability density of rainflow ranges (n,) [Pa] -> [1/Pa], from spectral
    moments m0, m1, m2, m4 (see :func:`spectral_moments`)."""
    m0, m1, m2, m4 = moments[0], moments[1], moments[2], moments[4]
    xm = m1 / m0 * math.sqrt(m2 / m4)
    g = m2 / math.sqrt(m0 * m4)
    d1 = 2.0 * (xm - g**2) / (1.0 + g**2)
    r = (g - xm - d1**2) / (1.0 - g - d1 + d1**2)
    d2 = (1.0 - g - d1 + d1**2) / (1.0 - r)
    d3 = 1.0 - d1 - d2
    q = 1.25 * (g - d3 - d2 * r) / d1
    z = np.asarray(ranges, dtype=float) / (2.0 * math.sqrt(m0))
    p = d1 / q * np.exp(-z / q) + d2 * z / r**2 * np.exp(-0.5 * z**2 / r**2) + d3 * z * np.exp(-0.5 * z**2)
    return p / (2.0 * math.sqrt(m0))


def dirlik_damage_rate(frequency, psd, curve: SNCurve, n_ranges: int = 4000) -> float:
    """Damage rate [1/s] of a stationary Gaussian stress of one-sided PSD (n_f,) [Pa^2/Hz] at
    frequency (n_f,) [Hz]: peak rate sqrt(m4/m2) times the integral of Dirlik's range density
    over 1/N(S), integrated to 12 standard deviations of range."""
    mom = spectral_moments(frequency, psd)
    s = np.linspace(0.0, 12.0 * 2.0 * math.sqrt(mom[0]), n_ranges + 1)[1:]
    integrand = dirlik_range_density(s, mom) / curve.cycles_to_failure(s)
    return math.sqrt(mom[4] / mom[2]) * float(np.trapezoid(integrand, s))


def dirlik_damage_rate_of_record(history, sample_rate: float, curve: SNCurve,
                                 segment_seconds: float = 256.0) -> float:
    """Dirlik damage rate [1/s] of a stress record (n_samples,) [Pa] at sample_rate [Hz], from
    its PSD by Welch's method (Hann segments of segment_seconds [s], mean removed)."""
    import scipy.signal  # here: importing it takes 0.5 to 1 s, which a start should not wait
    x = np.asarray(history, dtype=float)
    nperseg = min(x.size, int(round(segment_seconds * sample_rate)))
    f, g = scipy.signal.welch(x - x.mean(), fs=sample_rate, nperseg=nperseg)
    return dirlik_damage_rate(f, g, curve)


def life_years(damage_rate: float | np.ndarray, dff: float = 1.0):
    """Fatigue life [year] from a damage rate [1/s] and design fatigue factor [-] (inf at rate 0)."""
    rate = np.asarray(damage_rate, dtype=float) * dff * SECONDS_PER_YEAR
    with np.errstate(divide="ignore"):
        return np.where(rate > 0.0, 1.0 / np.where(rate > 0.0, rate, 1.0), np.inf)


class StreamingRainflow:
    """Rainflow counting of a history that arrives in pieces.

    The residue (the open reversals of ASTM E1049-85's stack, and the latest sample) is kept
    between updates, so the cycles returned by all the updates plus :meth:`residue_cycles` are
    exactly the offline count of the whole history. Cycles found once are final: later samples
    only lengthen the range that closed them.
    """

    def __init__(self) -> None:
        self._residue: list[float] = []

    @property
    def residue(self) -> np.ndarray:
        """The open reversals and the latest sample (n_residue,) [Pa]."""
        return np.asarray(self._residue, dtype=float)

    def update(self, samples) -> tuple[np.ndarray, np.ndarray]:
        """Add samples (n,) [Pa]; return the cycles they close: ranges [Pa], counts [-]."""
        closed = self._close(_turning_points(samples).tolist())
        if not closed:
            return np.zeros(0), np.zeros(0)
        c = np.asarray([(rng, count) for rng, _, count, _, _ in closed], dtype=float)
        return c[:, 0], c[:, 1]

    def _close(self, points: list[float]) -> list[tuple]:
        """Feed turning points; keep the new residue; return the closed cycles as the package
        yields them (range, mean, count, i_start, i_end). Only the part of the residue the new
        points can reach goes through the package again (see :func:`_reachable_from`)."""
        start = _reachable_from(self._residue, points)
        kept = self._residue[:start]
        series = self._residue[start:] + points
        cycles = list(rainflow.extract_cycles(series))
        n_open = _trailing_residue(cycles, len(series) - 1)
        if n_open:
            self._residue = kept + [series[c[3]] for c in cycles[-n_open:]] + [series[-1]]
            return cycles[:-n_open]
        self._residue = kept + series[-1:]
        return cycles

    def residue_cycles(self) -> tuple[np.ndarray, np.ndarray]:
        """The residue counted as half cycles, as the offline count ends: ranges [Pa], counts [-]."""
        r = self.residue
        return np.abs(np.diff(r)), np.full(max(r.size - 1, 0), 0.5)


def _reachable_from(residue: list[float], points: list[float]) -> int:
    """The first residue index the new points can change. The residue is the rainflow stack at
    rest: its ranges shrink strictly towards the top, so each pair (r_i, r_i+1) brackets all
    later points. A cycle (r_i, r_i+1) closes only when a new point reaches r_i; while every
    new point lies strictly inside it, neither it nor anything below it can close, and the
    starting-point rule cannot apply to r_i when the count restarts there. So the count may
    restart at the topmost pair that strictly brackets every new point (0 if none does)."""
    if len(residue) < 3 or not points:
        return 0
    lo, hi = min(points), max(points)
    for i in range(len(residue) - 2, -1, -1):
        a, b = residue[i], residue[i + 1]
        if min(a, b) < lo and hi < max(a, b):
            return i
    return 0


def _trailing_residue(cycles: list[tuple], last_index: int) -> int:
    """How many of the trailing cycles that ``rainflow.extract_cycles`` yields are its end-of-record
    half cycles of the stack: a chain of halves ending at the last sample, whose ranges grow
    strictly backwards (a stack at rest has strictly decreasing ranges; a half cycle removed by
    the starting-point rule has a range not above the next one, so the chain stops there)."""
    n = 0
    end = last_index
    previous_range = -math.inf
    for rng, _, count, i_start, i_end in reversed(cycles):
        if count != 0.5 or i_end != end or rng <= previous_range:
            break
        n += 1
        end = i_start
        previous_range = rng
    return n


class StreamingDamage:
    """Miner's sum accumulated live over many hot spots, one :class:`StreamingRainflow` each.

    shape: the hot-spot array's shape, e.g. (n_nodes, n_points); curve: the S-N curve.
    ``damage`` (shape) [-] holds the damage of every cycle closed so far (the residue is not
    counted until it closes; :meth:`damage_with_residue` adds it as half cycles).
    """

    def __init__(self, shape: tuple[int, ...], curve: SNCurve) -> None:
        self.shape = tuple(shape)
        self.curve = curve
        self.damage = np.zeros(self.shape)
        self._streams = [StreamingRainflow() for _ in range(int(np.prod(self.shape)))]
        self._last = np.full(len(self._streams), np.nan)   # each stream's latest sample [Pa]

    def update(self, stress) -> np.ndarray:
        """Add a block of stress (n_samples, *shape) [Pa]; return its damage increment (shape) [-].
        A hot spot whose stress has not changed since its latest sample is skipped (its count
        cannot change)."""
        flat = np.asarray(stress, dtype=float).reshape(-1, len(self._streams))
        if flat.shape[0] == 0:
            return np.zeros(self.shape)
        mask = _turning_mask(flat)
        moved = np.flatnonzero(~np.all(flat == self._last, axis=0))
        self._last = flat[-1].copy()
        channel, ranges, counts = [], [], []
        for j in moved:
            for rng, _, count, _, _ in self._streams[j]._close(flat[mask[:, j], j].tolist()):
                channel.append(j)
                ranges.append(rng)
                counts.append(count)
        per_cycle = np.asarray(counts) / self.curve.cycles_to_failure(np.asarray(ranges))
        inc = np.bincount(np.asarray(channel, dtype=int), weights=per_cycle,
                          minlength=len(self._streams)).reshape(self.shape)
        self.damage += inc
        return inc

    def damage_with_residue(self) -> np.ndarray:
        """``damage`` plus the open residue counted as half cycles, as an offline count ends (shape) [-]."""
        res = np.array([self.curve.damage(*s.residue_cycles()) for s in self._streams])
        return self.damage + res.reshape(self.shape)
