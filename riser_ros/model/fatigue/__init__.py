"""Fatigue of the riser's wall: DNV-RP-C203 S-N curves, rainflow and Dirlik damage, the live
monitor of a run's outputs, and the ``fatigue.*`` keys (settings.py)."""

from .damage import SECONDS_PER_YEAR, life_years, rainflow_cycles
from .monitor import FatigueMonitor, FatigueState, HotSpots, curve_of

__all__ = ["SECONDS_PER_YEAR", "life_years", "rainflow_cycles", "FatigueMonitor", "FatigueState",
           "HotSpots", "curve_of"]
