"""Live fatigue: the damage a running riser accumulates, counted from its outputs as they come.

Each output sample (wall tension (n,) [N] and bending moments (n, 2) [N m], at the output rate)
gives the stress at the hot spots round the structural wall (:class:`HotSpots`); every
``1 / fatigue.publish_rate`` of simulated time the samples since the last update go through a
streaming rainflow count per hot spot (:class:`~riser_ros.model.fatigue.damage.StreamingDamage`, the
residue kept between updates) and Miner's sum on the configured S-N curve. An update gives per
node, at its worst hot spot (the largest damage rate, or the largest damage while no rate is
known): the damage rate [1/year] over the last ``fatigue.rate_window`` of simulated time, the
damage accumulated since the start [-] (cycles closed so far; the open residue counts when it
closes) and the hot spot's angle from x [deg]. The node publishes it on ``fatigue``; ``riser
sim`` records it; ``riser replay`` recomputes it from the replayed outputs. No ROS here.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from ..runs.cadence import TIME_SLACK, Cadence
from ..structure.effective_tension import LineProperties
from .damage import SECONDS_PER_YEAR, StreamingDamage, hot_spot_angles, thickness_factor
from .sn_curves import SNCurve, dnv_curve, user_curve

if TYPE_CHECKING:
    from ..config import Config

__all__ = ["HotSpots", "curve_of", "FatigueState", "FatigueMonitor"]

#: Samples held before they are counted even without an update (the count does not depend on
#: when it runs), so a caller that never updates holds bounded memory [-].
_MAX_BLOCK = 4096


def curve_of(cfg: Config) -> SNCurve:
    """The S-N curve of ``cfg.fatigue``: the user curve when ``sn_user`` is given, else the
    DNV-RP-C203 class ``sn_curve`` in ``environment``."""
    f = cfg.fatigue
    if f.sn_user:
        return user_curve(dict(zip(("log_a1", "m1", "log_a2", "m2", "n_switch"), f.sn_user)))
    return dnv_curve(f.sn_curve, f.environment)


@dataclass(frozen=True)
class HotSpots:
    """Stress at ``n_points`` hot spots evenly round the outer fibre of the structural wall:

        sigma(theta) = factor (T_w / area + (M_x cos theta + M_y sin theta) diameter / (2 inertia))

    area A_s = EA/E [m^2], inertia I = EI/E [m^4], diameter D_s [m], factor = SCF (t/t_ref)^k
    [-] with the wall thickness t = max((D_s - D_i) / 2, t_ref) [m], rounded to a multiple of
    resolution [Pa] when that is positive (the count of a riser at rest then stops changing)."""

    area: float
    inertia: float
    diameter: float
    n_points: int
    factor: float
    thickness: float
    resolution: float = 0.0

    @classmethod
    def from_config(cls, cfg: Config) -> "HotSpots":
        """The hot spots of the line of ``cfg`` with the settings of ``cfg.fatigue``."""
        p, f = LineProperties.from_config(cfg), cfg.fatigue
        t = max(0.5 * (p.structural_diameter - p.inner_diameter), f.thickness_ref)
        return cls(p.wall_area, p.second_moment, p.structural_diameter,
                   f.circumferential_points,
                   f.scf * thickness_factor(t, f.thickness_ref, f.thickness_exponent), t,
                   f.stress_resolution)

    @property
    def angles(self) -> np.ndarray:
        """Hot-spot angles from the x axis (n_points,) [rad]."""
        return hot_spot_angles(self.n_points)

    @cached_property
    def _bending(self) -> np.ndarray:
        """factor D_s / (2 I) (cos theta, sin theta) (2, n_points) [1/m^3]."""
        th = self.angles
        return np.array([np.cos(th), np.sin(th)]) * (self.factor * 0.5 * self.diameter
                                                     / self.inertia)

    def stress(self, wall_tension, moments) -> np.ndarray:
        """Stress [Pa] (..., n_nodes, n_points) from wall tension (..., n_nodes) [N] and
        moments (..., n_nodes, 2) [N m] (leading axes, e.g. time, broadcast)."""
        wall = np.asarray(wall_tension, dtype=float)
        sigma = np.asarray(moments, dtype=float) @ self._bending
        sigma += (self.factor / self.area) * wall[..., None]
        if self.resolution > 0:
            return np.round(sigma / self.resolution) * self.resolution
        return sigma


@dataclass(frozen=True)
class FatigueState:
    """One fatigue update at simulated time ``time`` [s]: per node (n,) the damage rate at the
    worst hot spot [1/year], the damage accumulated there since the start [-] and the hot
    spot's angle from x [deg]; the worst node (largest rate) and its predicted life [year]
    (1 / (DFF x rate); inf when nothing is damaged)."""

    time: float
    rate_per_year: np.ndarray
    damage: np.ndarray
    angle_deg: np.ndarray
    worst_node: int
    worst_life_years: float

    def as_array(self) -> np.ndarray:
        """The fatigue message's array (n, 3): rate [1/year], damage [-], angle [deg]."""
        return np.column_stack((self.rate_per_year, self.damage, self.angle_deg))


