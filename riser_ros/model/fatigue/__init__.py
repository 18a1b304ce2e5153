"""Fatigue of the riser's wall: DNV-RP-C203 S-N curves, rainflow and Dirlik damage, and the
live monitor of a run's outputs."""
