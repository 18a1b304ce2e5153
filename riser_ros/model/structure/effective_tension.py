"""Line properties, effective and wall tension, internal pressure (docs/physics.md §2–§3).

Effective tension (Sparks):  T_e(z) = T_e,top - w_s (L - z) - m_i dU/dt (L - z),
T_e,top = T_top - p_i,top A_i + p_o,top A_o, and wall tension T_w = T_e + p_i A_i - p_o A_o
with p_i(z) = p_i,top + rho_i (g + dU/dt)(L - z) and p_o(z) = p_o,top + rho_w g (L - z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..config import Config


class TensionError(ValueError):
    """The effective tension is not positive somewhere along the riser."""


class TopTensionLimitError(TensionError):
    """A top tension beyond the wall's limit (riser.max_top_tension or its yield load)."""

    reason = "absurd_tension"


def check_top_tension_limit(limit: float, top_tension: float, amplitude: float = 0.0) -> None:
    """Raise :class:`TopTensionLimitError` if the top tension [N] plus its variation's
    amplitude [N] exceeds ``limit`` [N] (``RiserConfig.top_tension_limit()``)."""
    if top_tension + amplitude > limit:
        raise TopTensionLimitError(
            f"top tension {top_tension:.6g} N (+ {amplitude:.6g} N variation) beyond the limit "
            f"{limit:.6g} N (riser.max_top_tension, or the yield load riser.yield_stress x "
            "EA/E)")


@dataclass(frozen=True)
class LineProperties:
    """Per-unit-length properties derived from a config [SI].

    outer_area A_o, inner_area A_i [m^2]; structural_mass m_s (pipe only, no contents),
    contents_mass m_i = rho_i A_i, added_mass m_a = C_a rho_w A_o [kg/m];
    transverse_mass m_s + m_i + m_a and axial_mass m_s + m_i [kg/m];
    submerged_weight w_s = (m_s + m_i - rho_w A_o) g [N/m];
    wall_area EA/E [m^2], second_moment EI/E [m^4]; structural_diameter D_s, the outer
    diameter of the structural wall for the stresses [m] (riser.structural_outer_diameter, or
    D_o when that is negative); yield_stress of the wall [Pa].
    """

    length: float
    outer_diameter: float
    inner_diameter: float
    structural_diameter: float
    yield_stress: float
    outer_area: float
    inner_area: float
    structural_mass: float
    contents_mass: float
    added_mass: float
    transverse_mass: float
    axial_mass: float
    submerged_weight: float
    bending_stiffness: float
    axial_stiffness: float
    wall_area: float
    second_moment: float
    contents_density: float
    water_density: float
    gravity: float
    top_tension: float
    internal_pressure_top: float
    external_pressure_top: float

    @classmethod
    def from_config(cls, cfg: Config) -> "LineProperties":
        r, f = cfg.riser, cfg.fluid
        a_o = math.pi * r.outer_diameter**2 / 4.0
        a_i = math.pi * r.inner_diameter**2 / 4.0
        m_i = f.contents_density * a_i
        m_s = r.mass_per_length - m_i if r.mass_includes_contents else r.mass_per_length
        if m_s <= 0.0:
            raise ValueError(f"riser.mass_per_length: {r.mass_per_length} kg/m including "
                             f"contents is not more than the contents' {m_i:.4g} kg/m")
        m_a = cfg.hydro.added_mass_coefficient * f.water_density * a_o
        return cls(
            length=r.length, outer_diameter=r.outer_diameter, inner_diameter=r.inner_diameter,
            structural_diameter=(r.outer_diameter if r.structural_outer_diameter < 0
                                 else r.structural_outer_diameter),
            yield_stress=r.yield_stress,
            outer_area=a_o, inner_area=a_i, structural_mass=m_s, contents_mass=m_i,
            added_mass=m_a, transverse_mass=m_s + m_i + m_a, axial_mass=m_s + m_i,
            submerged_weight=(m_s + m_i - f.water_density * a_o) * f.gravity,
            bending_stiffness=r.bending_stiffness, axial_stiffness=r.axial_stiffness,
            wall_area=r.axial_stiffness / r.youngs_modulus,
            second_moment=r.bending_stiffness / r.youngs_modulus,
            contents_density=f.contents_density, water_density=f.water_density,
            gravity=f.gravity, top_tension=r.top_tension,
            internal_pressure_top=r.internal_pressure_top,
            external_pressure_top=r.external_pressure_top)

    def flow_speed(self, flow_rate: float) -> float:
        """Internal flow speed U = Q / A_i [m/s] for a volumetric rate Q [m^3/s]."""
        return flow_rate / self.inner_area

    def effective_top_tension(self, top_tension: float) -> float:
        """T_e,top = T_top - p_i,top A_i + p_o,top A_o [N] for a wall top tension [N]."""
        return (top_tension - self.internal_pressure_top * self.inner_area
                + self.external_pressure_top * self.outer_area)


def effective_tension(props: LineProperties, z: np.ndarray, top_tension: float,
                      flow_accel: float = 0.0) -> np.ndarray:
    """T_e(z) [N] at elevations z [m] for wall top tension [N] and dU/dt [m/s^2]."""
    depth = props.length - np.asarray(z, float)
    return (props.effective_top_tension(top_tension) - props.submerged_weight * depth
            - props.contents_mass * flow_accel * depth)


def wall_tension(props: LineProperties, z: np.ndarray, t_eff: np.ndarray,
                 flow_accel: float = 0.0) -> np.ndarray:
    """T_w = T_e + p_i A_i - p_o A_o [N] from the effective tension t_eff [N] at z [m]."""
    depth = props.length - np.asarray(z, float)
    p_i = props.internal_pressure_top + props.contents_density * (props.gravity + flow_accel) * depth
    p_o = props.external_pressure_top + props.water_density * props.gravity * depth
    return t_eff + p_i * props.inner_area - p_o * props.outer_area


def check_positive(t_eff: np.ndarray, z: np.ndarray) -> None:
    """Raise :class:`TensionError` naming the elevation where T_e [N] is not positive."""
    bad = np.flatnonzero(~(t_eff > 0.0))
    if bad.size:
        i = bad[0]
        raise TensionError(f"effective tension {t_eff[i]:.6g} N at z = {z[i]:.4g} m is not "
                           "positive: the riser would buckle (raise riser.top_tension)")
