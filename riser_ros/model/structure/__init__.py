"""The riser as a structure: Hermite beam and bar elements, the assembled riser, its effective
tension, statics and modes, and the outputs (displacements, moments, stress) of a state."""

from .outputs import fibre_stress

__all__ = ["fibre_stress"]
