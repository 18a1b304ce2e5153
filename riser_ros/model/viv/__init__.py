"""Vortex-induced vibration: Thorsen's synchronisation model and its coefficient sets, the
Facchinetti wake oscillator, their couplings to the riser and time step, the harness of one
degree of freedom, the live mode monitor, and the ``viv.*`` keys (settings.py)."""

from .monitor import ROWS, VivMonitor, VivState

__all__ = ["ROWS", "VivMonitor", "VivState"]
