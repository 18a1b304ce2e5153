"""The riser as a structure: Hermite beam and bar elements, the assembled riser, its effective
tension, statics and modes, the outputs (displacements, moments, stress) of a state, and the
``riser.*`` and ``fluid.*`` keys (settings.py)."""

from .outputs import fibre_stress

__all__ = ["fibre_stress"]
