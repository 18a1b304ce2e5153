"""The node's heap freeze (riser_ros/ros/heap_freeze.py): after settle() the oldest generation
that a full collection walks holds a few objects, not the ~130k long-lived ones of rclpy, NumPy,
SciPy and the node (the walk of those took 60-75 ms, three tick budgets: bench/bench_gc.py
measures it). Counts, not times: the collector's own lists."""

from __future__ import annotations

import gc

import pytest

from riser_ros.ros import heap_freeze, node  # noqa: F401  (the node's modules, as it spins)


@pytest.fixture
def unfrozen():
    gc.unfreeze()
    yield
    gc.unfreeze()    # the rest of the suite collects as usual


def test_settle_freezes_the_long_lived_objects(unfrozen):
    gc.collect()                       # what survives a full collection: the long-lived heap
    tracked = len(gc.get_objects())    # (in a suite, earlier tests' garbage is gone now)
    assert tracked > 50_000            # rclpy + NumPy + SciPy + the node: a heap worth freezing
    heap_freeze.settle()
    assert gc.get_freeze_count() >= 0.99 * tracked
    assert len(gc.get_objects()) <= 0.01 * tracked   # what a full collection still walks


def test_freeze_new_freezes_what_came_after_without_a_collection(unfrozen):
    heap_freeze.settle()
    frozen = gc.get_freeze_count()
    later = [[k] for k in range(10_000)]       # e.g. a kernel's objects, loaded in a tick
    heap_freeze.freeze_new()
    assert gc.get_freeze_count() >= frozen + len(later)
    assert len(gc.get_objects()) <= 0.01 * frozen
