"""Which kernel steps a Simulator (``solver.kernel``), and what the compiled one reads of it.

:class:`KernelChoice` holds a simulator's compiled step (:mod:`.compiled_step`, Numba) once it
is ready, and otherwise lets the numpy loop step: with ``kernel_compile="wait"`` the kernel is
compiled (or loaded from Numba's cache) before the first step (10 to 45 s once per install);
with ``"background"`` the numpy kernel steps at once while a child process compiles it
(:class:`~.kernel_cache.BackgroundCompile`), and the steps switch to the compiled kernel at the
first step call after the child is done (``switch_time``). The two kernels agree to rounding
(positions to 1e-11 relative), not bit for bit, so a run that switched depends, to that
rounding, on the step at which it switched, i.e. on how long the compile took. With the cache
warm both load the kernel and are the same. A simulator carrying a hook without a compiled
piece steps with numpy (logged once). This module imports Numba only when a kernel is used.

:class:`KernelView` is the interface of the compiled step to the simulator's step state: the
named arrays and numbers it reads (and, in place, advances), no private member.
"""

from __future__ import annotations

import logging
import sys
import time
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from ..loads.current_field import CurrentQuadrature
    from .inputs import Ramp
    from .simulator import Simulator

LOG = logging.getLogger(__name__)


class KernelView(NamedTuple):
    """A simulator's step state as the compiled step reads it (references, not copies: valid
    while ``version`` holds; shapes as in :mod:`.simulator`, n_g the current's points)."""

    #: bumped whenever the simulator replaces an array the step loop holds [-]
    version: int
    #: simulated time at which step_count was last zeroed (a reset) [s]
    time0: float
    #: the current's Gauss points (elevations, weights, the interpolation Q, the hat functions)
    quad: "CurrentQuadrature"
    #: the present current at the points (2, n_g) [m/s]
    c_pts: np.ndarray
    #: the drag factor at the points, k s(z_g) (n_g,) [kg/m^2]
    k_pts: np.ndarray
    #: the implicit drag damping k |c| at the points (n_g,) [kg/(m s)]
    ct: np.ndarray
    #: the inertia force of an accelerating current at the points (2, n_g) [N/m], or None
    extra: np.ndarray | None
    #: scratch: v* at the points (2, n_g) [m/s]
    vg: np.ndarray
    #: the transverse accelerations of the previous step (2, n_t) [m/s^2, rad/s^2]
    a_prev: np.ndarray
    #: the drag scale at the interior nodes (n_nodes - 2,) [-] (a hook's kernel writes it)
    drag_scale: np.ndarray
    #: the drag factor k = 1/2 rho_w C_D D_o [kg/m^2]
    kd: float
    #: the constant loads of the built matrices, before a flow ramp's correction (2, n) [N]
    f_const_base: np.ndarray
    #: the flow speed the matrices were built at [m/s]
    built_flow_speed: float
    #: the stiffness-proportional Rayleigh coefficient of the transverse block [s]
    rayleigh_a1: float
    #: the current's ramp (node and point values, plane-major) and the flow rate's, or None
    current_ramp: "Ramp | None"
    flow_ramp: "Ramp | None"
    #: whether a load hook runs before the solve (then the kernel does one step per call)
    hooked: bool


class KernelChoice:
    """The kernel of one simulator (see the module docstring): ``compiled`` (a
    :class:`~.compiled_step.CompiledStep` or None), ``background`` (the compile awaited, or
    None), ``compile_seconds`` [s] (to compile or load the kernel), ``switch_time`` [s] (the
    simulated time of a switch from numpy, or None)."""

    def __init__(self, sim: "Simulator", kernel_compile: str) -> None:
        self.compiled = None
        self.background = None
        self.compile_seconds = 0.0
        self.switch_time: float | None = None
        self._fallback_noted = False
        if sim.config.solver.kernel != "compiled":
            return
        try:
            from .compiled_step import CompiledStep  # imports Numba
        except ImportError as exc:   # numba missing: the reference kernel still runs
            LOG.warning("solver.kernel compiled needs numba (%s): stepping with numpy", exc)
            return
        compiled = CompiledStep(sim)
        t0 = time.perf_counter()
        if kernel_compile == "wait" or compiled.load_cached():
            compiled.compile()
            self.compiled = compiled
        else:
            self._start_background_compile(sim)
        self.compile_seconds = time.perf_counter() - t0

    def name(self, sim: "Simulator") -> str:
        """The kernel the next step of ``sim`` runs on: "compiled" or "numpy"."""
        if self.compiled is None:
            return "numpy"
        from .compiled_step import unsupported_hooks
        return "numpy" if unsupported_hooks(sim) else "compiled"

    def step(self, sim: "Simulator", n: int) -> bool:
        """Advance ``sim`` by ``n`` steps with the compiled kernel if it can run them (True);
        False: the caller steps with numpy. A finished background compile is switched to
        first."""
        if self.background is not None and self.background.finished:
            self._switch(sim)
        if self.compiled is None:
            return False
        from .compiled_step import unsupported_hooks
        other = unsupported_hooks(sim)
        if not other:
            self.compiled.step(n)
            return True
        if not self._fallback_noted:
            self._fallback_noted = True
            LOG.info("hooks without a compiled piece (%s): stepping with the numpy kernel",
                     ", ".join(other))
        return False

    def _start_background_compile(self, sim: "Simulator") -> None:
        """Step with numpy until a child process has compiled the kernel."""
        from ..config import dump_yaml
        from .kernel_cache import BackgroundCompile
        self.background = job = BackgroundCompile(dump_yaml(sim.config))
        who = "another process" if job.pid is None else f"process {job.pid}"
        print(f"riser_ros: the step kernel is not compiled yet: stepping with numpy meanwhile; "
              f"{who} compiles it (once per install, 10 to 45 s)", file=sys.stderr, flush=True)

    def _switch(self, sim: "Simulator") -> None:
        """The background compile has ended: load its kernel and step with it from now on."""
        job, self.background = self.background, None
        from .compiled_step import CompiledStep
        compiled = CompiledStep(sim)
        if job.succeeded and compiled.load_cached():
            self.compiled = compiled
            self.switch_time = sim.time
            print(f"riser_ros: step kernel compiled: switched from numpy at t = "
                  f"{sim.time:.6g} s", file=sys.stderr, flush=True)
        elif job.pid is None:   # another process's compile, of other terms: compile ours
            self._start_background_compile(sim)
        else:
            print("riser_ros: the background compile of the step kernel failed: stepping with "
                  "numpy (`riser compile` shows why)", file=sys.stderr, flush=True)
