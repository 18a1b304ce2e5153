"""The Simulator: owns the dynamic state and advances it by whole steps of ``solver.dt``.

The step is :meth:`Simulator.step`, the one loop of the model: drag predictor, Morison drag,
end loads, the load hooks (:mod:`~riser_ros.model.loads.load_hook`; VIV is one), the inertia of
an accelerating current, the generalized-alpha solve. It has two kernels (``solver.kernel``):
the numpy loop here, the reference, and the compiled one (:mod:`.compiled_step`, Numba), which
does the same steps many per call and reads the state through :meth:`Simulator.kernel_view`;
a hook without a compiled piece makes the step use numpy (:mod:`.kernel_choice`). The
effective matrix is factored once and refactored only when an input changes it. A state that
becomes non-finite raises :class:`NonFiniteStateError` at the end of :meth:`Simulator.step`;
:meth:`Simulator.reset` returns to the static state.

The Simulator is in three parts: this module holds the state (what it is, its construction,
the hooks, the step, the reset); :mod:`.simulator_inputs` the inputs (validated before they
touch the state, applied, ramped) and :mod:`.simulator_outputs` the outputs and the views the
hooks read.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..loads import hydrodynamics as hyd
from ..loads.current_field import CurrentField, CurrentQuadrature
from ..loads.load_hook import LoadHook, LoadHooks
from ..loads.tension_variation import TensionVariation
from ..loads.tension_variation import configured as tension_configured
from ..loads.top_motion import TopMotion
from ..loads.top_motion import configured as top_motion_configured
from ..structure.dynamic_system import assemble_system, check_tension_and_flow
from ..structure.effective_tension import TensionError
from ..structure.riser import DivergenceError, Riser
from ..viv.synchronisation_coupling import SynchronisationCoupling
from ..viv.wake_coupling import VivCoupling
from .banded import BandedLU
from .inputs import InputError, Ramp, finite_number
from .integrator import AlphaParameters, StepOperator
from .kernel_choice import KernelChoice, KernelView
from .simulator_inputs import CHANGE_RESET, CHANGE_TENSION, SimulatorInputs
from .simulator_outputs import SimulatorOutputs
from .static_admission import StaticAdmission

if TYPE_CHECKING:
    from ..config import Config


class NonFiniteStateError(ArithmeticError):
    """The dynamic state became NaN or infinite."""


class Simulator(SimulatorInputs, SimulatorOutputs):
    """Time-domain riser model (docs/physics.md §5–§8) for a :class:`Config`.

    ``start="static"`` begins at the static state under the configured current and flow
    (the seed's t = 0 state); ``start="rest"`` at the undeformed riser. ``kernel_compile``
    (with ``solver.kernel: compiled``, when Numba's cache does not hold the kernel yet):
    ``"wait"`` compiles it before the first step, ``"background"`` steps with numpy meanwhile
    (:mod:`.kernel_choice`).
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
        self._kernels = KernelChoice(self, kernel_compile)

    # -- construction ----------------------------------------------------------------------
    def _build(self) -> None:
        self._kd = self.drag_factor
        sys_ = assemble_system(self.riser, self.built_top_tension, self._flow_rate,
                               self._flow_accel, self._quad, self._drag_speed, self._kd,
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

    def refactor(self, top_tension: float) -> None:
        """Rebuild and refactor the matrices at a wall top tension [N] while the applied top
        tension keeps its value: for a load term carrying a varying tension explicitly
        (:mod:`~riser_ros.model.loads.tension_variation`). No acceleration jump is added (the
        term carried the change); the hooks are told "top_tension". A non-finite tension is a
        state gone non-finite (the term computes it from the state, e.g. the top spring's
        from the bow): NonFiniteStateError, which a reset recovers, as from a step."""
        if not math.isfinite(top_tension):
            raise NonFiniteStateError(f"the riser state became non-finite at t = "
                                      f"{self.time:.6g} s (a top tension of {top_tension})")
        self._tension_offset = finite_number(top_tension, "top tension") - self._top_tension
        self._build()
        self._notify(CHANGE_TENSION)

    # -- load hooks --------------------------------------------------------------------------
    def add_hook(self, hook: LoadHook) -> None:
        """Add a load term to the step (:class:`~riser_ros.model.loads.load_hook.LoadHook`;
        TypeError if it lacks before_solve or after_solve, ValueError if already added); hooks
        run in the order they were added. The hook starts from the simulator as it is."""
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
        before_solve; the step zeroes it before the hooks run (see
        :mod:`~riser_ros.model.loads.load_hook`)."""
        return self._dof_force

    @property
    def hooks(self) -> tuple[LoadHook, ...]:
        """The load hooks, in the order they run."""
        return tuple(self._hooks)

    def _notify(self, changed: frozenset[str]) -> None:
        self._hooks.inputs_changed(self, changed)

    # -- stepping --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self._time0 + self.step_count * self.dt

    # -- the kernel (kernel_choice.py) and what the compiled one reads -------------------
    @property
    def kernel(self) -> str:
        """The kernel the next step runs on: "compiled" (solver.kernel compiled and every hook
        has a compiled piece) or "numpy"."""
        return self._kernels.name(self)

    @property
    def compile_seconds(self) -> float:
        """Time to compile (or load from Numba's cache) the step kernel [s]."""
        return self._kernels.compile_seconds

    @property
    def kernel_switch_time(self) -> float | None:
        """Simulated time [s] at which a background compile switched the steps from the numpy
        kernel to the compiled one (None: no switch; see ``kernel_compile``)."""
        return self._kernels.switch_time

    def kernel_view(self) -> KernelView:
        """The step state the compiled step reads and advances (:class:`KernelView`)."""
        return KernelView(self._version, self._time0, self._quad, self._c_pts, self._k_pts,
                          self._ct, self._extra, self._vg, self._a_prev, self._drag_scale,
                          self._kd, self._f_const_base, self._built_flow_speed,
                          self._rayleigh_a1, self._ramps.get("current"),
                          self._ramps.get("flow"), bool(self._hooks.before))

    def note_arrays_changed(self) -> None:
        """The compiled step changed an array the step loop holds (the drag scale): bump the
        version."""
        self._version += 1

    def step(self, n: int = 1) -> None:
        """Advance by ``n`` steps of dt [s] (the order of a step:
        :mod:`~riser_ros.model.loads.load_hook`) with the configured kernel
        (``solver.kernel``). Raises :class:`NonFiniteStateError` if the state is no longer
        finite (the caller should :meth:`reset`)."""
        if self._kernels.step(self, n):
            self._check_finite()
            return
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
                self.tick_ramps()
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
        self._notify(CHANGE_RESET)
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


__all__ = ["Simulator", "NonFiniteStateError", "InputError", "DivergenceError", "TensionError"]
