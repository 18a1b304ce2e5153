"""The compiled route of :meth:`Simulator.step` (``solver.kernel: compiled``): gathers the
step's terms as arrays and numbers, runs :func:`.step_kernel.run_steps` for many steps per
call and handles, in Python, what the kernel hands back (a refactor of the tension variation,
a changed drag scale).

Load hooks: the built-in ones
(:class:`~riser_ros.model.loads.tension_variation.TensionVariation`,
:class:`~riser_ros.model.viv.wake_coupling.VivCoupling`,
:class:`~riser_ros.model.loads.top_motion.TopMotion`) hand the kernel their arrays through a
public ``kernel_terms`` method each (the kernel advances them in place; VIV's counters come back
through ``set_kernel_counters``, a due refactor through ``TensionVariation.refactor_now``); a
simulator carrying any other hook steps with the numpy kernel (:func:`unsupported_hooks`; logged
once, :mod:`.kernel_choice`). The simulator's step state comes through
:meth:`Simulator.kernel_view <riser_ros.model.solver.simulator.Simulator.kernel_view>` (a
:class:`~riser_ros.model.solver.kernel_choice.KernelView`: named arrays and numbers, no private
member). Ramps of the inputs (current, flow): with no load hooks the kernel ramps them itself,
step by step as the numpy path's ``Simulator.tick_ramps`` does (the same formulas: the current
at the points, the flow's change of the matrices as a load, ``flow_change_force``), and hands
the step at which a ramp ends or the flow's matrices are due for a rebuild back to Python; with
hooks (which hear every change of the inputs) the ramp ticks in Python before every step and the
kernel does one step at a time. ``rp`` (ramps) = [current on, flow on, (1 - af) dt, current t0,
t1, flow t0, t1, Q0, Q1, A_i, U_b, rebuild threshold, m_i, a1, ((1 - af) dt)^2 / 2] [-, -, s, s,
s, s, s, m^3/s, m^3/s, m^2, m/s, m/s, kg/m, s, s^2].

Packed numbers (float64 vectors, by index): ``al`` = [alpha_m, (1 - af) dt, dt, dt^2 (1/2 -
beta), dt^2 beta, dt (1 - gamma), dt gamma]; ``tp`` (tension) = [T_mean, dT, omega, T_b, tau,
refactor threshold, c0, c1, c2, feedback] [N, N, rad/s, N, s, N, -, s, s^2, -]; ``pp`` (top) =
[t0, ramp, omega, harmonic, tau, k, first coupling row] [s, s, rad/s, -, s, kg/m^2, -]; ``vp``
(VIV) = [stride, alpha, drag amplification, samples per refresh, D_o, k] [-, -, -, -, m,
kg/m^2]; ``vs`` (VIV state) = [weight, count, amplification count].
"""

from __future__ import annotations

import inspect
import sys
import time
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from ..loads.tension_variation import TensionVariation
from ..loads.top_motion import TopMotion
from ..structure.dynamic_system import FLOW_REBUILD
from ..viv.synchronisation import N_ROWS
from ..viv.synchronisation_coupling import COUPLING_ROWS, SynchronisationCoupling
from ..viv.wake_coupling import VivCoupling
from .integrator import csr_triple
from .kernel_cache import call_if_cached
from .step_kernel import run_steps

if TYPE_CHECKING:
    from .kernel_choice import KernelView
    from .simulator import Simulator

#: Approximate compile time of the kernel on a 2-core machine [s] (measured 10 s idle, up to
#: 45 s busy), printed on a cache miss.
COMPILE_SECONDS = 20
_COMPILED = False
_E2 = np.zeros((2, 0))
_E1 = np.zeros(0)
_CSR0 = (np.zeros(2, np.int64), np.zeros(0, np.uint32), np.zeros(0))
#: the position of vs among run_steps' arguments
_VS = list(inspect.signature(run_steps.py_func).parameters).index("vs")
#: the synchronisation terms when it is off: empty arrays of the kernel's types
_SYNC_OFF = (np.zeros((N_ROWS, 0)), np.zeros((COUPLING_ROWS, 0)), np.zeros(14), np.zeros(3),
             np.zeros(1), np.zeros(1))


