"""The moving top pin: a prescribed horizontal displacement of the top node (docs/physics.md §5).

A top-tensioned riser hangs from a floating vessel; its top pin follows the vessel's mean
offset and its wave-frequency surge and sway::

    X(t) = X_0(t) + A sin(2 pi t / T) e(theta)       (2,) [m] in x, y

with X_0 the mean offset (``top.offset_x``, ``top.offset_y``, moved by
:meth:`Simulator.set_top_offset` or the ``vessel_offset`` topic, reached over
``top.ramp_time`` along a quintic that matches the offset's present velocity and
acceleration at the start and comes to rest at the end; 0 = a step), A ``top.motion_amplitude``,
T ``top.motion_period``, theta ``top.motion_direction``.

An inhomogeneous boundary condition, not a spring: the top translation u_N = X is known, the
free DOFs f obey M_ff a + C_ff v + K_ff u = F - (M_fc Xdd + C_fc Xd + K_fc X), with the coupling
columns M_fc, C_fc, K_fc of the top translation (from the last element's matrices: consistent
mass including the added mass, bending and geometric stiffness with T_e - m_i U^2, Rayleigh
damping a0 M + a1 K and the Coriolis matrix). The load is evaluated at t_{n+1-af}, where the
generalized-alpha equilibrium sits, so the scheme stays second order. The top node's drag uses
the relative velocity c - Xd (the riser moves through the water). The outputs (the top node's
displacement, the bending moment next to it) include X; the static state is the static solution
with the prescribed top displacement.

:class:`TopMotion` is a load hook (:mod:`.load_hook`): ``before_solve`` adds the top node's drag
to the nodal loads and the coupling load to the step's DOF loads ``sim.dof_force`` (zeroed by
the step before the hooks run).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse.linalg as spla

from ..solver.inputs import InputError, finite_number
from ..structure import elements as el
from ..structure.outputs import bending_moments, fibre_stress, nodal_displacements
from ..structure.statics import StaticState

if TYPE_CHECKING:
    from ..config import Config
    from ..solver.simulator import Simulator
    from ..structure.riser import Riser

#: The hook is refreshed when one of these inputs changes (they change the coupling columns).
_REBUILT = frozenset({"flow_rate", "top_tension", "coefficients", "reset"})


class OffsetError(InputError):
    """A top offset beyond ``top.max_offset`` (reason ``absurd_offset``)."""

    def __init__(self, text: str) -> None:
        super().__init__(text, "absurd_offset")


def configured(config: "Config") -> bool:
    """Whether the configuration moves the top (an offset or a harmonic motion)."""
    t = config.top
    return bool(t.offset_x or t.offset_y or t.motion_amplitude)


@dataclass(frozen=True)
class Coupling:
    """Coupling of the top translation u_N with the free DOFs of one plane: ``rows`` (3,) the
    free indices of (u_{N-1}, u_z,N-1, u_z,N); the columns mass (3,) [kg], damping (3,)
    [kg/s] and stiffness (3,) [N/m] (the rotation rows per radian), so that the free DOFs feel
    -(mass Xdd + damping Xd + stiffness X) [N]; ``curvature`` [1/m^2]: nodal u_zz at node N-1
    per metre of X."""

    rows: np.ndarray
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    curvature: float


def top_coupling(riser: "Riser", t_eff: np.ndarray, flow_speed: float) -> Coupling:
    """The coupling columns for the nodal effective tension t_eff (n_nodes,) [N] and internal
    flow speed [m/s], as :mod:`~riser_ros.model.structure.dynamic_system` assembles the free-DOF
    matrices: the last element's M = int m N^T N, K = int EI N''^T N'' + int (T_e - m_i U^2)
    N'^T N', C = a0 M + a1 K + int 2 m_i U N^T N' (a0, a1 of :meth:`Riser.rayleigh`), column of
    the local DOF u_N."""
    p = riser.props
    h = riser.h[-1:]
    t_eff = np.asarray(t_eff, float)
    m = el.beam_mass(h, np.array([p.transverse_mass]))[0]
    k = (el.beam_bending(h, np.array([p.bending_stiffness]))[0]
         + el.beam_geometric(h, el.at_gauss(t_eff[-2:] - p.contents_mass * flow_speed**2))[0])
    a0, a1 = riser.rayleigh(t_eff)
    c = a0 * m + a1 * k + el.beam_gyroscopic(h, np.array([2.0 * p.contents_mass
                                                          * flow_speed]))[0]
    local = [0, 1, 3]   # (u_{N-1}, u_z,N-1, u_z,N); local 2 is u_N
    _, _, d2 = el.hermite(np.array([0.0]), h)
    n_t = riser.n_t
    return Coupling(np.array([n_t - 3, n_t - 2, n_t - 1]), m[local, 2].copy(),
                    c[local, 2].copy(), k[local, 2].copy(), 0.5 * float(d2[0, 0, 2]))


class _Offset:
    """The mean offset X_0(t) (2,) [m]: held, or on its way from (x0, v0, a0) at t0 to x1 at
    rest at t0 + tau along the quintic Hermite blend."""

    def __init__(self, x: np.ndarray) -> None:
        self.t0, self.tau = 0.0, 0.0
        self.x0 = self.x1 = np.asarray(x, float)
        self.v0 = self.a0 = np.zeros(2)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X_0, dX_0/dt, d2X_0/dt2) at t [s]: [m], [m/s], [m/s^2]."""
        if self.tau <= 0.0 or t >= self.t0 + self.tau:
            return self.x1, np.zeros(2), np.zeros(2)
        tau, s = self.tau, max(t - self.t0, 0.0) / self.tau
        # quintic Hermite basis on [0, 1]: value, slope, curvature at 0; value at 1
        h = (1 - 10 * s**3 + 15 * s**4 - 6 * s**5, s - 6 * s**3 + 8 * s**4 - 3 * s**5,
             0.5 * (s**2 - 3 * s**3 + 3 * s**4 - s**5), 10 * s**3 - 15 * s**4 + 6 * s**5)
        d1 = (-30 * s**2 + 60 * s**3 - 30 * s**4, 1 - 18 * s**2 + 32 * s**3 - 15 * s**4,
              0.5 * (2 * s - 9 * s**2 + 12 * s**3 - 5 * s**4), 30 * s**2 - 60 * s**3 + 30 * s**4)
        d2 = (-60 * s + 180 * s**2 - 120 * s**3, -36 * s + 96 * s**2 - 60 * s**3,
              0.5 * (2 - 18 * s + 36 * s**2 - 20 * s**3), 60 * s - 180 * s**2 + 120 * s**3)
        terms = (self.x0, self.v0 * tau, self.a0 * tau**2, self.x1)
        x = sum(b * v for b, v in zip(h, terms))
        v = sum(b * v for b, v in zip(d1, terms)) / tau
        a = sum(b * v for b, v in zip(d2, terms)) / tau**2
        return x, v, a

    def move(self, t: float, target: np.ndarray, tau: float) -> None:
        """From the state at t [s], go to ``target`` (2,) [m] over tau [s] (0: at once)."""
        x, v, a = self.at(t)
        self.t0, self.tau = t, tau
        self.x0, self.v0, self.a0 = (x, v, a) if tau > 0 else (target, np.zeros(2),
                                                              np.zeros(2))
        self.x1 = np.asarray(target, float)


