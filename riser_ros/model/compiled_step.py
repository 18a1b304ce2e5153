"""The compiled route of :meth:`Simulator.step` (``solver.kernel: compiled``): gathers the
step's terms as arrays and numbers, runs :func:`.step_kernel.run_steps` for many steps per
call and handles, in Python, what the kernel hands back (a refactor of the tension variation,
a changed drag scale).

Load hooks: the built-in ones (:class:`~.tension_variation.TensionVariation`,
:class:`~.viv_coupling.VivCoupling`, :class:`~.top_motion.TopMotion`) hand the kernel their
arrays through a public ``kernel_terms`` method each (the kernel advances them in place; VIV's
counters come back through ``set_kernel_counters``, a due refactor through
``TensionVariation.refactor_now``); a simulator carrying any other
hook steps with the numpy kernel (:func:`unsupported_hooks`; the simulator logs it once).
While a ramp of the inputs runs (current, flow) the ramp ticks in Python before every step and
the kernel does one step at a time, so ramped runs keep exactly the numpy path's inputs.

Packed numbers (float64 vectors, by index): ``al`` = [alpha_m, (1 - af) dt, dt, dt^2 (1/2 -
beta), dt^2 beta, dt (1 - gamma), dt gamma]; ``tp`` (tension) = [T_mean, dT, omega, T_b, tau,
refactor threshold, c0, c1, c2, feedback] [N, N, rad/s, N, s, N, -, s, s^2, -]; ``pp`` (top) =
[t0, ramp, omega, harmonic, tau, k, first coupling row] [s, s, rad/s, -, s, kg/m^2, -]; ``vp``
(VIV) = [stride, alpha, drag amplification, samples per refresh, D_o, k] [-, -, -, -, m,
kg/m^2]; ``vs`` (VIV state) = [weight, count, amplification count].
"""

from __future__ import annotations

import inspect
import os
import sys
import time
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from .integrator import csr_triple
from .step_kernel import run_steps
from .tension_variation import TensionVariation
from .top_motion import TopMotion
from .viv_coupling import VivCoupling

if TYPE_CHECKING:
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
            if type(h) not in (TensionVariation, VivCoupling, TopMotion)]


def _kernel_sources() -> list[str]:
    """The source files compiled into run_steps (Numba's cache keys on its own file only)."""
    from . import banded_kernel, step_kernel
    return [step_kernel.__file__, banded_kernel.__file__]


def _cache_fresh() -> bool:
    """Whether Numba's cache holds the kernel for the present sources (no compile needed).
    A cache older than any kernel source (e.g. banded_kernel.py edited in a symlink install,
    which Numba would not notice) is flushed so that the kernel is compiled again."""
    try:
        cache = run_steps._cache
        index = cache._cache_file._index_path
        if not os.path.exists(index):
            return False
        if os.path.getmtime(index) < max(os.path.getmtime(f) for f in _kernel_sources()):
            cache.flush()
            return False
        return True
    except (AttributeError, OSError, TypeError):
        return False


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

    def _tension_terms(self, hook: TensionVariation | None):
        if hook is None:
            return np.zeros(10), _CSR0, self._fb_dummy()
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

    def _viv_terms(self, hook: VivCoupling | None):
        sim = self.sim
        if hook is None:
            o = (_E1,) * 8
            a = (_E2, _E1, _E2, _E2, _E2, _E2, _E1, _E1)
            return np.zeros((2, 0)), o, a, np.zeros(3), np.zeros(6), _CSR0
        lift_dir, o, a, vs, vp = hook.kernel_terms(sim._drag_scale, sim._kd)
        hq = sim._quad.hat
        if getattr(self, "_hat_src", None) is not hq:
            self._hat_src, self._hat = hq, csr_triple(hq)
        return lift_dir, o, a, vs, vp, self._hat

    def _args(self, n_steps: int):
        """The kernel's arguments for ``n_steps`` steps, the tension variation and VIV hooks.
        Without hooks everything but the step count and the time is what the simulator's
        version (bumped whenever an input or a rebuild replaces an array) says it is, so the
        tuple is built once per version; a hook's terms may change every call."""
        sim = self.sim
        key = None if sim._hooks.before else (sim._version, id(sim.op), id(sim._quad),
                                              id(sim.riser), id(sim.buf))
        if key is not None and self._held[0] == key:
            return (n_steps, sim._time0, sim.step_count) + self._held[1], None, None
        op = sim.op
        self._riser_terms()
        bands, pf, solve = op.kernel_terms()
        r = sim.riser
        q = sim._quad
        if getattr(self, "_interp_src", None) is not q:
            self._interp_src, self._interp = q, point_stencil(q.interp, q.weight)
        ten = viv = top = None
        for h in sim.hooks:
            if type(h) is TensionVariation:
                ten = h
            elif type(h) is VivCoupling:
                viv = h
            elif type(h) is TopMotion:
                top = h
        extra = sim._extra
        dof = op.dof_force
        has_hooks = bool(sim._hooks.before)
        flags = np.array([extra is not None, dof is not None, has_hooks, ten is not None,
                          viv is not None, top is not None], np.int64)
        um = op.update_matrix
        al = np.array([op.params.alpha_m, op.predict, sim.dt, um[0, 2], um[0, 3], um[1, 2],
                       um[1, 3]])
        dims = np.array([op.n, r.n_t, r.n_nodes, q.size], np.int64)
        pts = (sim._c_pts, sim._k_pts, sim._ct, _E2 if extra is None else extra,
               op.point_force, sim._vg)
        tp, kg, fb = self._tension_terms(ten)
        pp, pvec, pmat = self._top_terms(top)
        lift_dir, osc, vivarr, vs, vp, hat = self._viv_terms(viv)
        kind, fac, piv, kl, ku = solve
        args = (n_steps, sim._time0, sim.step_count, dims, flags, al, sim.buf, sim._a_prev,
                *self._interp, *pts, bands, *pf, op.f_const,
                np.zeros((2, op.n)) if dof is None else dof, kind, fac, piv, kl, ku,
                tp, *kg, *fb, self._tx, pp, pvec, *pmat, lift_dir, *osc, *vivarr, vs, vp,
                *hat)
        if key is not None:
            self._held = (key, args[3:])
        return args, ten, viv

    # -- stepping ---------------------------------------------------------------------------
    def step(self, n: int) -> None:
        """Advance by n steps (the caller checks the state is finite)."""
        sim = self.sim
        left = int(n)
        while left > 0:
            if sim._ramps:
                sim._tick_ramps()
                k = 1
            else:
                k = left
            args, ten, viv = self._args(k)
            done, status, scale_changed = run_steps(*args)
            sim.step_count += done
            left -= done
            if viv is not None:
                viv.set_kernel_counters(args[_VS])
            if scale_changed:
                sim._version += 1
            if status == 1 and ten is not None:
                ten.refactor_now(sim)

    def compile(self, out=None) -> float:
        """Compile the kernel for this simulator's terms (a call of zero steps), printing to
        ``out`` (default stderr) when Numba's cache misses; returns the time taken [s]."""
        global _COMPILED
        t0 = time.perf_counter()
        if not _COMPILED and not _cache_fresh():
            print(f"compiling the step kernel (first start after install, ~{COMPILE_SECONDS} s)",
                  file=out or sys.stderr, flush=True)
        args, _, _ = self._args(0)
        run_steps(*args)
        _COMPILED = True
        return time.perf_counter() - t0
