"""The loads on the riser: the current as a field and its Morison drag, the moving top pin,
the varying top tension, and the load-hook protocol through which load terms join the step."""

from .current_field import CurrentField
from .hydrodynamics import configured_current

__all__ = ["CurrentField", "configured_current"]
