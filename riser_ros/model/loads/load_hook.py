"""The load hook: how a load term beyond the Morison drag plugs into the step of a
:class:`~riser_ros.model.solver.simulator.Simulator` (``sim.add_hook(hook)``,
``sim.remove_hook(hook)``).

One step of ``Simulator.step`` from t_n to t_{n+1} = t_n + dt:

1. ramps of the inputs tick to t_{n+1-af} (hooks are told of a changed current, see below);
2. the predicted velocity v* = v_n + (1 - af) dt a_{n-am}, a_{n-am} = (1 - am) a_n + am a_{n-1};
3. the nodal loads ``force`` (2, n_nodes) [N/m]: Morison drag k_j |c - v*| (c - v*) + C_t v* at
   the interior nodes (k_j = k ``sim.drag_scale[j]``; C_t v* restores the part of the drag held
   implicitly in the damping matrix), the drag on the still pinned end nodes;
4. ``sim.dof_force`` is zeroed (when a hook adds DOF loads), then every hook's
   :meth:`LoadHook.before_solve`, in the order they were added;
5. the inertia force of an accelerating current (while a current ramps);
6. the generalized-alpha solve and update: the state is now at t_{n+1} and ``sim.time`` too;
7. every hook's :meth:`LoadHook.after_solve`.

Besides the two required methods a hook may define (the simulator looks for them when the hook
is added):

- ``inputs_changed(sim, changed)``: ``changed`` a frozenset of names out of
  :data:`INPUT_NAMES`, called after an input changed (every tick of a ramp included) and, with
  "reset", after :meth:`Simulator.reset` put the state back;
- ``adds_dof_loads = True`` (an attribute): the hook also adds loads on the DOFs themselves
  (forces and moments, e.g. a prescribed boundary motion's coupling load or a geometric
  stiffness correction) into ``sim.dof_force`` (2, n) [N, N m], plane-major, in
  before_solve; the simulator zeroes that array at every step before the hooks run, so no
  hook restores anything and hooks compose in any order;
- ``present_load(sim, force)``: add the hook's load at the present time t_n into ``force``
  (2, n_nodes) [N/m]; the simulator needs it for the consistent acceleration
  M^-1 (F - C v - K u) at a start and when an input jumps. A hook without it counts as no load
  there.

A hook must not resize or replace the arrays it is given or reads; it may call the
simulator's input methods (they take effect from the next step).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from ..solver.simulator import Simulator

#: The names ``inputs_changed`` may receive.
INPUT_NAMES = frozenset({"current", "flow_rate", "top_tension", "coefficients", "reset"})


@runtime_checkable
class LoadHook(Protocol):
    """A load term of the step (see the module docstring for the order of a step)."""

    def before_solve(self, sim: "Simulator", force: np.ndarray) -> None:
        """Add loads at t_{n+1-af} into force (2, n_nodes) [N/m], plane-major (row 0 x, row 1 y)."""

    def after_solve(self, sim: "Simulator") -> None:
        """Update own state after the structural solve of the step."""


class LoadHooks:
    """The load hooks of one simulator, in the order they run, with their methods collected
    (the optional ones where a hook defines them)."""

    def __init__(self) -> None:
        self._hooks: list[LoadHook] = []
        self.before: tuple = ()      # bound before_solve, in order
        self.after: tuple = ()       # bound after_solve
        self._on_inputs: tuple = ()  # bound inputs_changed, where defined
        self._present: tuple = ()    # bound present_load, where defined
        self.dof_users = False       # whether a hook adds into sim.dof_force

    def add(self, hook: LoadHook) -> None:
        if not isinstance(hook, LoadHook):
            raise TypeError(f"{type(hook).__name__} has no before_solve and after_solve")
        if any(h is hook for h in self._hooks):
            raise ValueError("this hook is already added")
        self._hooks.append(hook)
        self._collect()

    def remove(self, hook: LoadHook) -> None:
        for i, h in enumerate(self._hooks):
            if h is hook:
                del self._hooks[i]
                self._collect()
                return
        raise ValueError("this hook was not added")

    def __iter__(self):
        return iter(tuple(self._hooks))

    def _collect(self) -> None:
        hooks = self._hooks
        self.before = tuple(h.before_solve for h in hooks)
        self.after = tuple(h.after_solve for h in hooks)
        self._on_inputs = tuple(h.inputs_changed for h in hooks
                                if callable(getattr(h, "inputs_changed", None)))
        self._present = tuple(h.present_load for h in hooks
                              if callable(getattr(h, "present_load", None)))
        self.dof_users = any(getattr(h, "adds_dof_loads", False) for h in hooks)

    @property
    def loads_present(self) -> bool:
        """Whether any hook reports a present load."""
        return bool(self._present)

    def inputs_changed(self, sim: "Simulator", changed: frozenset[str]) -> None:
        """Tell the hooks that define ``inputs_changed``."""
        for fn in self._on_inputs:
            fn(sim, changed)

    def present_load(self, sim: "Simulator", force: np.ndarray) -> None:
        """Add the present loads of the hooks that define ``present_load`` into force
        (2, n_nodes) [N/m]."""
        for fn in self._present:
            fn(sim, force)
