"""The one step loop: the Simulator (re-exported by riser_ros.model) with its inputs and
outputs, generalized-alpha integration, the banded solve, the compiled (Numba) kernel and its
cache (kernel_cache.py, which imports Numba: imported by its path), input checks and
plausibility, and the ``solver.*`` keys (settings.py)."""

from .input_guard import RejectionCounter, guarded, reason_of
from .inputs import finite_number
from .plausibility import implausibility

__all__ = ["RejectionCounter", "guarded", "reason_of", "finite_number", "implausibility"]
