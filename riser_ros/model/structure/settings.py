"""The structure's configuration keys, each declared once: ``riser.*`` (the line properties) and
``fluid.*`` (the water, the contents, gravity)."""

from __future__ import annotations

from dataclasses import dataclass

from ..config_fields import Section, check, declare

#: Gauge pressures [Pa]: from vacuum (absolute 0) to 1 GPa.
_GAUGE = "[-101325, 1e9]"


@dataclass(frozen=True)
class RiserConfig(Section):
    """Line properties of the riser [SI]."""

    SECTION = "riser"
    length: float = declare(13.12, "m", "length pin to pin L", "(0, 1e4]")
    outer_diameter: float = declare(0.028, "m", "hydrodynamic outer diameter D_o", "(0, 10]")
    inner_diameter: float = declare(0.015, "m", "bore D_i (below D_o)", "(0, 10]")
    structural_outer_diameter: float = declare(-1.0, "m", "outer diameter D_s of the "
                                               "structural wall, for the fatigue stress "
                                               "(< 0: riser.outer_diameter; a cover or "
                                               "coating excluded)", "[-1, 10]")
    bending_stiffness: float = declare(29.88, "N m^2", "bending stiffness EI", "(0, 1e12]")
    axial_stiffness: float = declare(2.5e6, "N", "axial stiffness EA", "(0, 1e12]")
    youngs_modulus: float = declare(1.0e11, "Pa", "Young's modulus E (wall area EA/E and "
                                    "second moment EI/E, for the stresses)", "(0, 1e12]")
    mass_per_length: float = declare(1.845, "kg/m", "mass per unit length: structural, or "
                                     "including the contents (mass_includes_contents)",
                                     "(0, 1e5]")
    mass_includes_contents: bool = declare(True, "-", "mass_per_length includes the contents")
    top_tension: float = declare(1000.0, "N", "applied true wall tension at the top pin",
                                 "(0, 1e8]", runtime=True)
    internal_pressure_top: float = declare(0.0, "Pa", "internal gauge pressure at the top",
                                           _GAUGE)
    external_pressure_top: float = declare(0.0, "Pa", "external gauge pressure at the top",
                                           _GAUGE)
    damping_ratio: float = declare(0.005, "-", "structural (Rayleigh) damping ratio, fitted "
                                   "at the 1st and 10th transverse modes", "[0, 1)")
    tension_amplitude: float = declare(0.0, "N", "amplitude dT of the top tension's variation "
                                       "T_top + dT sin(2 pi t / T) (tensioner, heave); below "
                                       "riser.top_tension", "[0, 1e8]", runtime=True)
    tension_period: float = declare(10.0, "s", "period T of the top tension's variation",
                                    "(0, 1e6]", runtime=True)
    top_spring: float = declare(0.0, "N/m", "stiffness of the top tensioner in series with "
                                "the riser: the top tension rises by k_s dL as the riser bows "
                                "(dL its geometric shortening, k_s the spring in series with "
                                "the riser's axial compliance L/EA); 0: constant tension",
                                "[0, 1e12]")
    axial_tension_feedback: bool = declare(False, "-", "add the dynamic axial strain "
                                           "EA (dw/dz - its static value) to the effective "
                                           "tension of the transverse motion")

    yield_stress: float = declare(355.0e6, "Pa", "yield stress of the wall: a fibre stress "
                                  "beyond it is an implausible state (not published; reset, "
                                  "ERROR); with EA/E it bounds the top tension", "(0, 1e10]")
    max_top_tension: float = declare(-1.0, "N", "largest top tension accepted, with its "
                                     "variation (< 0: the wall's yield load yield_stress EA/E)",
                                     "[-1, 1e10]")

    def top_tension_limit(self) -> float:
        """The largest top tension accepted [N]: max_top_tension, or when that is negative the
        wall's yield load yield_stress x EA / E."""
        if self.max_top_tension >= 0:
            return self.max_top_tension
        return self.yield_stress * self.axial_stiffness / self.youngs_modulus

    def __post_init__(self) -> None:
        super().__post_init__()
        check(self.top_tension + self.tension_amplitude <= self.top_tension_limit(),
              "riser.top_tension", f"{self.top_tension:.6g} N (+ {self.tension_amplitude:.6g}"
              f" N variation) beyond the limit {self.top_tension_limit():.6g} N "
              "(riser.max_top_tension, or the yield load riser.yield_stress x EA/E)")
        check(self.inner_diameter < self.outer_diameter, "riser.inner_diameter",
              f"must be smaller than riser.outer_diameter ({self.outer_diameter})")
        check(self.structural_outer_diameter < 0
              or self.structural_outer_diameter > self.inner_diameter,
              "riser.structural_outer_diameter",
              f"must be negative (riser.outer_diameter) or above riser.inner_diameter "
              f"({self.inner_diameter})")
        check(self.tension_amplitude < self.top_tension, "riser.tension_amplitude",
              f"must be below riser.top_tension ({self.top_tension} N): the top tension "
              "T_top - dT at the cycle's minimum must stay positive")


@dataclass(frozen=True)
class FluidConfig(Section):
    """Fluids and gravity."""

    SECTION = "fluid"
    water_density: float = declare(1000.0, "kg/m^3", "water density rho_w (sea or fresh)",
                                   "(0, 2000]")
    contents_density: float = declare(1000.0, "kg/m^3", "density of the contents rho_i",
                                      "[0, 20000]")
    gravity: float = declare(9.81, "m/s^2", "gravitational acceleration g", "[0, 100]")
