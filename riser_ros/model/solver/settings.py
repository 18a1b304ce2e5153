"""The ``solver.*`` configuration keys, each declared once: mesh, time step, integration,
kernel."""

from __future__ import annotations

from dataclasses import dataclass

from ..config_fields import Section, check, declare


@dataclass(frozen=True)
class SolverConfig(Section):
    """Discretisation and time integration."""

    SECTION = "solver"
    n_elements: int = declare(100, "-", "number of finite elements", "[2, 5000]")
    dt: float = declare(0.001, "s", "fixed solver time step", "[1e-6, 1]")
    rho_inf: float = declare(0.8, "-", "generalized-alpha spectral radius at infinite "
                             "frequency (1 = average-acceleration Newmark)", "[0, 1]")
    kernel: str = declare("compiled", "-", "step kernel: compiled (Numba) or numpy (the "
                          "reference implementation)")

    def __post_init__(self) -> None:
        super().__post_init__()
        check(self.kernel in ("compiled", "numpy"), "solver.kernel",
              f"must be one of compiled, numpy, got {self.kernel!r}")
