"""Runs of the model: offline runs driven by input events, scenario schedules, the node's
pacing, run-size limits, the live monitors' cadence, the response statistics and the keys of a
run (settings.py: node, recording, analysis, control, live). The offline run (run.py) builds
on every other part, the fatigue monitor among them: riser_ros.model re-exports it."""

from .pacing import Pacer
from .response import (MIN_SAMPLES, dominant_frequency, response_modes, split_directions,
                       statistics_window, summarise_response)
from .run_size import MAX_CASES, MAX_SAMPLE_BYTES, MAX_STEPS, RunSizeError, check_run_size
from .schedule import Scenario, load_scenario
from .tick_budget import run_within

__all__ = ["Pacer", "MIN_SAMPLES", "dominant_frequency", "response_modes", "split_directions",
           "statistics_window", "summarise_response", "MAX_CASES", "MAX_SAMPLE_BYTES", "MAX_STEPS",
           "RunSizeError", "check_run_size", "Scenario", "load_scenario", "run_within"]
