"""How much work and memory an offline run asks for, refused beyond a bound (no ROS).

``riser sim`` (and each sweep case) holds every output sample in memory and steps whole
``solver.dt`` steps: a ``--duration 1e12`` or a ``solver.dt`` of 1e-9 s is billions of steps or
terabytes of samples, which would run for days or fail with MemoryError long after it started.
:func:`check_run_size` estimates both before anything runs and refuses, in one line with the
estimate, a run of more than :data:`MAX_STEPS` steps or :data:`MAX_SAMPLE_BYTES` of samples;
``riser sim --max-steps N --max-memory MIB`` raises the bounds. A sweep holds every case's
config before any runs: more than :data:`MAX_CASES` is refused (``--max-cases``).
"""

from __future__ import annotations

import math

__all__ = ["MAX_STEPS", "MAX_SAMPLE_BYTES", "MAX_CASES", "RunSizeError", "check_run_size",
           "SAMPLE_VALUES_PER_NODE"]

#: Most solver steps of one run [-] (about two minutes at 100 elements on this machine).
MAX_STEPS = 20_000_000
#: Most memory for the samples a run holds [bytes].
MAX_SAMPLE_BYTES = 2 << 30
#: Most cases of one sweep [-] (``riser sweep --max-cases`` for more): each case holds its
#: config before anything runs.
MAX_CASES = 10_000
#: Floats held per node and sample: displacement 3, moments 2, tension 2, stress 1, current 2.
SAMPLE_VALUES_PER_NODE = 10
#: Steps per second of the compiled kernel at one element, for the estimate [1/s]: the
#: docs/performance.md's figure, 156,000 steps/s at 100 elements, times 100 (a step costs about n).
_STEP_RATE_1 = 1.56e7


class RunSizeError(ValueError):
    """A run larger than the bounds (the message has the estimate and the way round)."""


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.3g} days"


def check_run_size(n_elements: int, dt: float, duration: float, sample_rate: float,
                   max_steps: float = MAX_STEPS, max_bytes: float = MAX_SAMPLE_BYTES
                   ) -> tuple[int, int]:
    """(steps, sample bytes) of a run of ``duration`` [s] at ``dt`` [s], sampled at
    ``sample_rate`` [Hz] on ``n_elements`` elements; RunSizeError beyond ``max_steps`` [-] or
    ``max_bytes`` [bytes] (and for non-finite or negative inputs)."""
    for name, v in (("duration", duration), ("solver.dt", dt), ("sample rate", sample_rate)):
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise RunSizeError(f"{name} must be finite, got {v!r}")
    if duration < 0 or dt <= 0 or sample_rate <= 0:
        raise RunSizeError("duration must be >= 0 s, solver.dt and the sample rate > 0")
    steps = duration / dt
    if steps > max_steps:
        est = steps * n_elements / _STEP_RATE_1
        raise RunSizeError(
            f"{steps:.3g} steps (duration {duration:g} s / solver.dt {dt:g} s), more than "
            f"{max_steps:.3g} (about {_duration(est)} of stepping at {n_elements} elements); "
            "shorten the run, or raise the bound with --max-steps")
    n_steps = int(math.floor(steps + 1e-9))
    every = max(1, int(round(1.0 / (sample_rate * dt))))
    size = (n_steps // every + 1) * (n_elements + 1) * SAMPLE_VALUES_PER_NODE * 8
    if size > max_bytes:
        raise RunSizeError(
            f"the samples would take {size / 2**30:.3g} GiB of memory ({n_steps // every + 1} "
            f"samples of {n_elements + 1} nodes), more than {max_bytes / 2**30:.3g} GiB; "
            "lower --sample-rate, shorten the run, or raise the bound with --max-memory")
    return n_steps, size
