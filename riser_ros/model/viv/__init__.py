"""Vortex-induced vibration: Thorsen's synchronisation model and its coefficient sets, the
Facchinetti wake oscillator, their couplings to the riser, the one-degree-of-freedom harness
and the live mode monitor."""

from .monitor import ROWS, VivMonitor, VivState

__all__ = ["ROWS", "VivMonitor", "VivState"]
