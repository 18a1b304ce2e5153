"""The Simulator's inputs (a part of :class:`~.simulator.Simulator`): validation, changes, ramps.

An input is checked before it touches the state: finite numbers, a current the field accepts,
a flow short of divergence, a top tension that leaves T_e positive and within the wall's
limit, a static state under it that is plausible (:class:`~.static_admission.StaticAdmission`,
reason ``implausible_static_state``); a refused input raises a ``ValueError`` subclass and
changes nothing (the ``check_*`` methods validate without applying). An applied change
rebuilds the matrices it moves, tells the load hooks (``CHANGE_*``) and adds the jump it makes
in the consistent acceleration (second order kept, docs/physics.md §8). A current or flow
ramps linearly (:class:`~.inputs.Ramp`): :meth:`SimulatorInputs.tick_ramps` brings it to each
step's t_{n+1-af}. The state these methods change is the simulator's (:mod:`.simulator`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ..loads import hydrodynamics as hyd
from ..loads.current_field import CurrentField, CurrentQuadrature, union_breaks
from ..loads.load_hook import INPUT_NAMES
from ..loads.tension_variation import TensionVariation
from ..loads.top_motion import TopMotion
from ..structure.dynamic_system import (DRAG_REFRESH, FLOW_REBUILD, check_tension_and_flow,
                                        flow_change_force)
from ..structure.effective_tension import TensionError, check_top_tension_limit
from ..structure.riser import Riser
from .inputs import InputError, Ramp, finite_number
from .integrator import csr_matvec_add

#: What the load hooks are told has changed
#: (:meth:`~riser_ros.model.loads.load_hook.LoadHook.inputs_changed`).
CHANGE_CURRENT, CHANGE_FLOW, CHANGE_TENSION, CHANGE_COEFFICIENTS, CHANGE_RESET = (
    frozenset({name}) for name in ("current", "flow_rate", "top_tension", "coefficients", "reset"))
assert CHANGE_CURRENT | CHANGE_FLOW | CHANGE_TENSION | CHANGE_COEFFICIENTS | CHANGE_RESET \
    == INPUT_NAMES


class SimulatorInputs:
    """The inputs of :class:`~.simulator.Simulator` (a base class of it)."""

    # -- the current: a field, its ramp, its Gauss points (loads/current_field.py) --------
    def _point_buffers(self) -> None:
        """The step's work arrays at the current's points (2, n_g) and the interpolation
        v(z_g) = Q v of both planes in one product."""
        q = self._quad
        self._vg = np.zeros((2, q.size))
        self._vg_flat = self._vg.reshape(-1)
        self._vr = np.zeros((2, q.size))
        self._vr0, self._vr1 = self._vr[0], self._vr[1]
        self._spd = np.zeros(q.size)
        self._interp = csr_matvec_add(sp.block_diag([q.interp, q.interp], format="csr"))
        self._version += 1

    def _fit_quadrature(self, breaks: np.ndarray) -> bool:
        """Gauss points for the interior edges ``breaks`` (m,) [m] of the current; True if
        they changed (the matrices must then be rebuilt)."""
        if self._quad.fits(breaks):
            return False
        self._quad = CurrentQuadrature(self.riser.z, breaks)
        self._point_buffers()
        return True

    def _stack(self, field: CurrentField) -> np.ndarray:
        """A field at the nodes and at the points, plane-major (2, n_nodes + n_g) [m/s]."""
        return np.hstack([field.values(self.riser.z).T, self._quad.current(field)])

    def _present_field(self) -> CurrentField:
        """The current acting now (during a ramp: between its ends)."""
        if self._ramp_fields is None:
            return self._field
        return self._ramp_fields[0].blend(self._ramp_fields[1], self._ramp_s)

    def _show(self, stack: np.ndarray) -> None:
        """Make ``stack`` (see :meth:`_stack`) the present current; the hooks are told."""
        nn = self.riser.n_nodes
        self._current = stack[:, :nn].T
        self._c_pts = np.ascontiguousarray(stack[:, nn:])
        self._set_current_arrays()

    def _set_current_arrays(self, changed: frozenset[str] | None = CHANGE_CURRENT) -> None:
        """The step's arrays of the present current; then the hooks are told ``changed``."""
        inertia = self._inertia()
        self._extra = None if inertia is None else np.ascontiguousarray(inertia)
        self._version += 1
        if changed:
            self._notify(changed)

    def _inertia(self) -> np.ndarray | None:
        """Current-acceleration force (1 + C_a) rho_w A_o dc/dt at the points (2, n_g) [N/m],
        or None."""
        if self._current_rate is None or not np.any(self._current_rate):
            return None
        p = self.riser.props
        return ((1.0 + self.config.hydro.added_mass_coefficient) * p.water_density
                * p.outer_area * self._current_rate)

    # -- the inputs: validated, then applied with the acceleration jump ------------------
    def set_current(self, current, ramp_time: float = 0.0) -> None:
        """Set the current: a vector (c_x, c_y) [m/s] over the configured band of elevations,
        a K x 3 table (z [m], c_x, c_y [m/s]) read by ``current.profile_interpolation``, nodal
        values (n_nodes, 2) [m/s] (linear between the nodes) or a
        :class:`~riser_ros.model.loads.current_field.CurrentField`; reached linearly over
        ``ramp_time`` [s] (0: at once), with the inertia force of dc/dt. The loads integrate
        the current as given over each element."""
        c = self.config.current
        new = CurrentField.from_input(self.riser.z, current, c.z_min, c.z_max,
                                      c.profile_interpolation)
        ramp_time = finite_number(ramp_time, "ramp_time")
        if ramp_time < 0:
            raise InputError(f"ramp_time must be >= 0, got {ramp_time}")
        self.check_static(current=new, what="current")
        before = self._consistent_acceleration()
        if ramp_time > 0:
            start = self._present_field()
            refit = self._fit_quadrature(union_breaks(start, new))
            s0, s1 = self._stack(start), self._stack(new)
            ramp = Ramp(self.time, self.time + ramp_time, s0, s1)
            self._ramps["current"] = ramp
            self._ramp_fields, self._ramp_s = (start, new), 0.0
            self._current_rate = np.ascontiguousarray(ramp.rate()[:, self.riser.n_nodes:])
            self._apply_current(new, s1, refit)  # the implicit drag damping of the end value
            self._show(s0)                       # the ramp starts from the present current
        else:
            self._ramps.pop("current", None)
            self._ramp_fields, self._current_rate = None, None
            refit = self._fit_quadrature(new.breaks)
            self._apply_current(new, self._stack(new), refit)
        self._add_acceleration_jump(before)

    def set_current_speed(self, speed: float, direction_deg: float = 0.0,
                          ramp_time: float = 0.0) -> None:
        """Uniform current of ``speed`` [m/s] towards ``direction_deg`` [deg from x] over the
        configured band of elevations."""
        speed = finite_number(speed, "current speed")
        direction_deg = finite_number(direction_deg, "current direction")
        th = math.radians(direction_deg)
        self.set_current((speed * math.cos(th), speed * math.sin(th)), ramp_time)

    def _apply_current(self, field: CurrentField, stack: np.ndarray, refit: bool) -> None:
        """Make ``field`` (``stack`` its values, see :meth:`_stack`) the current; rebuild the
        matrices if the points changed (``refit``) or the speed moved by DRAG_REFRESH."""
        self._field = field
        nn = self.riser.n_nodes
        speed = np.hypot(stack[0, nn:], stack[1, nn:])
        ref = max(float(speed.max(initial=0.0)), float(self._drag_speed.max(initial=0.0)),
                  1e-12)
        if refit or np.abs(speed - self._drag_speed).max(initial=0.0) > DRAG_REFRESH * ref:
            self._drag_speed = speed
            self._build()
        self._show(stack)

    def set_flow_rate(self, flow_rate: float, ramp_time: float | None = None) -> None:
        """Set the internal volumetric flow rate [m^3/s], positive up, reached linearly over
        ``ramp_time`` [s] (default ``flow.ramp_time``). A flow at or beyond divergence raises
        :class:`DivergenceError`; the simulator keeps its previous flow."""
        q, ramp, accel = self.check_flow_rate(flow_rate, ramp_time)
        before = self._consistent_acceleration()
        if ramp > 0:
            self._ramps["flow"] = Ramp(self.time, self.time + ramp, self._flow_rate, q)
            self._flow_accel = accel
        else:
            self._ramps.pop("flow", None)
            self._flow_rate, self._flow_accel = q, 0.0
        self._build()
        self._notify(CHANGE_FLOW)
        self._add_acceleration_jump(before)

    def check_flow_rate(self, flow_rate: float, ramp_time: float | None = None,
                        top_tension: float | None = None) -> tuple[float, float, float]:
        """Validate a flow rate [m^3/s] and its ramp [s] as :meth:`set_flow_rate` would, with
        the present (or the given) top tension [N]; returns (rate [m^3/s], ramp [s], dU/dt
        [m/s^2]) or raises without touching the state."""
        q = finite_number(flow_rate, "flow rate")
        ramp = self.config.flow.ramp_time if ramp_time is None else finite_number(
            ramp_time, "ramp_time")
        if ramp < 0:
            raise InputError(f"ramp_time must be >= 0, got {ramp}")
        top = self._top_tension if top_tension is None else top_tension
        top -= self.config.riser.tension_amplitude     # the minimum of its cycle
        accel = 0.0
        if ramp > 0:
            accel = self.riser.props.flow_speed(q - self._flow_rate) / ramp
        check_tension_and_flow(self.riser, top, q, accel)
        if ramp > 0:
            check_tension_and_flow(self.riser, top, self._flow_rate, accel)
        self.check_static(top_tension=top_tension, flow_rate=q,
                          what=f"flow rate {q:.6g} m^3/s")
        return q, ramp, accel

    def check_top_tension(self, top_tension: float) -> float:
        """Validate a wall top tension [N] as :meth:`set_top_tension` would; returns it."""
        t = finite_number(top_tension, "top tension")
        check_top_tension_limit(self.config.riser.top_tension_limit(), t,
                                self.config.riser.tension_amplitude)
        check_tension_and_flow(self.riser, t - self.config.riser.tension_amplitude,
                               self._flow_rate, self._flow_accel)
        self.check_static(top_tension=t, what=f"top tension {t:.6g} N")
        return t

    def check_static(self, current=None, top_tension: float | None = None,
                     flow_rate: float | None = None, drag_coefficient: float | None = None,
                     what: str = "input") -> None:
        """Refuse (:class:`~.static_admission.ImplausibleInputError`, reason
        ``implausible_static_state``) inputs whose static state is implausible: ``current``
        (a field or any :meth:`set_current` input), wall ``top_tension`` [N], ``flow_rate``
        [m^3/s], ``drag_coefficient`` [-]; None: the present (a ramp's end) value."""
        c = self.config.current
        field = self._field if current is None else CurrentField.from_input(
            self.riser.z, current, c.z_min, c.z_max, c.profile_interpolation)
        top = self._top_tension if top_tension is None else top_tension
        ramp = self._ramps.get("flow")
        q = (self._flow_rate if ramp is None else float(ramp.end)) if flow_rate is None \
            else flow_rate
        p = self.riser.props
        kd = self._kd if drag_coefficient is None else hyd.drag_factor(
            p.water_density, drag_coefficient, p.outer_diameter)
        self._admission.check(self.riser, field, top, p.flow_speed(q), kd, what)

    def set_top_tension(self, top_tension: float) -> None:
        """Set the applied wall top tension [N]; a tension that leaves T_e non-positive anywhere
        raises :class:`TensionError`, one that brings divergence :class:`DivergenceError`."""
        t = self.check_top_tension(top_tension)
        before = self._consistent_acceleration()
        self._top_tension = t
        self._build()
        self._notify(CHANGE_TENSION)
        self._add_acceleration_jump(before)

    def set_tension_variation(self, amplitude: float, period: float) -> None:
        """Vary the top tension as T_top + amplitude sin(2 pi t / period) [N, s] from the next
        step (amplitude 0: constant). An amplitude that is negative, not below T_top or that
        leaves T_e non-positive at the cycle's minimum raises (:class:`TensionError`) before
        the state is touched."""
        a = self.check_tension_variation(amplitude)
        per = finite_number(period, "riser.tension_period")
        if per <= 0:
            raise InputError(f"riser.tension_period must be > 0, got {per} s")
        self.config = self.config.replace(**{"riser.tension_amplitude": a,
                                             "riser.tension_period": per})
        before = self._consistent_acceleration()
        if self._tension is not None:
            self._tension.set_variation(a, per)
            if a == 0.0 and not self._tension.feedback:
                self.remove_hook(self._tension)
                self._tension = None
                if self._tension_offset:
                    self.refactor(self._top_tension)
        elif a > 0.0:
            others = self.hooks
            for hook in others:
                self.remove_hook(hook)
            self._tension = TensionVariation(self)
            for hook in (self._tension, *others):  # first: it writes the constant loads whole
                self.add_hook(hook)
        self._add_acceleration_jump(before)

    def check_tension_variation(self, amplitude: float, top_tension: float | None = None
                                ) -> float:
        """Validate a tension amplitude [N] about the present (or the given) top tension [N]
        as :meth:`set_tension_variation` would; returns it."""
        a = finite_number(amplitude, "riser.tension_amplitude")
        top = self._top_tension if top_tension is None else top_tension
        if a < 0:
            raise InputError(f"riser.tension_amplitude must be >= 0, got {a} N")
        if a >= top:
            raise TensionError(f"riser.tension_amplitude {a:.6g} N must be below the top "
                               f"tension {top:.6g} N")
        check_top_tension_limit(self.config.riser.top_tension_limit(), top, a)
        check_tension_and_flow(self.riser, top - a, self._flow_rate, self._flow_accel)
        return a

    def set_coefficients(self, drag_coefficient: float | None = None,
                         added_mass_coefficient: float | None = None) -> None:
        """Change C_D and/or C_a [-] without a restart (the matrices are rebuilt)."""
        changes = {}
        if drag_coefficient is not None:
            changes["hydro.drag_coefficient"] = finite_number(drag_coefficient, "C_D")
        if added_mass_coefficient is not None:
            changes["hydro.added_mass_coefficient"] = finite_number(added_mass_coefficient, "C_a")
        if not changes:
            return
        cfg = self.config.replace(**changes)  # validates ranges
        self.check_static(drag_coefficient=cfg.hydro.drag_coefficient,
                          what=f"hydro.drag_coefficient {cfg.hydro.drag_coefficient:.6g}")
        before = self._consistent_acceleration()
        self.config = cfg
        self.riser = Riser(cfg)
        self._build()
        self._set_current_arrays(CHANGE_COEFFICIENTS)
        self._add_acceleration_jump(before)

    def set_top_offset(self, x: float, y: float, ramp_time: float | None = None) -> None:
        """Move the mean offset of the top pin (the vessel) to (x, y) [m], reached over
        ``ramp_time`` [s] (default ``top.ramp_time``; 0: a step) along a smooth ramp, on top of
        the configured harmonic motion (:mod:`~riser_ros.model.loads.top_motion`). A value
        that is not finite, a negative ramp or |offset| beyond ``top.max_offset`` raises an
        InputError (``OffsetError``, reason ``absurd_offset``) before the state is touched."""
        top = self._top if self._top is not None else TopMotion(self)
        ramp = self.config.top.ramp_time if ramp_time is None else ramp_time
        target, ramp = top.check_offset(x, y, ramp)
        if self._top is None and not np.any(target):
            return  # the top stays at rest
        before = self._consistent_acceleration()
        if self._top is None:
            self._top = top
            self.add_hook(top)
        top.move(self.time, target, ramp)
        self._add_acceleration_jump(before)

    def _add_acceleration_jump(self, before: np.ndarray) -> None:
        """After an input change at t_n, add the jump it makes in the consistent acceleration
        M^-1 (F - C v - K u) (``before``: its value under the old inputs, (n, 2) [m/s^2]) to
        the algorithmic acceleration. A load that jumps while a_n keeps its old value costs
        the generalized-alpha scheme (rho_inf < 1) its second order: the velocity error of
        the first steps is O(dt) and stays. With the jump added a_n is as consistent as after
        a fresh start; without a jump the correction is zero."""
        delta = self._consistent_acceleration() - before
        self._a += delta
        self._a_prev += delta[:self.riser.n_t].T

    # -- the ramps (current, flow), stepped before each step -----------------------------
    def tick_ramps(self) -> None:
        """Bring the ramped inputs to the next step's t_{n+1-af} (:meth:`ramp_inputs`); a ramp
        that ends there takes its end value, with the acceleration jump. Called before every
        step while a ramp runs: by the numpy loop and, with hooks or at a ramp's end, by the
        compiled step (which ramps the inputs itself otherwise)."""
        t_mid = self.time + (1.0 - self.params.alpha_f) * self.dt
        ending = any(t_mid >= ramp.t1 for ramp in self._ramps.values())
        before = self._consistent_acceleration() if ending else None
        self.ramp_inputs(t_mid)
        done = [name for name, ramp in self._ramps.items() if t_mid >= ramp.t1]
        for name in done:
            ramp = self._ramps.pop(name)
            if name == "current":
                end = self._ramp_fields[1]
                self._ramp_fields, self._current_rate = None, None
                refit = self._fit_quadrature(end.breaks)
                self._apply_current(end, self._stack(end), refit)
            else:
                self._flow_rate, self._flow_accel = float(ramp.end), 0.0
                self._build()
                self._notify(CHANGE_FLOW)
        if before is not None:
            self._add_acceleration_jump(before)

    def ramp_inputs(self, t_mid: float) -> None:
        """The ramped inputs at ``t_mid`` [s] (a step's t_{n+1-af}): the current shown, the
        flow rate with its load correction (the matrices rebuilt when it has moved by
        FLOW_REBUILD of the ramp's speed change); the hooks are told. The compiled step calls
        it when its own ramps stop, to leave the inputs where the kernel left them."""
        for name, ramp in self._ramps.items():
            if name == "current":
                self._ramp_s = min(max((t_mid - ramp.t0) / (ramp.t1 - ramp.t0), 0.0), 1.0)
                self._show(ramp.value(t_mid))
            else:
                self._flow_rate = float(ramp.value(t_mid))
                span = abs(self.riser.props.flow_speed(ramp.end - ramp.start))
                if abs(self.riser.props.flow_speed(self._flow_rate) - self._built_flow_speed) \
                        > FLOW_REBUILD * span:
                    self._build()
                self._flow_ramp_correction()
                self._notify(CHANGE_FLOW)

    def _flow_ramp_correction(self) -> None:
        """During a flow ramp the matrices are rebuilt only every FLOW_REBUILD of the ramp's
        speed change; in between, :func:`flow_change_force` at the predicted state of
        t_{n+1-af} (second order) is added to the constant loads."""
        f = self.op.f_const
        np.copyto(f, self._f_const_base)
        u_now = self.riser.props.flow_speed(self._flow_rate)
        if u_now == self._built_flow_speed:
            return
        nt, tau = self.riser.n_t, (1.0 - self.params.alpha_f) * self.dt
        u, v, a = self._u[:nt], self._v[:nt], self._a[:nt]
        f[:, :nt] += flow_change_force(self.riser, u_now, self._built_flow_speed,
                                       self._rayleigh_a1, u + tau * v + 0.5 * tau**2 * a,
                                       v + tau * a).T

    # -- the drag scale a hook sets (VIV drag amplification) ----------------------------
    def set_drag_scale(self, scale: np.ndarray) -> None:
        """Set :attr:`drag_scale` (n_nodes - 2,) [-], finite and >= 0; it acts from the next
        step on the explicit part of the drag (the implicit damping keeps k, no refactoring)."""
        s = np.asarray(scale, dtype=float)
        if s.shape != self._drag_scale.shape:
            raise ValueError(f"drag scale of shape {s.shape}: expected {self._drag_scale.shape}")
        if not math.isfinite(float(s.sum())) or s.min() < 0.0:
            raise ValueError("the drag scale must be finite and >= 0")
        np.copyto(self._drag_scale, s)
        self._scale_points()

    def _scale_points(self) -> None:
        """k_g = k s(z_g) [kg/m^2] at the points: the drag scale linear between the nodes, 1
        at the pinned ends."""
        s = np.ones(self.riser.n_nodes)
        s[1:-1] = self._drag_scale
        self._k_pts = self._kd * (self._quad.hat @ s)
        self._version += 1
