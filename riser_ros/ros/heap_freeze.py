"""The Python heap of a real-time executable: no full garbage collection inside a tick.

A riser_node holds about 130,000 long-lived objects once rclpy, NumPy, SciPy, Numba and its
compiled kernel are loaded. Python's oldest-generation collection walks them all, 60-75 ms on the
reference machine (``python bench/bench_gc.py``), and comes when the young generations have
promoted enough of the start-up's objects, typically a second or two into the run: inside a
tick of 20 ms budget, that drops 40 to 130 steps as overrun. :func:`settle` collects once
before the node spins and freezes what survives (``gc.freeze``: kept out of every later
collection), so later collections walk only what the run itself keeps, which is little. The
switch to a kernel compiled in the background (:mod:`riser_ros.model.solver.kernel_cache`) loads
Numba's objects in the middle of the run; :func:`freeze_new` freezes them without a collection.
"""

from __future__ import annotations

import gc


def settle() -> None:
    """Collect every generation once and freeze the survivors (before the spin: its 0.1 s
    costs no tick)."""
    gc.collect()
    gc.freeze()


def freeze_new() -> None:
    """Freeze the objects made since the last freeze, without a collection (in a tick: cheap,
    it moves the generations' lists; what of them is garbage stays, a few kB)."""
    gc.freeze()
