"""The ``viv.*`` configuration keys, each declared once: the VIV model, the synchronisation
model's coefficient set (or its custom coefficients), the wake oscillator's, the mode monitor's."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

from ..config_fields import ConfigError, Section, check, declare
from ..loads.hydrodynamics import MAX_CURRENT_SPEED
from .coefficients import COEFFICIENT_SETS, DRAG_AMPLIFICATIONS, SETS, SynchronisationCoefficients

#: Largest current speed of the configuration [m/s], as text for the declarations.
_U = f"{MAX_CURRENT_SPEED:g}"

#: The VIV models (viv.model).
VIV_MODELS = ("synchronisation", "facchinetti")


@dataclass(frozen=True)
class VivConfig(Section):
    """Vortex-induced vibration (docs/physics.md, "VIV"): Thorsen's synchronisation model with
    a named coefficient set (riser_ros.model.viv.coefficients), or the Facchinetti wake
    oscillator."""

    SECTION = "viv"
    enabled: bool = declare(False, "-", "vortex-induced vibration (viv.model)")
    model: str = declare("synchronisation", "-", "VIV model: synchronisation (Thorsen's "
                         "synchronisation model, cross-flow and in-line) or facchinetti (the "
                         "wake oscillator, cross-flow only)")
    coefficients: str = declare("ulveseter2019", "-", "coefficient set of the synchronisation "
                                "model: "
                                "generic, ulveseter2019, andersen2024, thorsen2016 or custom "
                                "(the viv.excitation_coefficient .. viv.harmonic_coefficient "
                                "keys)")
    excitation_coefficient: float = declare(0.8, "-", "custom: cross-flow excitation "
                                            "coefficient C_v (when viv.cv_table is empty)",
                                            "[0, 10]")
    cv_table: tuple[float, ...] = declare((), "-, -", "custom: C_v against the cross-flow "
                                          "amplitude, flat (A/D, C_v) pairs with A/D "
                                          "increasing; replaces viv.excitation_coefficient "
                                          "when not empty")
    centre_frequency: float = declare(0.18, "-", "custom: centre f_0 of the band of "
                                      "non-dimensional shedding frequencies f D / U_n",
                                      "(0, 1]")
    half_band: float = declare(0.08, "-", "custom: half-width df of that band (below f_0)",
                               "[0, 1)")
    inline_excitation: float = declare(0.85, "-", "custom: in-line excitation coefficient "
                                       "C_vx (0: no in-line force)", "[0, 10]")
    inline_alpha: float = declare(0.15, "-", "custom: in-line phase coupling alpha", "[0, 1)")
    harmonic_coefficient: float = declare(0.0, "-", "custom: higher-harmonic coefficient "
                                          "C_hh (a cross-flow force at the phase phi + phi_x)",
                                          "[0, 10]")
    drag_amplification: str = declare("none", "-", "drag amplification by VIV: none, "
                                      "chaplin (Chaplin et al. 2005a Eq. 4 on the in-line "
                                      "drag, 1 + 2.3 s + 1.7 s^2, s the RMS cross-flow A/D) "
                                      "or vandiver (1 + 1.043 (2 s)^0.65 on the whole drag)")
    rms_window: float = declare(2.0, "s", "time constant of the running RMS values (the "
                                "phases' normalisation, the amplitude A/D)", "(0, 1e6]")
    threshold_speed: float = declare(0.05, "m/s", "VIV off where the current speed is below "
                                     "this", f"(0, {_U}]")
    seed: int = declare(0, "-", "seed of the initial phases (synchronisation) or wake "
                        "variables (facchinetti)", "[0, 4294967295]")
    strouhal_number: float = declare(0.2, "-", "facchinetti: Strouhal number St", "(0, 1]")
    lift_coefficient: float = declare(0.3, "-", "facchinetti: lift coefficient C_L0",
                                      "[0, 10]")
    eps: float = declare(0.3, "-", "facchinetti: van der Pol parameter epsilon", "(0, 10]")
    coupling: float = declare(12.0, "-", "facchinetti: acceleration coupling A", "[0, 100]")
    initial_amplitude: float = declare(0.1, "-", "facchinetti: scale of the initial wake "
                                       "variable q", "[0, 10]")
    monitor_enabled: bool = declare(True, "-", "live mode monitor: the viv_state topic "
                                    "(dominant cross-flow and in-line mode, frequency, largest "
                                    "RMS A/D), "
                                    "its /diagnostics and its recording; read from the output "
                                    "displacements, so with any VIV model or none")
    monitor_window: float = declare(10.0, "s", "rolling window of the mode monitor, in "
                                    "simulated time (memory: 16 n_nodes x window x "
                                    "node.publish_rate / 0.75 bytes)", "(0, 300]")
    monitor_rate: float = declare(1.0, "Hz", "viv_state rate, per simulated second (at most "
                                  "the output rate node.publish_rate)", "(0, 1000]")

    #: the keys a named coefficient set fixes (they must keep their defaults unless custom)
    CUSTOM_KEYS: ClassVar[tuple[str, ...]] = (
        "excitation_coefficient", "cv_table", "centre_frequency", "half_band",
        "inline_excitation", "inline_alpha", "harmonic_coefficient")

    def __post_init__(self) -> None:
        super().__post_init__()
        check(self.model in VIV_MODELS, "viv.model",
              f"must be one of {', '.join(VIV_MODELS)}, got {self.model!r}")
        check(self.coefficients in COEFFICIENT_SETS, "viv.coefficients",
              f"must be one of {', '.join(COEFFICIENT_SETS)}, got {self.coefficients!r}")
        check(self.drag_amplification in DRAG_AMPLIFICATIONS, "viv.drag_amplification",
              f"must be one of {', '.join(DRAG_AMPLIFICATIONS)}, got "
              f"{self.drag_amplification!r}")
        check(self.model == "synchronisation" or self.drag_amplification != "chaplin",
              "viv.drag_amplification", "chaplin amplifies the in-line drag of "
              "viv.model synchronisation; the facchinetti oscillator takes none or vandiver")
        check(len(self.cv_table) % 2 == 0, "viv.cv_table",
              f"must hold (A/D, C_v) pairs, got {len(self.cv_table)} values")
        if self.coefficients != "custom":
            defaults = {f.name: f.default for f in fields(self)}
            changed = [k for k in self.CUSTOM_KEYS if getattr(self, k) != defaults[k]]
            check(not changed, f"viv.{changed[0]}" if changed else "viv.coefficients",
                  f"is read only with viv.coefficients: custom (the set "
                  f"{self.coefficients!r} fixes it)")
        try:
            self.synchronisation_coefficients()
        except ValueError as exc:
            raise ConfigError(f"viv.coefficients: {exc}") from None

    def synchronisation_coefficients(self) -> SynchronisationCoefficients:
        """The coefficient set in use: the named one, or the custom keys."""
        if self.coefficients != "custom":
            return SETS[self.coefficients]
        pairs = tuple(zip(self.cv_table[0::2], self.cv_table[1::2]))
        return SynchronisationCoefficients(
            self.excitation_coefficient, self.centre_frequency, self.half_band,
            self.inline_excitation, self.inline_alpha, self.harmonic_coefficient, pairs,
            source="custom (viv.* keys)")
