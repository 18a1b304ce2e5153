"""The node's decisions on recorded inputs: which it applied, which it refused (no ROS).

The node records every input as it received it, accepted or not (``riser replay`` re-applies
them and takes the same decisions). The analysis must only use what the node applied: an
input it refused (NaN, a current of 1e300 or 10.01 m/s, an empty profile, a static state
beyond yield) never reached the riser. :func:`admit_inputs` takes the node's decisions again:
each recorded input, in log-time order, goes through the node's own path
(:func:`riser_ros.recording.inputs.apply_input`, the checks of the Simulator) on a Simulator
of the recorded configuration that is never stepped, and is kept if accepted.

The decisions depend on the inputs only (divergence with the present tension, T_e > 0 with
the present flow, the static state under the present inputs), not on the moving state, so a
Simulator at rest takes the node's decisions, with one difference: ramps (``flow.ramp_time``,
``top.ramp_time``) are taken as reached at once, so the acceleration check of a flow ramp is
not made again. A run of identical inputs costs one check: an input equal to one already
decided since the last change of the inputs gets the same decision.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from ..model import Config, Simulator
from ..model.solver import reason_of
from ..recording.inputs import apply_input

__all__ = ["admit_inputs"]


def _hashable(value: Any) -> Any:
    if isinstance(value, (list, tuple)):
        return tuple(_hashable(v) for v in value)
    try:
        hash(value)
    except TypeError:
        return tuple(_hashable(v) for v in value)
    return value


def admit_inputs(cfg: Config, received: Iterable[tuple[int, str, Any]]
                 ) -> tuple[list[tuple[int, str, Any]], dict[str, int], str | None]:
    """The recorded inputs the node accepted: ``received`` as (log time [ns], input topic,
    fields as :func:`~riser_ros.recording.inputs.decode_input` gives them), in any order;
    returns (accepted, in log-time order; rejections per reason; None, or why no decision
    could be taken: then every input is kept)."""
    items = sorted(received, key=lambda e: e[0])
    try:
        sim = Simulator(cfg.replace(**{"solver.kernel": "numpy"}))
    except ValueError as exc:
        return items, {}, f"the recorded inputs were not checked ({exc})"
    accepted: list[tuple[int, str, Any]] = []
    rejected: dict[str, int] = {}
    present: dict[str, Any] = {}
    decided: dict[tuple[str, Any], str | None] = {}   # valid until the inputs change
    for item in items:
        _, topic, fields = item
        key = (topic, _hashable(fields))
        if key in decided:
            reason = decided[key]
        else:
            try:
                apply_input(sim, topic, fields, flow_ramp_time=0.0, offset_ramp_time=0.0)
                reason = None
            except ValueError as exc:
                reason = reason_of(exc)
            if reason is None and present.get(topic) != key[1]:
                decided.clear()          # the inputs changed: earlier decisions may not hold
                present[topic] = key[1]
            decided[key] = reason
        if reason is None:
            accepted.append(item)
        else:
            rejected[reason] = rejected.get(reason, 0) + 1
    return accepted, rejected, None
