"""The ``fatigue.*`` configuration keys, each declared once: hot spots, S-N curve, factors,
the live monitor."""

from __future__ import annotations

from dataclasses import dataclass

from ..config_fields import Section, check, declare
from .sn_curves import ENVIRONMENTS, dnv_classes


@dataclass(frozen=True)
class FatigueConfig(Section):
    """Fatigue: hot-spot stress round the structural wall, rainflow counting and Miner's sum
    on an S-N curve (riser_ros.model.fatigue.damage)."""

    SECTION = "fatigue"
    circumferential_points: int = declare(8, "-", "hot spots evenly round the circumference",
                                          "[1, 360]")
    scf: float = declare(1.0, "-", "stress concentration factor SCF", "(0, 100]")
    thickness_ref: float = declare(0.025, "m", "reference thickness t_ref of the thickness "
                                   "correction (t / t_ref)^k, t = (D_s - D_i) / 2, at least "
                                   "t_ref", "(0, 10]")
    thickness_exponent: float = declare(0.0, "-", "thickness exponent k", "[0, 1]")
    dff: float = declare(1.0, "-", "design fatigue factor DFF: life = 1 / (DFF x damage "
                         "rate)", "(0, 100]")
    sn_curve: str = declare("F1", "-", "DNV-RP-C203 (2016) S-N class (B1 .. W3)")
    environment: str = declare("seawater_cp", "-", "S-N environment: air, seawater_cp or "
                               "free_corrosion")
    sn_user: tuple[float, ...] = declare((), "-, -, -, -, -", "user S-N curve [log_a1, m1, "
                                         "log_a2, m2, n_switch] (stress in MPa); replaces "
                                         "sn_curve when not empty")
    enabled: bool = declare(True, "-", "live fatigue: the fatigue topic, its /diagnostics "
                            "and its recording (riser analyze and riser fatigue work either way)")
    publish_rate: float = declare(1.0, "Hz", "fatigue topic rate, per simulated second "
                                  "(at most the output rate node.publish_rate)", "(0, 1000]")
    stress_resolution: float = declare(1000.0, "Pa", "hot-spot stresses are rounded to this "
                                       "before counting (live and offline alike): a riser at "
                                       "rest stops costing a count; 0: no rounding",
                                       "[0, 1e7]")
    rate_window: float = declare(600.0, "s", "live damage rate: damage of the cycles closed "
                                 "over the last rate_window of simulated time, over that time",
                                 "(0, 1e7]")
    warn_life_years: float = declare(25.0, "year", "/diagnostics WARN below this predicted "
                                     "life", "[0, 1e6]")

    def __post_init__(self) -> None:
        super().__post_init__()
        check(self.environment in ENVIRONMENTS, "fatigue.environment",
              f"must be one of {', '.join(ENVIRONMENTS)}, got {self.environment!r}")
        check(self.sn_curve.upper() in dnv_classes(), "fatigue.sn_curve",
              f"must be one of {', '.join(dnv_classes())}, got {self.sn_curve!r}")
        check(len(self.sn_user) in (0, 5), "fatigue.sn_user",
              f"must be empty or [log_a1, m1, log_a2, m2, n_switch], got {self.sn_user}")
