"""Live mode monitoring: which mode moves, at what frequency and how hard, from the outputs.

Every output sample's nodal displacements (n, 3) [m] go into a ring buffer (x and y only)
holding the last ``viv.monitor_window`` [s] of simulated time; every ``1 /
viv.monitor_rate`` of simulated time the window is split into in-line and cross-flow series
relative to the present nodal current (:func:`~riser_ros.model.runs.response.split_directions`,
node by node, x where there is no current) and each series gets the statistics of ``riser
sim --json`` (:func:`~riser_ros.model.runs.response.summarise_direction`, the one implementation):

- the dominant mode: the natural mode (1-based) with the largest mean modal strain energy of
  the fluctuation about the window's mean (weighted least squares on the mode shapes of
  :func:`~riser_ros.model.runs.response.response_modes` at the configured top tension and flow
  rate, computed once, when the monitor is made);
- its frequency: the peak of the Welch spectrum of the component's fluctuation summed over
  the nodes (the component's spectrum, not the modal coordinate's), refined by a parabola;
  the sample spacing is the window's mean spacing;
- the largest nodal RMS of the fluctuation over D_o [-] and the elevation of that node [m].

Nothing here reads the VIV model: the monitor works with any VIV model, or none. The node
publishes an update on ``viv_state`` (:meth:`VivState.as_array`, rows crossflow, inline;
columns mode, frequency [Hz], RMS A/D, elevation [m]) and in /diagnostics, ``riser sim``
records the same updates, ``riser replay`` recomputes them from the replayed outputs.

Bounded: the buffer holds ``ceil(window node.publish_rate / 0.75) + 2`` samples; a sample less
than 0.75 output periods after the last one kept is skipped, so a run sampled faster than
node.publish_rate (``riser sim --sample-rate``, a node slower than real time) is thinned to
it, and the jitter of a real-time node's ticks (whole solver steps) keeps every tick. No ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..runs.cadence import TIME_SLACK, Cadence
from ..runs.response import MIN_SAMPLES, response_modes, split_directions, summarise_direction
from ..structure.modes import Modes

if TYPE_CHECKING:
    from ..config import Config
    from ..structure.riser import Riser

__all__ = ["ROWS", "COLUMNS", "VivState", "VivMonitor"]

#: Rows of the viv_state array, in order.
ROWS = ("crossflow", "inline")
#: Columns of the viv_state array, in order: dominant mode [-], its frequency [Hz], largest
#: nodal RMS A/D [-], elevation of that node [m].
COLUMNS = ("mode", "frequency_hz", "rms_a_over_d", "elevation_m")
#: Samples closer than this fraction of the output period to the last one kept are skipped.
_MIN_SPACING = 0.75


@dataclass(frozen=True)
class VivState:
    """One update at simulated time ``time`` [s], per row of :data:`ROWS` (2,): dominant
    mode [-] (0 when the window holds fewer than MIN_SAMPLES samples or nothing moves:
    RMS below STILL_RMS_OVER_D), its frequency [Hz] (0 then too), the largest nodal RMS A/D
    [-] (0 with too few samples), the elevation of that node [m] (0 with too few samples)
    and its index [-]; ``samples`` in the window [-] and the simulated time they span [s]."""

    time: float
    mode: np.ndarray
    frequency_hz: np.ndarray
    rms_a_over_d: np.ndarray
    elevation_m: np.ndarray
    node: np.ndarray
    samples: int
    span_s: float

    def as_array(self) -> np.ndarray:
        """The viv_state message's array (2, 4): rows crossflow, inline; columns mode,
        frequency [Hz], RMS A/D [-], elevation [m] (never NaN)."""
        return np.column_stack((self.mode.astype(float), self.frequency_hz,
                                self.rms_a_over_d, self.elevation_m))

    def row(self, name: str) -> dict:
        """One row as ``{column: value}`` (``name`` in :data:`ROWS`)."""
        i = ROWS.index(name)
        return {"mode": int(self.mode[i]), "frequency_hz": float(self.frequency_hz[i]),
                "rms_a_over_d": float(self.rms_a_over_d[i]),
                "elevation_m": float(self.elevation_m[i]), "node": int(self.node[i])}


class VivMonitor:
    """The rolling-window mode monitor of a running model (see the module docstring).

    cfg: the run's config (``viv.monitor_window``, ``viv.monitor_rate``, ``node.publish_rate``,
    the riser's D_o, top tension and flow rate); riser: its
    :class:`~riser_ros.model.structure.riser.Riser` (elevations and modes); start: the simulated
    time of the first sample [s]. Call :meth:`sample` with every output sample (or :meth:`add`,
    and :meth:`update` when :meth:`due`).
    """

    def __init__(self, cfg: Config, riser: Riser, start: float = 0.0) -> None:
        v = cfg.viv
        self.window = float(v.monitor_window)
        self.spacing = _MIN_SPACING / float(cfg.node.publish_rate)
        self.capacity = int(math.ceil(self.window / self.spacing)) + 2
        self.elevation = np.asarray(riser.z, dtype=float).copy()
        self.diameter = float(riser.props.outer_diameter)
        self.mass_per_length = float(riser.props.transverse_mass)
        # at construction, not at the first update: a running node must not stall a tick
        self.modes: Modes = response_modes(riser, cfg.riser.top_tension, cfg.flow.rate)
        n = self.elevation.size
        self._xy = np.zeros((self.capacity, n, 2))
        self._t = np.zeros(self.capacity)
        self._head = 0           # where the next sample goes
        self._count = 0          # samples held
        self._last = -math.inf   # time of the last sample kept [s]
        self._cadence = Cadence(1.0 / float(v.monitor_rate), start)

    @property
    def samples(self) -> int:
        """Samples held in the buffer [-] (at most :attr:`capacity`)."""
        return self._count

    def add(self, time: float, displacement: np.ndarray) -> bool:
        """One output sample at simulated time ``time`` [s]: displacements (n, 2 or 3) [m]
        (x, y used; copied). Skipped (False) when it comes less than 0.75 output periods after
        the last sample kept. ValueError for a wrong shape or non-finite values."""
        d = np.asarray(displacement, dtype=float)
        n = self.elevation.size
        if d.ndim != 2 or d.shape[0] != n or d.shape[1] < 2:
            raise ValueError(f"displacements of shape {d.shape}: expected ({n}, 2 or 3)")
        if not math.isfinite(time) or not np.isfinite(d[:, :2]).all():
            raise ValueError("a VIV monitor sample holds NaN or infinite values")
        if time - self._last < self.spacing - TIME_SLACK:
            return False
        self._xy[self._head] = d[:, :2]
        self._t[self._head] = time
        self._head = (self._head + 1) % self.capacity
        self._count = min(self._count + 1, self.capacity)
        self._last = float(time)
        return True

    def due(self, time: float) -> bool:
        """Whether an update is due at simulated time ``time`` [s]."""
        return self._cadence.due(time)

    def sample(self, time: float, displacement: np.ndarray, current) -> VivState | None:
        """:meth:`add` one output sample; the update at ``time`` [s] with the present
        ``current`` when one is due, else None."""
        self.add(time, displacement)
        return self.update(time, current) if self.due(time) else None

    def _window(self, time: float) -> tuple[np.ndarray, np.ndarray]:
        """Times (k,) [s] and x-y displacements (k, n, 2) [m] of the samples within the
        window ending at ``time``, oldest first."""
        idx = (self._head - self._count + np.arange(self._count)) % self.capacity
        t = self._t[idx]
        keep = t >= time - self.window - TIME_SLACK
        return t[keep], self._xy[idx[keep]]

    def update(self, time: float, current) -> VivState:
        """The state at simulated time ``time`` [s] over the window ending then, in-line and
        cross-flow relative to ``current``: the nodal current (n, 2) [m/s], a vector (2,)
        [m/s] or a direction [deg from x]."""
        self._cadence.advance(time)
        t, xy = self._window(time)
        k = t.size
        zeros = np.zeros(len(ROWS))
        if k < MIN_SAMPLES:
            return VivState(float(time), zeros.astype(int), zeros, zeros, zeros,
                            zeros.astype(int), int(k), float(t[-1] - t[0]) if k else 0.0)
        inline, cross = split_directions(xy, current)
        series = {"crossflow": cross, "inline": inline}
        dt = float(t[-1] - t[0]) / (k - 1)
        rows = [summarise_direction(series[r], self.modes, dt, self.diameter,
                                    self.mass_per_length) for r in ROWS]
        node = np.array([r.max_rms_node for r in rows], dtype=int)
        return VivState(float(time),
                        np.array([r.dominant_mode or 0 for r in rows], dtype=int),
                        np.array([r.dominant_frequency_hz or 0.0 for r in rows]),
                        np.array([r.max_rms_a_over_d for r in rows]),
                        self.elevation[node], node, int(k), float(t[-1] - t[0]))
