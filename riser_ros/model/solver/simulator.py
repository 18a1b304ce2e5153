"""The Simulator: owns the dynamic state and advances it by whole steps of ``solver.dt``.

Inputs (current, flow rate, top tension, hydrodynamic coefficients) are validated before the
state is touched; a rejected input raises a ``ValueError`` subclass and leaves the simulator as
it was. The effective matrix is factored once and refactored only when an input changes it
(flow rate, top tension, coefficients, or the current speed by more than a quarter, which moves
the implicit drag damping). A state that becomes non-finite raises
:class:`NonFiniteStateError` at the end of :meth:`Simulator.step`; :meth:`Simulator.reset`
returns to the static state.

The step is :meth:`Simulator.step`, the one loop of the model: drag predictor, Morison drag,
end loads, the load hooks (:mod:`~riser_ros.model.loads.load_hook`; VIV is one), the inertia of an
accelerating current, the generalized-alpha solve. It has two kernels (``solver.kernel``): the
numpy loop here, the reference, and the compiled one (:mod:`.compiled_step`, Numba), which does
the same steps many per call; a hook without a compiled piece makes the step use numpy.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..loads import hydrodynamics as hyd
from ..loads.current_field import CurrentField, CurrentQuadrature, union_breaks
from ..loads.load_hook import INPUT_NAMES, LoadHook, LoadHooks
from ..loads.tension_variation import TensionVariation
from ..loads.tension_variation import configured as tension_configured
from ..loads.top_motion import TopMotion
from ..loads.top_motion import configured as top_motion_configured
from ..structure.dynamic_system import (DRAG_REFRESH, FLOW_REBUILD, assemble_system,
                                        check_tension_and_flow, flow_change_force)
from ..structure.effective_tension import TensionError, check_top_tension_limit
from ..structure.outputs import bending_moments, fibre_stress, nodal_displacements
from ..structure.riser import DivergenceError, Riser
from ..structure.statics import StaticState, solve_static
from ..viv.synchronisation_coupling import SynchronisationCoupling
from ..viv.wake_coupling import VivCoupling
from .banded import BandedLU
from .inputs import InputError, Ramp, finite_number
from .integrator import AlphaParameters, StepOperator, csr_matvec_add
from .static_admission import StaticAdmission

if TYPE_CHECKING:
    from ..config import Config

LOG = logging.getLogger(__name__)


class NonFiniteStateError(ArithmeticError):
    """The dynamic state became NaN or infinite."""


_CURRENT, _FLOW, _TENSION, _COEFFICIENTS, _RESET = (
    frozenset({name}) for name in ("current", "flow_rate", "top_tension", "coefficients", "reset"))
assert _CURRENT | _FLOW | _TENSION | _COEFFICIENTS | _RESET == INPUT_NAMES


class Simulator:
    """Time-domain riser model (docs/physics.md §5–§8) for a :class:`Config`.

    ``start="static"`` begins at the static state under the configured current and flow
    (the seed's t = 0 state); ``start="rest"`` at the undeformed riser.

    ``kernel_compile`` (with ``solver.kernel: compiled``), when Numba's cache does not hold
    the kernel yet: ``"wait"`` compiles it here, before the first step (10 to 45 s once per
    install); ``"background"`` steps with the numpy kernel at once and has a child process
    compile it (:class:`~.kernel_cache.BackgroundCompile`), then switches to the compiled
    kernel at the first :meth:`step` call after the child is done (``kernel_switch_time``).
    The two kernels agree to rounding (positions to 1e-11 relative), not bit for bit, so a
    run that switched depends, to that rounding, on the step at which it switched, i.e. on
    how long the compile took. With the cache warm both load the kernel and are the same.
    """

    def __init__(self, config: Config, start: str = "static",
                 kernel_compile: str = "wait") -> None:
        if start not in ("static", "rest"):
            raise ValueError(f"start must be 'static' or 'rest', got {start!r}")
        if kernel_compile not in ("wait", "background"):
            raise ValueError(f"kernel_compile must be 'wait' or 'background', got "
                             f"{kernel_compile!r}")
        self.config = config
        self.riser = Riser(config)
        self.params = AlphaParameters.from_rho(config.solver.rho_inf)
        self.dt = config.solver.dt
        self._top_tension = config.riser.top_tension
        self._tension_offset = 0.0   # built - applied top tension (tension_variation.py) [N]
        self._flow_rate = config.flow.rate
        self._flow_accel = 0.0
        # the current as given (a field), its ramp, its Gauss points and its values there
        self._field: CurrentField = hyd.configured_current(config, self.riser.z)
        self._ramp_fields: tuple[CurrentField, CurrentField] | None = None
        self._ramp_s = 0.0
        self._current_rate: np.ndarray | None = None   # dc/dt at the points (2, n_g) [m/s^2]
        self._quad = CurrentQuadrature(self.riser.z, self._field.breaks)
        self._version = 0
        self._point_buffers()
        stack = self._stack(self._field)
        self._current = stack[:, :self.riser.n_nodes].T
        self._c_pts = np.ascontiguousarray(stack[:, self.riser.n_nodes:])
        self._ramps: dict[str, Ramp] = {}
        self.refactor_count = 0
        check_tension_and_flow(self.riser, self._top_tension - config.riser.tension_amplitude,
                               self._flow_rate)
        self._time0 = 0.0
        self.step_count = 0
        self._drag_speed = np.hypot(self._c_pts[0], self._c_pts[1])
        self._viv: VivCoupling | SynchronisationCoupling | None = None
        self._top: TopMotion | None = None
        self._tension: TensionVariation | None = None
        self._hooks = LoadHooks()
        #: bumped whenever an array the step loop holds is replaced (operator, current, hooks)
        self._version += 1
        self._drag_scale = np.ones(self.riser.n_nodes - 2)
        self._build()
        self._alloc()
        if tension_configured(config):   # first: it writes the constant loads whole
            self._tension = TensionVariation(self)
            self.add_hook(self._tension)
        if config.viv.enabled:
            self._viv = (SynchronisationCoupling(self) if config.viv.model == "synchronisation"
                         else VivCoupling(self))
            self.add_hook(self._viv)
        if top_motion_configured(config):
            self._top = TopMotion(self)
            self.add_hook(self._top)
        self.reset(start)
        self._admission = StaticAdmission()
        self.check_static(what="the configured inputs")   # no reset loop from the start
        self._compiled = None
        self._fallback_noted = False
        #: time to compile (or load from Numba's cache) the step kernel [s]
        self.compile_seconds = 0.0
        #: simulated time [s] at which a background compile switched the steps from the numpy
        #: kernel to the compiled one (None: no switch; see ``kernel_compile``)
        self.kernel_switch_time: float | None = None
        self._background = None
        if config.solver.kernel == "compiled":
            try:
                from .compiled_step import CompiledStep  # imports Numba
            except ImportError as exc:   # numba missing: the reference kernel still runs
                LOG.warning("solver.kernel compiled needs numba (%s): stepping with numpy", exc)
            else:
                compiled = CompiledStep(self)
                t0 = time.perf_counter()
                if kernel_compile == "wait" or compiled.load_cached():
                    compiled.compile()
                    self._compiled = compiled
                else:
                    self._start_background_compile()
                self.compile_seconds = time.perf_counter() - t0

    # -- construction ----------------------------------------------------------------------
    @property
    def drag_factor(self) -> float:
        """k = 1/2 rho_w C_D D_o [kg/m^2] with the current coefficients."""
        p = self.riser.props
        return hyd.drag_factor(p.water_density, self.config.hydro.drag_coefficient,
                               p.outer_diameter)

    def _build(self) -> None:
        self._kd = self.drag_factor
        sys_ = assemble_system(self.riser, self.built_top_tension, self._flow_rate, self._flow_accel,
                               self._quad, self._drag_speed, self._kd,
                               rayleigh_tension=self._top_tension)
        self._m, self._c, self._k = sys_.m, sys_.c, sys_.k
        self.op = StepOperator(sys_.m, sys_.c, sys_.k, sys_.load, sys_.f_const, self.dt,
                               self.params, point_load=sys_.point_load)
        self._ct = sys_.drag_damping.copy()
        self._point_load = sys_.point_load
        self._scale_points()
        self._t_eff = self.riser.effective_tension(self.built_top_tension, self._flow_accel)
        self._t_wall = self.riser.wall_tension(self._t_eff, self._flow_accel)
        self._built_flow_speed = self.riser.props.flow_speed(self._flow_rate)
        self._rayleigh_a1 = sys_.rayleigh_a1
        self._f_const_base = self.op.f_const.copy()
        self._attach_dof_force()
        self._mass_lu = None
        self.refactor_count += 1
        self._version += 1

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

    def _alloc(self) -> None:
        r = self.riser
        n, nt = self.op.n, r.n_t
        self.n = n
        # plane-major state (see integrator.py); (n, 2) views for everything off the hot path
        self.buf = np.zeros((2, 4 * n + r.n_nodes))
        b = self.buf
        self._u, self._v, self._a = b[:, :n].T, b[:, n:2 * n].T, b[:, 2 * n:3 * n].T
        self._f = b[:, 4 * n:]
        #: DOF loads of the hooks that add them (2, n) [N, N m], zeroed at every step
        self._dof_force = np.zeros((2, n))
        self._attach_dof_force()
        self._v_int = b[:, n + 1:n + nt - 1:2]
        self._v_t, self._a_t = b[:, n:n + nt], b[:, 2 * n:2 * n + nt]
        self._vs = np.zeros((2, nt))
        self._vs_flat = self._vs.reshape(-1)
        self._vr_t = np.zeros((2, nt))
        self._extra: np.ndarray | None = None
        #: transverse DOF accelerations of the previous step (2, n_t) [m/s^2, rad/s^2], for
        #: the predictor a_{n-am} = (1 - am) a_n + am a_{n-1} (see step())
        self._a_prev = np.zeros((2, nt))
        self._set_current_arrays(None)

    # -- the current: a field, its Gauss points (current_field.py) ---------------------------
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

    def _scale_points(self) -> None:
        """k_g = k s(z_g) [kg/m^2] at the points: the drag scale linear between the nodes, 1
        at the pinned ends."""
        s = np.ones(self.riser.n_nodes)
        s[1:-1] = self._drag_scale
        self._k_pts = self._kd * (self._quad.hat @ s)
        self._version += 1

    def _show(self, stack: np.ndarray) -> None:
        """Make ``stack`` (see :meth:`_stack`) the present current; the hooks are told."""
        nn = self.riser.n_nodes
        self._current = stack[:, :nn].T
        self._c_pts = np.ascontiguousarray(stack[:, nn:])
        self._set_current_arrays()

    def _set_current_arrays(self, changed: frozenset[str] | None = _CURRENT) -> None:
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

    # -- load hooks --------------------------------------------------------------------------
    def add_hook(self, hook: LoadHook) -> None:
        """Add a load term to the step (:class:`~riser_ros.model.loads.load_hook.LoadHook`; TypeError
        if it lacks before_solve or after_solve, ValueError if already added); hooks run in
        the order they were added. The hook starts from the simulator as it is."""
        self._hooks.add(hook)
        self._attach_dof_force()
        self._version += 1

    def remove_hook(self, hook: LoadHook) -> None:
        """Remove a hook added by :meth:`add_hook` (ValueError if it is not there)."""
        self._hooks.remove(hook)
        self._f[:] = 0.0                 # no stale hook load once the hook is gone
        self._attach_dof_force()
        self._version += 1

    def _attach_dof_force(self) -> None:
        """Let the step operator add :attr:`dof_force` when a hook adds DOF loads."""
        dof = getattr(self, "_dof_force", None)
        if hasattr(self, "op"):
            self.op.dof_force = dof if (dof is not None and self._hooks.dof_users) else None

    @property
    def dof_force(self) -> np.ndarray:
        """DOF loads of the hooks that declare ``adds_dof_loads`` (2, n) [N, N m], plane-major
        over the free DOFs (transverse DOFs, then the axial ones): hooks add into it in
        before_solve; the step zeroes it before the hooks run (see :mod:`~riser_ros.model.loads.load_hook`)."""
        return self._dof_force

    @property
    def hooks(self) -> tuple[LoadHook, ...]:
        """The load hooks, in the order they run."""
        return tuple(self._hooks)

    def _notify(self, changed: frozenset[str]) -> None:
        self._hooks.inputs_changed(self, changed)

    @property
    def interior_velocity(self) -> np.ndarray:
        """Transverse velocities of the interior nodes 1..n_nodes-2, plane-major (2, n_nodes - 2)
        [m/s] (row 0 x, row 1 y): a read-only view of the state, valid for the simulator's
        life."""
        return self._readonly(self._v_int)

    @property
    def predicted_interior_velocity(self) -> np.ndarray:
        """The drag predictor v* = v_n + (1 - af) dt a_{n-am} at the interior nodes,
        plane-major (2, n_nodes - 2) [m/s]: the velocity the step's loads are evaluated at,
        valid in a hook's before_solve (a read-only view)."""
        return self._readonly(self._vs[:, 1:self.riser.n_t - 1:2])

    @property
    def interior_displacement(self) -> np.ndarray:
        """Transverse displacements of the interior nodes, plane-major (2, n_nodes - 2) [m]: a
        read-only view of the state, valid for the simulator's life."""
        return self._readonly(self.buf[:, 1:self.riser.n_t - 1:2])

    @property
    def drag_scale(self) -> np.ndarray:
        """Factor on the drag factor k at the interior nodes (n_nodes - 2,) [-]: the step's
        drag is k s(z) |c - v*| (c - v*) with s linear between the nodes and 1 at the pinned
        ends (1 unless a hook sets it, e.g. VIV drag amplification); read-only view."""
        return self._readonly(self._drag_scale)

    @property
    def drag_points(self) -> np.ndarray:
        """Elevations (n_g,) [m] of the Gauss points where the step evaluates the current
        loads (``op.point_force`` (2, n_g) [N/m] holds them in a step); read-only view, valid
        until the current's edges change."""
        return self._readonly(self._quad.z)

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

    @staticmethod
    def _readonly(a: np.ndarray) -> np.ndarray:
        view = a.view()
        view.flags.writeable = False
        return view

    # -- inputs ----------------------------------------------------------------------------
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
        self._notify(_FLOW)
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

    def band_current_limit(self, z_min: float | None = None, z_max: float | None = None
                           ) -> float:
        """The largest uniform current [m/s] over the band z_min..z_max [m] (default
        current.z_min..z_max) admitted now
        (:meth:`~.static_admission.StaticAdmission.band_current_limit`)."""
        c, p = self.config.current, self.riser.props
        ramp = self._ramps.get("flow")
        q = self._flow_rate if ramp is None else float(ramp.end)
        return self._admission.band_current_limit(
            self.riser, c.z_min if z_min is None else z_min, c.z_max if z_max is None else z_max,
            self._top_tension, p.flow_speed(q), self._kd)

    def set_top_tension(self, top_tension: float) -> None:
        """Set the applied wall top tension [N]; a tension that leaves T_e non-positive anywhere
        raises :class:`TensionError`, one that brings divergence :class:`DivergenceError`."""
        t = self.check_top_tension(top_tension)
        before = self._consistent_acceleration()
        self._top_tension = t
        self._build()
        self._notify(_TENSION)
        self._add_acceleration_jump(before)

    # -- a top tension varying in time (tension_variation.py) ------------------------------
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

    def refactor(self, top_tension: float) -> None:
        """Rebuild and refactor the matrices at a wall top tension [N] while the applied top
        tension keeps its value: for a load term carrying a varying tension explicitly
        (:mod:`~riser_ros.model.loads.tension_variation`). No acceleration jump is added (the term carried the
        change); the hooks are told "top_tension"."""
        self._tension_offset = finite_number(top_tension, "top tension") - self._top_tension
        self._build()
        self._notify(_TENSION)

    @property
    def built_top_tension(self) -> float:
        """The wall top tension [N] the present matrices hold (the applied one unless a
        varying tension refactored them at another)."""
        return self._top_tension + self._tension_offset

    @property
    def built_effective_tension(self) -> np.ndarray:
        """T_e (n_nodes,) [N] the present matrices hold (a copy)."""
        return self._t_eff.copy()

    @property
    def rayleigh_a1(self) -> float:
        """The stiffness-proportional Rayleigh coefficient a1 [s] of the transverse block."""
        return self._rayleigh_a1

    @property
    def present_top_tension(self) -> float:
        """The wall top tension T_top(t) [N] at the present time: the applied one plus its
        variation (riser.tension_amplitude)."""
        if self._tension is None:
            return self._top_tension
        return self._tension.top_tension(self, self.time)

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
        self._set_current_arrays(_COEFFICIENTS)
        self._add_acceleration_jump(before)

    def set_top_offset(self, x: float, y: float, ramp_time: float | None = None) -> None:
        """Move the mean offset of the top pin (the vessel) to (x, y) [m], reached over
        ``ramp_time`` [s] (default ``top.ramp_time``; 0: a step) along a smooth ramp, on top of
        the configured harmonic motion (:mod:`~riser_ros.model.loads.top_motion`). A value that is not finite, a
        negative ramp or |offset| beyond ``top.max_offset`` raises an InputError
        (``OffsetError``, reason ``absurd_offset``) before the state is touched."""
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

    @property
    def top_displacement(self) -> np.ndarray:
        """Prescribed displacement of the top pin X(t) (2,) [m] in x, y (zeros at rest)."""
        return np.zeros(2) if self._top is None else self._top.state(self.time)[0].copy()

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

    # -- stepping --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self._time0 + self.step_count * self.dt

    def _tick_ramps(self) -> None:
        t_mid = self.time + (1.0 - self.params.alpha_f) * self.dt
        ending = any(t_mid >= ramp.t1 for ramp in self._ramps.values())
        before = self._consistent_acceleration() if ending else None
        self._ramp_inputs(t_mid)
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
                self._notify(_FLOW)
        if before is not None:
            self._add_acceleration_jump(before)

    def _ramp_inputs(self, t_mid: float) -> None:
        """The ramped inputs at ``t_mid`` [s] (a step's t_{n+1-af}): the current shown, the
        flow rate with its load correction (the matrices rebuilt when it has moved by
        FLOW_REBUILD of the ramp's speed change); the hooks are told."""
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
                self._notify(_FLOW)

    @property
    def kernel(self) -> str:
        """The kernel the next step runs on: "compiled" (solver.kernel compiled and every hook
        has a compiled piece) or "numpy"."""
        if self._compiled is None:
            return "numpy"
        from .compiled_step import unsupported_hooks
        return "numpy" if unsupported_hooks(self) else "compiled"

    def _start_background_compile(self) -> None:
        """Step with numpy until a child process has compiled the kernel (kernel_compile)."""
        from ..config import dump_yaml
        from .kernel_cache import BackgroundCompile
        self._background = job = BackgroundCompile(dump_yaml(self.config))
        who = "another process" if job.pid is None else f"process {job.pid}"
        print(f"riser_ros: the step kernel is not compiled yet: stepping with numpy meanwhile; "
              f"{who} compiles it (once per install, 10 to 45 s)", file=sys.stderr, flush=True)

    def _switch_kernel(self) -> None:
        """The background compile has ended: load its kernel and step with it from now on."""
        job, self._background = self._background, None
        from .compiled_step import CompiledStep
        compiled = CompiledStep(self)
        if job.succeeded and compiled.load_cached():
            self._compiled = compiled
            self.kernel_switch_time = self.time
            print(f"riser_ros: step kernel compiled: switched from numpy at t = "
                  f"{self.time:.6g} s", file=sys.stderr, flush=True)
        elif job.pid is None:   # another process's compile, of other terms: compile ours
            self._start_background_compile()
        else:
            print("riser_ros: the background compile of the step kernel failed: stepping with "
                  "numpy (`riser compile` shows why)", file=sys.stderr, flush=True)

    def step(self, n: int = 1) -> None:
        """Advance by ``n`` steps of dt [s] (the order of a step: :mod:`~riser_ros.model.loads.load_hook`) with the
        configured kernel (``solver.kernel``). Raises :class:`NonFiniteStateError` if the
        state is no longer finite (the caller should :meth:`reset`)."""
        if self._background is not None and self._background.finished:
            self._switch_kernel()
        if self._compiled is not None:
            from .compiled_step import unsupported_hooks
            other = unsupported_hooks(self)
            if not other:
                self._compiled.step(n)
                self._check_finite()
                return
            if not self._fallback_noted:
                self._fallback_noted = True
                LOG.info("hooks without a compiled piece (%s): stepping with the numpy kernel",
                         ", ".join(other))
        self._step_numpy(n)

    def _check_finite(self) -> None:
        if not math.isfinite(float(self.buf[:, :3 * self.n].sum())):
            raise NonFiniteStateError(f"the riser state became non-finite at t = {self.time:.6g} s")

    def _step_numpy(self, n: int) -> None:
        """The numpy step, the reference implementation of the compiled one."""
        mul, add, sub, hyp, copyto = np.multiply, np.add, np.subtract, np.hypot, np.copyto
        vs, vs_flat, vr_t, a_prev = self._vs, self._vs_flat, self._vr_t, self._a_prev
        a_t, v_t, f, buf = self._a_t, self._v_t, self._f, self.buf
        # v* = v_n + (1 - af) dt a_{n-am}, a_{n-am} = (1 - am) a_n + am a_{n-1}: the
        # acceleration the equilibrium of the last step fixed. a_n alone carries the scheme's
        # parasitic (-1)^n acceleration mode, undamped at rho_inf = 1; fed back through the
        # explicit drag it grew at about k |c| / m (3 /s for the Delta Flume riser at
        # 0.5 m/s, non-finite within 10 s). a_{n-am} is free of it; second order is kept.
        am = self.params.alpha_m
        am1 = 1.0 - am
        version = -1
        for _ in range(int(n)):
            if self._ramps:
                self._tick_ramps()
            if self._version != version:  # an input or a hook replaced what the loop holds
                version = self._version
                op, ct, c_pts, k_pts, extra = self.op, self._ct, self._c_pts, self._k_pts, \
                    self._extra
                fp, vg, vg_flat, vr, spd = op.point_force, self._vg, self._vg_flat, self._vr, \
                    self._spd
                vr0, vr1, interp = self._vr0, self._vr1, self._interp
                predict, before, after = op.predict, self._hooks.before, self._hooks.after
                dof = op.dof_force
            mul(a_prev, am, out=vr_t)
            mul(a_t, am1, out=vs)
            add(vs, vr_t, out=vs)
            copyto(a_prev, a_t)
            mul(vs, predict, out=vs)
            add(vs, v_t, out=vs)            # v* at the transverse DOFs
            vg.fill(0.0)
            interp(vs_flat, vg_flat)        # v* at the current's Gauss points
            sub(c_pts, vg, out=vr)
            hyp(vr0, vr1, out=spd)
            mul(spd, k_pts, out=spd)
            mul(vr, spd, out=fp)            # k_g |c - v*| (c - v*)
            mul(vg, ct, out=vg)
            add(fp, vg, out=fp)             # + C_t v*, held implicitly in the damping
            if extra is not None:
                add(fp, extra, out=fp)      # the inertia of an accelerating current
            if before:
                f.fill(0.0)                 # the nodal loads are the hooks' (zero without)
            if dof is not None:
                dof.fill(0.0)               # and so are the DOF loads
            for fn in before:
                fn(self, f)
            op.step(buf)
            self.step_count += 1
            for fn in after:
                fn(self)
        self._check_finite()

    def advance(self, duration: float) -> int:
        """Advance by ``duration`` [s] in whole steps (rounded down); returns the step count."""
        n = int(math.floor(finite_number(duration, "duration") / self.dt + 1e-9))
        self.step(n)
        return n

    def reset(self, start: str = "static") -> None:
        """Back to the static state under the present inputs (``start="rest"``: undeformed),
        keeping the simulated time."""
        self._time0 = self.time
        self.step_count = 0
        self.buf[:] = 0.0
        if self._ramp_fields is not None:    # a current ramp stops where it is
            self._field, self._ramp_fields = self._present_field(), None
        self._ramps.clear()
        self._current_rate = None
        if self._fit_quadrature(self._field.breaks):
            self._drag_speed = np.hypot(*self._quad.current(self._field))
        stack = self._stack(self._field)
        nn = self.riser.n_nodes
        self._current, self._c_pts = stack[:, :nn].T, np.ascontiguousarray(stack[:, nn:])
        self._flow_accel = 0.0
        self._build()
        self._set_current_arrays(None)
        if start == "static":
            st = self.static_state()
            if self.config.riser.top_spring > 0 and st.top_tension != self.built_top_tension:
                # the top spring's static tension T_0 + k_s dL: the matrices are built at it
                self._tension_offset = st.top_tension - self._top_tension
                self._build()
            self._u[:self.riser.n_t] = st.transverse
            self._u[self.riser.n_t:, 0] = st.axial
        self._notify(_RESET)
        self._a[:] = self._consistent_acceleration()
        np.copyto(self._a_prev, self._a_t)

    def _consistent_acceleration(self) -> np.ndarray:
        """a = M^-1 (F - C v - K u) for the present state and loads (n, 2) [m/s^2]."""
        r = self.riser
        v_pts = self._quad.interp @ self._v[:r.n_t]              # (n_g, 2) [m/s]
        f_pts = hyd.drag_force(self._k_pts, self._c_pts.T - v_pts)
        # the implicit drag damping in C stands for part of the drag: restored here
        f_pts += self._ct[:, None] * v_pts
        if self._extra is not None:
            f_pts += self._extra.T
        force = np.zeros((2, r.n_nodes))                         # plane-major [N/m]
        if self._hooks.loads_present:
            self._hooks.present_load(self, force)
        load = (self.op.big[:, 4 * self.n:] @ force.T + self._point_load @ f_pts
                + self.op.f_const.T)
        if self._top is not None:
            load[self._top.coupling.rows] += self._top.dof_load(self.time)
        if self._tension is not None:
            load += self._tension.dof_load(self)
        if self._mass_lu is None:
            self._mass_lu = BandedLU(sp.csr_matrix(self._m))
        return self._mass_lu.solve(load - self._c @ self._v - self._k @ self._u)

    # -- outputs ---------------------------------------------------------------------------
    def static_state(self) -> StaticState:
        """Static state under the present current, top tension, flow and top displacement."""
        u = self.riser.props.flow_speed(self._flow_rate)
        st = solve_static(self.riser, self._present_field(), self._top_tension, u, self._kd)
        return st if self._top is None else self._top.static_state(self.riser, st, self.time, u)

    @property
    def current(self) -> np.ndarray:
        """Nodal current (n_nodes, 2) [m/s] (a copy)."""
        return self._current.copy()

    @property
    def flow_rate(self) -> float:
        """Internal flow rate [m^3/s]."""
        return self._flow_rate

    @property
    def top_tension(self) -> float:
        """Applied wall top tension [N]."""
        return self._top_tension

    @property
    def transverse_dofs(self) -> np.ndarray:
        """Transverse DOFs (n_t, 2) [m, rad] of the x and y planes (a view)."""
        return self._u[:self.riser.n_t]

    @property
    def transverse_velocity(self) -> np.ndarray:
        """Transverse DOF velocities (n_t, 2) [m/s, rad/s] (a view)."""
        return self._v[:self.riser.n_t]

    @property
    def displacements(self) -> np.ndarray:
        """Nodal displacements (n_nodes, 3) [m]: u, v, w."""
        r = self.riser
        d = nodal_displacements(r, self._u[:r.n_t], self._u[r.n_t:, 0])
        return d if self._top is None else self._top.add_to_displacements(self.time, d)

    @property
    def velocities(self) -> np.ndarray:
        """Nodal velocities (n_nodes, 3) [m/s]."""
        r = self.riser
        v = nodal_displacements(r, self._v[:r.n_t], self._v[r.n_t:, 0])
        return v if self._top is None else self._top.add_to_displacements(self.time, v, True)

    @property
    def bending_moments(self) -> np.ndarray:
        """Bending moments (n_nodes, 2) [N m]: M_x = EI u_zz, M_y = EI v_zz."""
        m = bending_moments(self.riser, self._u[:self.riser.n_t])
        return m if self._top is None else self._top.add_to_moments(self.time, self.riser, m)

    @property
    def effective_tension(self) -> np.ndarray:
        """Effective tension T_e (n_nodes,) [N] (static profile plus the unsteady-flow term, the
        top tension's variation and, with riser.axial_tension_feedback, the axial strain)."""
        t = self._t_eff.copy()
        if self._tension is not None:
            t += self._tension.tension_change(self)
        return t

    @property
    def wall_tension(self) -> np.ndarray:
        """Wall tension T_w (n_nodes,) [N] (with the variation, as effective_tension)."""
        t = self._t_wall.copy()
        if self._tension is not None:
            t += self._tension.tension_change(self)
        return t

    @property
    def stress(self) -> np.ndarray:
        """Maximum fibre stress (n_nodes,) [Pa]."""
        return fibre_stress(self.riser, self.wall_tension, self.bending_moments)

    @property
    def viv(self) -> VivCoupling | SynchronisationCoupling | None:
        """The VIV state (the synchronisation bank or the wake oscillators, running statistics,
        warnings), None without VIV."""
        return self._viv

    @property
    def wake_variable(self) -> np.ndarray:
        """Wake variable per node (n_nodes,) [-]: q of the wake oscillator, cos phi of the
        synchronisation model; 0 where off or without VIV."""
        return self._viv.wake_variable if self._viv else np.zeros(self.riser.n_nodes)

    @property
    def lift_force(self) -> np.ndarray:
        """VIV force per unit length at the present state (n_nodes, 2) [N/m] in x, y."""
        return self._viv.lift_force if self._viv else np.zeros((self.riser.n_nodes, 2))

    @property
    def rms_a_over_d(self) -> np.ndarray:
        """Running RMS amplitude / D_o (n_nodes, 2) [-], columns in-line and cross-flow
        relative to the local current (zeros without VIV; see viv/wake_coupling.py)."""
        return self._viv.rms_a_over_d if self._viv else np.zeros((self.riser.n_nodes, 2))

    @property
    def viv_warnings(self) -> list[str]:
        """Messages of the VIV time-step guard (dt > T_s / 200), oldest first."""
        return list(self._viv.warnings) if self._viv else []

    def energy(self) -> float:
        """Mechanical energy 1/2 v^T M v + 1/2 u^T K u of both planes and the axial bar [J]
        (about the undeformed state)."""
        u, v = self._u, self._v
        return 0.5 * float(np.sum(v * (self._m @ v)) + np.sum(u * (self._k @ u)))


__all__ = ["Simulator", "NonFiniteStateError", "InputError", "DivergenceError", "TensionError"]
