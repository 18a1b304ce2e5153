"""The loads' configuration keys, each declared once: ``hydro.*`` (Morison coefficients),
``current.*``, ``flow.*`` (the internal flow) and ``top.*`` (the moving top pin)."""

from __future__ import annotations

from dataclasses import dataclass

from ..config_fields import Section, check, declare
from .current_field import INTERPOLATIONS
from .hydrodynamics import MAX_CURRENT_SPEED

#: Largest current speed of the configuration [m/s], as text for the declarations.
_U = f"{MAX_CURRENT_SPEED:g}"


@dataclass(frozen=True)
class HydroConfig(Section):
    """Morison coefficients."""

    SECTION = "hydro"
    drag_coefficient: float = declare(1.2, "-", "Morison drag coefficient C_D", "[0, 10]",
                                      runtime=True)
    added_mass_coefficient: float = declare(1.0, "-", "added-mass coefficient C_a", "[0, 10]",
                                            runtime=True)


@dataclass(frozen=True)
class CurrentConfig(Section):
    """The initial current: uniform over a band of elevations (z up from the bottom pin),
    still water elsewhere; or a profile, which when not empty replaces the band."""

    SECTION = "current"
    speed: float = declare(0.0, "m/s", "uniform current speed over [z_min, z_max]",
                           f"[0, {_U}]", runtime=True)
    direction: float = declare(0.0, "deg", "current direction from +x, counter-clockwise",
                               "[-360, 360]", runtime=True)
    z_min: float = declare(0.0, "m", "lower end of the current band, above the bottom pin",
                           "[-1e4, 1e4]", runtime=True)
    z_max: float = declare(-1.0, "m", "upper end of the current band (< 0: the whole length)",
                           "[-1e4, 1e4]", runtime=True)
    profile: tuple[float, ...] = declare((), "m, m/s, m/s", "flat list of (z, c_x, c_y) "
                                         "triples; replaces the band when not empty",
                                         runtime=True)
    profile_interpolation: str = declare("linear", "-", "profile between its points: linear, "
                                         "or bins (each value held over its bin, edges midway "
                                         "between points)", runtime=True)
    max_profile_points: int = declare(500, "-", "most points (rows) of a current profile "
                                      "accepted, from current.profile or the current_profile "
                                      "topic (beyond: refused, reason too_many_points)",
                                      "[2, 100000]")

    def __post_init__(self) -> None:
        super().__post_init__()
        check(len(self.profile) % 3 == 0, "current.profile",
              f"must hold (z, c_x, c_y) triples, got {len(self.profile)} values")
        check(len(self.profile) <= 3 * self.max_profile_points, "current.profile",
              f"{len(self.profile) // 3} points beyond current.max_profile_points = "
              f"{self.max_profile_points}")
        check(self.profile_interpolation in INTERPOLATIONS, "current.profile_interpolation",
              f"must be one of {', '.join(INTERPOLATIONS)}, got {self.profile_interpolation!r}")


@dataclass(frozen=True)
class FlowConfig(Section):
    """Internal flow; a ramp carries the unsteady-flow term -m_i dU/dt (L - z)."""

    SECTION = "flow"
    rate: float = declare(0.0, "m^3/s", "internal volumetric flow rate, positive up",
                          "[-100, 100]", runtime=True)
    ramp_time: float = declare(0.0, "s", "time over which a new flow rate is reached "
                               "(0 = a step)", "[0, 1e6]", runtime=True)


@dataclass(frozen=True)
class TopConfig(Section):
    """The prescribed horizontal motion of the top pin (the vessel): a mean offset, reached
    over ``ramp_time`` when it changes, plus a harmonic surge/sway (docs/physics.md §5)."""

    SECTION = "top"
    offset_x: float = declare(0.0, "m", "mean offset of the top pin in x (vessel offset)",
                              "[-1e4, 1e4]", runtime=True)
    offset_y: float = declare(0.0, "m", "mean offset of the top pin in y (vessel offset)",
                              "[-1e4, 1e4]", runtime=True)
    ramp_time: float = declare(0.0, "s", "time over which a new offset is reached, smoothly "
                               "(0 = a step: a step of more than a few tenths of a metre can "
                               "drive the model non-finite, and the node then resets once to "
                               "the static state under the new offset)", "[0, 1e6]",
                               runtime=True)
    motion_amplitude: float = declare(0.0, "m", "amplitude A of the harmonic top motion "
                                      "A sin(2 pi t / T)", "[0, 1e4]")
    motion_period: float = declare(10.0, "s", "period T of the harmonic top motion",
                                   "(0, 1e6]")
    motion_direction: float = declare(0.0, "deg", "direction of the harmonic top motion "
                                      "from +x, counter-clockwise", "[-360, 360]")
    max_offset: float = declare(-1.0, "m", "largest offset magnitude and motion amplitude "
                                "accepted (< 0: 10 % of riser.length, the small-angle "
                                "limit)", "[-1, 1e4]")

    def limit(self, length: float) -> float:
        """The largest accepted |offset| [m] for a riser of ``length`` [m]."""
        return self.max_offset if self.max_offset >= 0.0 else 0.1 * length
