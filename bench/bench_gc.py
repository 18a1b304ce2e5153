"""Duration of Python's full garbage collection in a riser_node process, before and after
riser_ros.ros.heap_freeze.settle() (median of 5 collections each) [ms]. The node's tick budget is
1 / node.publish_rate (20 ms by default): a collection longer than that drops steps.

    python bench/bench_gc.py
"""

import gc
import statistics
import time

import rclpy  # noqa: F401 - loaded as the node has it
from riser_ros.model import Simulator, load_config
from riser_ros.ros import heap_freeze, node  # noqa: F401


def full_collections(n: int = 5) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        gc.collect()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


sim = Simulator(load_config("config/riser.yaml"))
sim.step(10)
print(f"kernel {sim.kernel}; objects tracked by the collector: {len(gc.get_objects())}")
print(f"full collection before settle(): {full_collections():.3g} ms (median of 5)")
heap_freeze.settle()
print(f"full collection after settle():  {full_collections():.3g} ms (median of 5)")