def point_stencil(interp: sp.csr_matrix, weight: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The interpolation Q (n_g, n_t) of the transverse DOFs to the current's points as four
    (column, value) pairs per point, (n_g, 4) uint32 and (n_g, 4) [-, m] (a pinned DOF: column
    0, value 0), with the weights w (n_g,) [m]: v(z_g) = sum_k value v[column] and the point
    loads' DOF loads Q^T diag(w) f_p, both from one stencil."""
    q = sp.csr_matrix(interp, copy=True)
    q.sort_indices()
    n_g = q.shape[0]
    cols = np.zeros((n_g, 4), np.uint32)
    vals = np.zeros((n_g, 4))
    for g in range(n_g):
        lo, hi = q.indptr[g], q.indptr[g + 1]
        if hi - lo > 4:
            raise ValueError("a point couples more than the 4 DOFs of its element")
        cols[g, :hi - lo] = q.indices[lo:hi]
        vals[g, :hi - lo] = q.data[lo:hi]
    return cols, vals, np.ascontiguousarray(weight, float)


def unsupported_hooks(sim: "Simulator") -> list[str]:
    """Names of the simulator's hooks without a compiled piece (empty: the kernel can run)."""
    return [type(h).__name__ for h in sim.hooks
            if type(h) not in (TensionVariation, VivCoupling, TopMotion,
                               SynchronisationCoupling)]


class CompiledStep:
    """The compiled step of one simulator (see the module docstring)."""

    def __init__(self, sim: "Simulator") -> None:
        self.sim = sim
        self._riser = None
        self._struct_key = None
        self._tx = np.zeros((2, sim.riser.n_t))   # scratch of the tension variation
        self._held: tuple = (None, ())   # (key, the arguments after the first three)

    # -- the terms --------------------------------------------------------------------------
    def _riser_terms(self) -> None:
        sim = self.sim
        if self._riser is sim.riser:
            return
        self._riser = r = sim.riser
        self._kg = csr_triple(-sp.csr_matrix(r.geometric_unit))
        self._flow_mats = (*csr_triple(sp.csr_matrix(r.geometric_unit)),
                           *csr_triple(sp.csr_matrix(r.gyroscopic_unit)))

    def _tension_terms(self, hook: TensionVariation | None):
        if hook is None:
            return np.zeros(12), _CSR0, self._fb_dummy()
        tp, matrices = hook.kernel_terms(self.sim)
        if matrices is None:
            return tp, self._kg, self._fb_dummy()
        strain, t_ref, slope, wh = matrices
        key = (id(strain), id(slope), id(t_ref))
        if getattr(self, "_fb_key", None) != key:
            self._fb_key = key
            n_el = strain.shape[0]
            self._fb = (*csr_triple(strain), np.ascontiguousarray(t_ref, float),
                        *csr_triple(slope), *csr_triple(slope.T),
                        np.ascontiguousarray(wh, float),
                        np.zeros(strain.shape[1]), np.zeros(n_el), np.zeros((2, slope.shape[0])))
        return tp, self._kg, self._fb

    @staticmethod
    def _fb_dummy():
        i, x, d = _CSR0
        return (i, x, d, _E1, i, x, d, i, x, d, _E1, _E1, np.zeros(1), np.zeros((2, 1)))

    @staticmethod
    def _top_terms(hook: TopMotion | None):
        if hook is None:
            z23 = np.zeros((2, 3))
            return np.zeros(7), np.zeros((6, 2)), (np.zeros((3, 3)), z23, z23, z23)
        return hook.kernel_terms()

    def _viv_terms(self, hook: VivCoupling | None, view: KernelView):
        if hook is None:
            o = (_E1,) * 8
            a = (_E2, _E1, _E2, _E2, _E2, _E2, _E1, _E1)
            return np.zeros((2, 0)), o, a, np.zeros(3), np.zeros(6), _CSR0
        lift_dir, o, a, vs, vp = hook.kernel_terms(view.drag_scale, view.kd)
        hq = view.quad.hat
        if getattr(self, "_hat_src", None) is not hq:
            self._hat_src, self._hat = hq, csr_triple(hq)
        return lift_dir, o, a, vs, vp, self._hat

    def _ramp_terms(self, ramped: bool, view: KernelView):
        """(rp, c_start, c_delta, f_init): the ramps the kernel advances (none unless
        ``ramped``) and the constant loads it starts each step from."""
        sim = self.sim
        op = sim.op
        rp = np.zeros(15)
        if not ramped:
            return rp, _E2, _E2, op.f_const
        nn = sim.riser.n_nodes
        tau = (1.0 - sim.params.alpha_f) * sim.dt
        rp[2], rp[14] = tau, 0.5 * tau**2
        c_start = c_delta = _E2
        cur = view.current_ramp
        if cur is not None:
            rp[0], rp[3], rp[4] = 1.0, cur.t0, cur.t1
            c_start = np.ascontiguousarray(cur.start[:, nn:])
            c_delta = np.ascontiguousarray((cur.end - cur.start)[:, nn:])
        f_init = op.f_const
        flow = view.flow_ramp
        if flow is not None:
            props = sim.riser.props
            rp[1], rp[5], rp[6], rp[7], rp[8] = 1.0, flow.t0, flow.t1, flow.start, flow.end
            rp[9], rp[10] = props.inner_area, view.built_flow_speed
            rp[11] = FLOW_REBUILD * abs(props.flow_speed(flow.end - flow.start))
            rp[12], rp[13] = props.contents_mass, view.rayleigh_a1
            f_init = view.f_const_base
        return rp, c_start, c_delta, f_init

    def _args(self, n_steps: int, ramped: bool = False):
        """The kernel's arguments for ``n_steps`` steps, the tension variation and VIV hooks.
        Without hooks everything but the step count and the time is what the simulator's
        version (bumped whenever an input or a rebuild replaces an array) says it is, so the
        tuple is built once per version; a hook's terms may change every call."""
        sim = self.sim
        view = sim.kernel_view()
        key = None if view.hooked or ramped else (
            view.version, id(sim.op), id(view.quad), id(sim.riser), id(sim.buf))
        if key is not None and self._held[0] == key:
            return (n_steps, view.time0, sim.step_count) + self._held[1], None, None
        op = sim.op
        self._riser_terms()
        bands, pf, solve = op.kernel_terms()
        r = sim.riser
        q = view.quad
        if getattr(self, "_interp_src", None) is not q:
            self._interp_src, self._interp = q, point_stencil(q.interp, q.weight)
        ten = viv = top = sync = None
        for h in sim.hooks:
            if type(h) is TensionVariation:
                ten = h
            elif type(h) is VivCoupling:
                viv = h
            elif type(h) is TopMotion:
                top = h
            elif type(h) is SynchronisationCoupling:
                sync = h
        extra = view.extra
        dof = op.dof_force
        has_hooks = view.hooked
        flags = np.array([extra is not None, dof is not None, has_hooks, ten is not None,
                          viv is not None, top is not None, sync is not None], np.int64)
        um = op.update_matrix
        al = np.array([op.params.alpha_m, op.predict, sim.dt, um[0, 2], um[0, 3], um[1, 2],
                       um[1, 3]])
        dims = np.array([op.n, r.n_t, r.n_nodes, q.size], np.int64)
        pts = (view.c_pts, view.k_pts, view.ct, _E2 if extra is None else extra,
               op.point_force, view.vg)
        tp, kg, fb = self._tension_terms(ten)
        pp, pvec, pmat = self._top_terms(top)
        lift_dir, osc, vivarr, vs, vp, hat = self._viv_terms(viv, view)
        kind, fac, piv, kl, ku = solve
        rp, c_start, c_delta, f_init = self._ramp_terms(ramped, view)
        args = (n_steps, view.time0, sim.step_count, dims, flags, al, sim.buf, view.a_prev,
                *self._interp, *pts, bands, *pf, f_init,
                np.zeros((2, op.n)) if dof is None else dof, kind, fac, piv, kl, ku,
                tp, *kg, *fb, self._tx, pp, pvec, *pmat, lift_dir, *osc, *vivarr, vs, vp,
                *hat, rp, c_start, c_delta, *self._flow_mats,
                *(_SYNC_OFF if sync is None else sync.kernel_terms()))
        if key is not None:
            self._held = (key, args[3:])
        return args, ten, viv or sync

    # -- stepping ---------------------------------------------------------------------------
    def step(self, n: int) -> None:
        """Advance by n steps (the caller checks the state is finite)."""
        sim = self.sim
        left = int(n)
        tick = False    # the next step ends a ramp or rebuilds the flow's matrices
        while left > 0:
            ramped = False
            view = sim.kernel_view()
            if view.current_ramp is not None or view.flow_ramp is not None:
                if view.hooked or tick:
                    sim.tick_ramps()     # hooks hear every change; an end is Python's: one step
                    k = 1
                else:
                    ramped, k = True, left
            else:
                k = left
            args, ten, viv = self._args(k, ramped)
            done, status, scale_changed = run_steps(*args)
            sim.step_count += done
            left -= done
            if isinstance(viv, VivCoupling):
                viv.set_kernel_counters(args[_VS])
            if scale_changed:
                sim.note_arrays_changed()
            tick = ramped and status == 2
            if ramped and done:
                self._ramps_reached()
            elif status == 1 and ten is not None:
                ten.refactor_now(sim)

    def _ramps_reached(self) -> None:
        """The simulator's inputs as the kernel's ramps left them: those of the last step done
        (its t_mid, as tick_ramps and the kernel compute it)."""
        sim = self.sim
        t_last = sim.kernel_view().time0 + (sim.step_count - 1) * sim.dt
        sim.ramp_inputs(t_last + (1.0 - sim.params.alpha_f) * sim.dt)

    def load_cached(self) -> bool:
        """Make the kernel ready for this simulator's terms from Numba's cache alone (a call
        of zero steps); False, with nothing compiled, when the cache does not hold it."""
        global _COMPILED
        args, _, _ = self._args(0)
        if call_if_cached(run_steps, args):
            _COMPILED = True
            return True
        return False

    def compile(self, out=None) -> float:
        """Compile the kernel for this simulator's terms (a call of zero steps), printing to
        ``out`` (default stderr) when Numba's cache misses; returns the time taken [s]."""
        global _COMPILED
        t0 = time.perf_counter()
        if not self.load_cached():
            if not _COMPILED:
                print(f"compiling the step kernel (first start after install, "
                      f"~{COMPILE_SECONDS} s)", file=out or sys.stderr, flush=True)
            args, _, _ = self._args(0)
            run_steps(*args)
        _COMPILED = True
        return time.perf_counter() - t0
