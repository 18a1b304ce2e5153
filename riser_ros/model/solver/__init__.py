"""The one step loop: the Simulator with its inputs and outputs, generalized-alpha integration,
the banded solve, the compiled (Numba) kernel and its cache, input checks and plausibility."""
