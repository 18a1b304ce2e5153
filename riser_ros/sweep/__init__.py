"""Load-case sweeps on Dask distributed (``riser sweep``): a sweep file of cases (a cartesian
product of overrides, a list, or a current scatter diagram), each case a task on a
LocalCluster or an existing scheduler, results as Parquet/CSV, the long-term fatigue damage
of the scatter diagram and plots. Imports the model, recording and analysis layers; no ROS.

>>> from riser_ros.sweep import load_sweep, sweep_and_report
>>> summary = sweep_and_report(load_sweep("config/sweep.yaml"), "sweeps/sweep", workers=2)
"""

from .engine import SweepRun, run_sweep
from .report import format_report, sweep_and_report
from .spec import Case, Sweep, SweepError, case_key, load_sweep, sweep_from_dict

__all__ = ["SweepRun", "run_sweep", "format_report", "sweep_and_report", "Case", "Sweep",
           "SweepError", "case_key", "load_sweep", "sweep_from_dict"]
