"""The riser solver core: numpy and scipy only, no ROS.

The configuration is at this level (config.py: the Config, read from a ROS 2 parameter file;
config_fields.py: how a key is declared and checked; bounded_yaml.py), the physics in one
subpackage per concept: structure/, loads/, viv/, fatigue/, solver/ (the Simulator) and runs/
(offline runs, schedules, pacing), each declaring its own keys in its settings.py.

>>> from riser_ros.model import load_config, Riser, Simulator
"""

from .config import Config, ConfigError, apply_overrides, dump_yaml, load_config
from .loads.hydrodynamics import CurrentError
from .loads.load_hook import LoadHook
from .runs.run import InputEvent, RunResult, parse_event, run_simulation, summarise
from .solver.inputs import InputError
from .solver.simulator import NonFiniteStateError, Simulator
from .structure.effective_tension import TensionError
from .structure.modes import compute_modes
from .structure.riser import DivergenceError, Riser
from .structure.statics import solve_static

__all__ = ["Config", "ConfigError", "apply_overrides", "dump_yaml", "load_config", "CurrentError",
           "LoadHook", "InputEvent", "RunResult", "parse_event", "run_simulation", "summarise",
           "InputError", "NonFiniteStateError", "Simulator", "TensionError", "compute_modes",
           "DivergenceError", "Riser", "solve_static"]
