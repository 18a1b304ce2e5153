"""The VIV time step: both models resolve the shedding period T_s = D / (f U_max) with
STEPS_PER_SHEDDING_PERIOD steps at least (docs/physics.md §10); a coarser ``solver.dt`` is
warned about (:class:`VivTimeStepWarning`) and kept in the coupling's ``warnings``."""

from __future__ import annotations

import math
import warnings

#: The time step should resolve the shedding period T_s = D_o / (f U_max) this many times (f:
#: the Strouhal number St, or the synchronisation model's centre frequency f_0).
STEPS_PER_SHEDDING_PERIOD = 200


class VivTimeStepWarning(UserWarning):
    """solver.dt is too coarse for the VIV model at the present current."""


def guard_time_step(dt: float, period: float, frequency: float, diameter: float,
                    period_name: str, model: str, messages: list[str]) -> None:
    """Warn (:class:`VivTimeStepWarning`) and append to ``messages`` (once per distinct
    message) when ``dt`` [s] exceeds 1/STEPS_PER_SHEDDING_PERIOD of the shortest shedding
    ``period`` [s] (inf: no current), the period D / (``frequency`` U_max) [-, m]; the text
    names the period (``period_name``) and the ``model``."""
    if not math.isfinite(period) or dt <= period / STEPS_PER_SHEDDING_PERIOD * (1 + 1e-9):
        return
    u_max = diameter / (frequency * period)
    msg = (f"solver.dt = {dt:.4g} s exceeds 1/{STEPS_PER_SHEDDING_PERIOD} of the "
           f"{period_name} = {period:.4g} s at U_max = {u_max:.3g} m/s; use "
           f"dt <= {period / STEPS_PER_SHEDDING_PERIOD:.3g} s for {model}")
    if not messages or messages[-1] != msg:
        messages.append(msg)
        warnings.warn(msg, VivTimeStepWarning, stacklevel=5)
