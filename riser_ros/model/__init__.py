"""The riser solver core: numpy and scipy only, no ROS.

>>> from riser_ros.model import load_config, Riser, Simulator
"""

from .config import Config, ConfigError, apply_overrides, dump_yaml, load_config
from .structure.effective_tension import LineProperties, TensionError
from .loads.hydrodynamics import CurrentError
from .loads.load_hook import LoadHook
from .structure.modes import Modes, compute_modes
from .structure.riser import DivergenceError, Riser, uniform_tension_frequency
from .solver.simulator import InputError, NonFiniteStateError, Simulator
from .structure.statics import StaticState, solve_static

__all__ = ["Config", "ConfigError", "apply_overrides", "dump_yaml", "load_config",
           "LineProperties", "TensionError", "CurrentError", "LoadHook", "Modes", "compute_modes",
           "DivergenceError", "Riser", "uniform_tension_frequency", "InputError",
           "NonFiniteStateError", "Simulator", "StaticState", "solve_static"]
