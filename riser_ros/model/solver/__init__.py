"""The one step loop: the Simulator with its inputs and outputs, generalized-alpha integration,
the banded solve, the compiled (Numba) kernel and its cache, input checks and plausibility.
The Simulator itself: :mod:`riser_ros.model`; the kernel cache (which imports Numba):
:mod:`.kernel_cache`.
"""

from .input_guard import RejectionCounter, guarded, reason_of
from .inputs import finite_number
from .plausibility import implausibility

__all__ = ["RejectionCounter", "guarded", "reason_of", "finite_number", "implausibility"]