class FatigueMonitor:
    """Streaming fatigue of a running model (see the module docstring).

    cfg: the run's config (line properties and ``fatigue``); n_nodes: nodes of the mesh;
    start: the simulated time of the first sample [s]. Call :meth:`add` with every output
    sample and :meth:`update` when :meth:`due`.
    """

    def __init__(self, cfg: Config, n_nodes: int, start: float = 0.0) -> None:
        f = cfg.fatigue
        self.spots = HotSpots.from_config(cfg)
        self.curve = curve_of(cfg)
        self.period = 1.0 / f.publish_rate
        self.window = float(f.rate_window)
        self.dff = float(f.dff)
        self._counter = StreamingDamage((n_nodes, self.spots.n_points), self.curve)
        self._block: list[tuple[np.ndarray, np.ndarray]] = []   # (wall (n,), moments (n, 2))
        self._cadence = Cadence(self.period, start)
        self._history: deque[tuple[float, np.ndarray]] = deque([(float(start),
                                                                self._counter.damage.copy())])

    @property
    def damage(self) -> np.ndarray:
        """Damage of the cycles closed so far (n_nodes, n_points) [-]."""
        return self._counter.damage

    @property
    def pending_samples(self) -> int:
        """Samples added but not counted yet [-] (fewer than 4096)."""
        return len(self._block)

    def damage_with_residue(self) -> np.ndarray:
        """The damage so far with the open residue counted as half cycles, as an offline count
        of the same history ends (n_nodes, n_points) [-]."""
        self._flush()
        return self._counter.damage_with_residue()

    def _flush(self) -> None:
        if self._block:
            wall, moments = (np.stack(a) for a in zip(*self._block))
            self._counter.update(self.spots.stress(wall, moments))
            self._block = []

    def add(self, wall_tension: np.ndarray, moments: np.ndarray) -> None:
        """One output sample: wall tension (n,) [N], bending moments (n, 2) [N m] (copied; the
        hot-spot stresses of the samples are computed together when they are counted)."""
        self._block.append((np.array(wall_tension, dtype=float),
                            np.array(moments, dtype=float)))
        if len(self._block) >= _MAX_BLOCK:
            self._flush()

    def sample(self, time: float, wall_tension: np.ndarray,
               moments: np.ndarray) -> FatigueState | None:
        """:meth:`add` one output sample of simulated time ``time`` [s]; the update when one is
        due then, else None."""
        self.add(wall_tension, moments)
        return self.update(time) if self.due(time) else None

    def due(self, time: float) -> bool:
        """Whether an update is due at simulated time ``time`` [s]."""
        return self._cadence.due(time)

    def update(self, time: float) -> FatigueState:
        """Count the samples added since the last update; the state at ``time`` [s]."""
        self._flush()
        self._cadence.advance(time)
        damage = self._counter.damage
        hist = self._history
        hist.append((float(time), damage.copy()))
        while len(hist) > 2 and hist[1][0] <= time - self.window + TIME_SLACK:
            hist.popleft()
        t0, d0 = hist[0]
        span = time - t0
        rate = (damage - d0) * (SECONDS_PER_YEAR / span) if span > 0 else np.zeros_like(damage)
        rows = np.arange(damage.shape[0])
        spot = np.argmax(rate if rate.any() else damage, axis=1)
        node_rate = rate[rows, spot]
        worst = int(np.argmax(node_rate))
        worst_rate = float(node_rate[worst]) * self.dff
        life = 1.0 / worst_rate if worst_rate > 0 else math.inf
        return FatigueState(float(time), node_rate, damage[rows, spot].copy(),
                            np.degrees(self.spots.angles[spot]), worst, life)
