"""The loads on the riser: the current as a field and its Morison drag, the moving top pin,
the varying top tension, the load-hook protocol through which load terms join the step, and the
``hydro.*``, ``current.*``, ``flow.*`` and ``top.*`` keys (settings.py)."""

from .current_field import CurrentField
from .hydrodynamics import configured_current

__all__ = ["CurrentField", "configured_current"]