class TopMotion:
    """The prescribed top displacement of a :class:`Simulator` (a load hook; see the module
    docstring). Built from ``sim.config.top``; :meth:`Simulator.set_top_offset` moves it."""

    adds_dof_loads = True

    def __init__(self, sim: "Simulator") -> None:
        t = sim.config.top
        self.limit = t.limit(sim.config.riser.length)
        self._offset = _Offset(np.array([t.offset_x, t.offset_y]))
        th = math.radians(t.motion_direction)
        self._amp = t.motion_amplitude * np.array([math.cos(th), math.sin(th)])
        self._omega = 2.0 * math.pi / t.motion_period
        self._harmonic = bool(t.motion_amplitude)
        self._tau = (1.0 - sim.params.alpha_f) * sim.dt
        self._avx = np.zeros((3, 2))   # (Xdd, Xd, X) of the step, rows [m/s^2, m/s, m]
        self._refresh(sim, _REBUILT | {"current"})

    # -- the motion -------------------------------------------------------------------------
    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X, Xd, Xdd) (2,) each at time t [s]: [m], [m/s], [m/s^2]."""
        avx = self._fill(t, np.zeros((3, 2)))
        return avx[2], avx[1], avx[0]

    def _fill(self, t: float, avx: np.ndarray) -> np.ndarray:
        """(Xdd, Xd, X) at t [s] into avx (3, 2)."""
        off = self._offset
        if off.tau <= 0.0 or t >= off.t0 + off.tau:
            avx[:2] = 0.0
            avx[2] = off.x1
        else:
            x, v, a = off.at(t)
            avx[0], avx[1], avx[2] = a, v, x
        if self._harmonic:
            w = self._omega
            s, c = math.sin(w * t), math.cos(w * t)
            avx[0] -= (w * w * s) * self._amp
            avx[1] += (w * c) * self._amp
            avx[2] += s * self._amp
        return avx

    @property
    def offset_target(self) -> np.ndarray:
        """The mean offset being held or ramped to (2,) [m]."""
        return self._offset.x1.copy()

    def check_offset(self, x: float, y: float, ramp_time: float) -> tuple[np.ndarray, float]:
        """Validate an offset (x, y) [m] and its ramp [s]: finite, |offset| <= the limit,
        ramp >= 0; returns (offset (2,), ramp) or raises an InputError before anything
        changes."""
        target = np.array([finite_number(x, "top offset x"), finite_number(y, "top offset y")])
        ramp = finite_number(ramp_time, "top ramp_time")
        if ramp < 0:
            raise InputError(f"top ramp_time must be >= 0, got {ramp}")
        size = float(np.hypot(*target))
        if size > self.limit:
            raise OffsetError(f"top offset |({target[0]:.6g}, {target[1]:.6g})| = {size:.6g} m "
                              f"beyond top.max_offset ({self.limit:.6g} m)")
        return target, ramp

    def move(self, t: float, target: np.ndarray, ramp: float) -> None:
        """From time t [s] go to the mean offset ``target`` (2,) [m] over ``ramp`` [s]."""
        self._offset.move(t, target, ramp)
        self._held_load = np.outer(self._offset.x1, self.coupling.stiffness)

    # -- loads ------------------------------------------------------------------------------
    def _refresh(self, sim: "Simulator", changed: frozenset[str]) -> None:
        if changed & _REBUILT:
            self.coupling = cp = top_coupling(sim.riser, sim.effective_tension,
                                              sim.riser.props.flow_speed(sim.flow_rate))
            self._cmat = np.stack([cp.mass, cp.damping, cp.stiffness])   # (3, 3)
            self._cols = slice(int(cp.rows[0]), int(cp.rows[-1]) + 1)
            # the load (2, 3) of the held offset, and per sin / cos of the harmonic motion
            w = self._omega
            self._held_load = np.outer(self._offset.x1, cp.stiffness)
            self._load_sin = np.outer(self._amp, cp.stiffness - w * w * cp.mass)
            self._load_cos = np.outer(self._amp, w * cp.damping)
            self._kd = sim.drag_factor
        if changed & (_REBUILT | {"current"}):
            self._c_top = sim.current[-1].copy()

    def inputs_changed(self, sim: "Simulator", changed: frozenset[str]) -> None:
        """Refresh the coupling (flow, tension, coefficients, reset) or the current at the
        top; a reset ends a ramp at its present value, as the simulator's own ramps."""
        if "reset" in changed:
            x, _, _ = self._offset.at(sim.time)
            self._offset.move(sim.time, x, 0.0)
        self._refresh(sim, changed)

    def _drag_change(self, vx: float, vy: float) -> np.ndarray:
        """Top-node drag with the relative velocity c - v for v = (vx, vy) [m/s] minus the
        still-node drag k |c| c (2,) [N/m]."""
        c = self._c_top
        rx, ry = c[0] - vx, c[1] - vy
        sr, sc = self._kd * math.hypot(rx, ry), self._kd * math.hypot(c[0], c[1])
        return np.array([sr * rx - sc * c[0], sr * ry - sc * c[1]])

    def dof_load(self, t: float) -> np.ndarray:
        """-(M_fc Xdd + C_fc Xd + K_fc X) at time t [s] on ``coupling.rows``, (3, 2) [N]."""
        return -(self._cmat.T @ self._fill(t, np.zeros((3, 2))))

    def before_solve(self, sim: "Simulator", force: np.ndarray) -> None:
        """At t_{n+1-af}: the top node's drag on c - Xd into force (2, n_nodes) [N/m]; the
        coupling load into the step's constant loads (until after_solve)."""
        t = sim.time + self._tau
        off = self._offset
        block = sim.dof_force[:, self._cols]    # a view (2, 3), zeroed by the step
        if off.tau > 0.0 and t < off.t0 + off.tau:   # a ramp: the general path
            avx = self._fill(t, self._avx)
            block -= avx.T @ self._cmat
            vx, vy = float(avx[1, 0]), float(avx[1, 1])
        else:                                         # held offset: linear in sin, cos
            block -= self._held_load
            vx = vy = 0.0
            if self._harmonic:
                w = self._omega
                s, c = math.sin(w * t), math.cos(w * t)
                block -= s * self._load_sin + c * self._load_cos
                vx, vy = w * c * self._amp[0], w * c * self._amp[1]
        if self._kd:
            force[:, -1] += self._drag_change(vx, vy)

    def after_solve(self, sim: "Simulator") -> None:
        """Nothing to update: the motion is prescribed."""

    def present_load(self, sim: "Simulator", force: np.ndarray) -> None:
        """The top node's drag change at the present time t_n into force (2, n_nodes) [N/m]
        (the DOF load goes in by :meth:`dof_load`)."""
        _, v, _ = self.state(sim.time)
        force[:, -1] += self._drag_change(float(v[0]), float(v[1]))

    # -- outputs ----------------------------------------------------------------------------
    def kernel_terms(self) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
        """What the compiled step (solver/compiled_step.py) reads of this hook: parameters (7,)
        (ramp start [s] and time [s], omega [rad/s], harmonic flag, tau [s], the drag factor, the
        first coupled column), the offset ramp and motion (6,) (x0, v0, a0, x1, amplitude, top
        drag coefficient) and the coupling matrices (coupling, held load, sine and cosine loads)."""
        off = self._offset
        params = np.array([off.t0, off.tau, self._omega, 1.0 if self._harmonic else 0.0,
                           self._tau, float(self._kd), float(self._cols.start)])
        vec = np.array([off.x0, off.v0, off.a0, off.x1, self._amp, self._c_top], float)
        mats = tuple(np.ascontiguousarray(m, float) for m in
                     (self._cmat, self._held_load, self._load_sin, self._load_cos))
        return params, vec, mats

    def add_to_displacements(self, t: float, d: np.ndarray, rate: bool = False) -> np.ndarray:
        """Nodal displacements (n_nodes, 3) [m] (``rate``: velocities [m/s]) with the top
        node's X (Xd) added in place; returns d."""
        x, v, _ = self.state(t)
        d[-1, :2] += v if rate else x
        return d

    def add_to_moments(self, t: float, riser: "Riser", moments: np.ndarray) -> np.ndarray:
        """Bending moments (n_nodes, 2) [N m] with the share of X at node N-1 added in place."""
        x, _, _ = self.state(t)
        moments[-2] += riser.props.bending_stiffness * self.coupling.curvature * x
        return moments

    def static_state(self, riser: "Riser", st: StaticState, t: float,
                     flow_speed: float) -> StaticState:
        """The static state ``st`` (solved with the top at rest at 0) with the top displaced
        to X(t): K_ff u = P f - K_fc X (statics is linear, so st plus the lifting
        -K_ff^-1 K_fc X)."""
        x, _, _ = self.state(t)
        if not np.any(x):
            return st
        cp = top_coupling(riser, st.effective_tension, flow_speed)
        col = np.zeros(riser.n_t)
        col[cp.rows] = -cp.stiffness
        lift = spla.splu(riser.stiffness(st.effective_tension, flow_speed).tocsc()).solve(col)
        u = st.transverse + np.outer(lift, x)
        d = nodal_displacements(riser, u, st.axial)
        d[-1, :2] += x
        moments = bending_moments(riser, u)
        moments[-2] += riser.props.bending_stiffness * cp.curvature * x
        return replace(st, transverse=u, displacement=d, bending_moment=moments,
                       stress=fibre_stress(riser, st.wall_tension, moments))


__all__ = ["TopMotion", "OffsetError", "Coupling", "top_coupling", "configured"]
