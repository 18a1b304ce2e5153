"""Configuration: one ROS 2 parameter file, read into frozen, self-validating dataclasses.

The YAML files in ``config/`` are ROS 2 parameter files::

    riser_node:
      ros__parameters:
        riser:
          length: 13.12
        ...

The node reads them with ``--ros-args --params-file``; :func:`load_config` reads the same file
here: the ``riser_node`` section over the ``/**`` wildcard section, as ROS 2 applies them
(other nodes' sections are ignored). Dotted names (``riser.length``) address the nested keys;
:func:`apply_overrides` takes ``key=value`` strings with the same names.

Each field is declared once below (:func:`~riser_ros.model.config_fields.declare`: default,
unit, meaning, admitted interval, whether it may change at run time); unknown keys, values of
the wrong type and values outside the interval raise :class:`ConfigError` naming the key and
the interval. :func:`declarations` lists them for the ROS descriptors and the README table.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar, Iterable, Mapping

import yaml

from .bounded_yaml import load_text, read_text
from .config_fields import ConfigError, FieldSpec, Section, declare
from .fatigue.sn_curves import ENVIRONMENTS, dnv_classes
from .loads.current_field import INTERPOLATIONS
from .loads.hydrodynamics import MAX_CURRENT_SPEED
from .viv.coefficients import (COEFFICIENT_SETS, DRAG_AMPLIFICATIONS, SETS,
                               SynchronisationCoefficients)

NODE_NAME = "riser_node"

#: The parameter-file section ROS 2 applies to every node, before the node's own section.
WILDCARD = "/**"

#: Largest current speed of the configuration [m/s], as text for the declarations.
_U = f"{MAX_CURRENT_SPEED:g}"

#: The VIV models (viv.model).
VIV_MODELS = ("synchronisation", "facchinetti")

#: Gauge pressures [Pa]: from vacuum (absolute 0) to 1 GPa.
_GAUGE = "[-101325, 1e9]"


def _check(cond: bool, key: str, msg: str) -> None:
    if not cond:
        raise ConfigError(f"{key}: {msg}")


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
        _check(self.top_tension + self.tension_amplitude <= self.top_tension_limit(),
               "riser.top_tension", f"{self.top_tension:.6g} N (+ {self.tension_amplitude:.6g}"
               f" N variation) beyond the limit {self.top_tension_limit():.6g} N "
               "(riser.max_top_tension, or the yield load riser.yield_stress x EA/E)")
        _check(self.inner_diameter < self.outer_diameter, "riser.inner_diameter",
               f"must be smaller than riser.outer_diameter ({self.outer_diameter})")
        _check(self.structural_outer_diameter < 0
               or self.structural_outer_diameter > self.inner_diameter,
               "riser.structural_outer_diameter",
               f"must be negative (riser.outer_diameter) or above riser.inner_diameter "
               f"({self.inner_diameter})")
        _check(self.tension_amplitude < self.top_tension, "riser.tension_amplitude",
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
        object.__setattr__(self, "profile", tuple(self.profile))
        super().__post_init__()
        object.__setattr__(self, "profile", tuple(float(v) for v in self.profile))
        _check(len(self.profile) % 3 == 0, "current.profile",
               f"must hold (z, c_x, c_y) triples, got {len(self.profile)} values")
        _check(len(self.profile) <= 3 * self.max_profile_points, "current.profile",
               f"{len(self.profile) // 3} points beyond current.max_profile_points = "
               f"{self.max_profile_points}")
        _check(self.profile_interpolation in INTERPOLATIONS, "current.profile_interpolation",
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
                               "(0 = a step)", "[0, 1e6]", runtime=True)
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
        object.__setattr__(self, "cv_table", tuple(self.cv_table))
        super().__post_init__()
        object.__setattr__(self, "cv_table", tuple(float(v) for v in self.cv_table))
        _check(self.model in VIV_MODELS, "viv.model",
               f"must be one of {', '.join(VIV_MODELS)}, got {self.model!r}")
        _check(self.coefficients in COEFFICIENT_SETS, "viv.coefficients",
               f"must be one of {', '.join(COEFFICIENT_SETS)}, got {self.coefficients!r}")
        _check(self.drag_amplification in DRAG_AMPLIFICATIONS, "viv.drag_amplification",
               f"must be one of {', '.join(DRAG_AMPLIFICATIONS)}, got "
               f"{self.drag_amplification!r}")
        _check(self.model == "synchronisation" or self.drag_amplification != "chaplin",
               "viv.drag_amplification", "chaplin amplifies the in-line drag of "
               "viv.model synchronisation; the facchinetti oscillator takes none or vandiver")
        _check(len(self.cv_table) % 2 == 0, "viv.cv_table",
               f"must hold (A/D, C_v) pairs, got {len(self.cv_table)} values")
        if self.coefficients != "custom":
            defaults = {f.name: f.default for f in fields(self)}
            changed = [k for k in self.CUSTOM_KEYS if getattr(self, k) != defaults[k]]
            _check(not changed, f"viv.{changed[0]}" if changed else "viv.coefficients",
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
        _check(self.kernel in ("compiled", "numpy"), "solver.kernel",
               f"must be one of compiled, numpy, got {self.kernel!r}")


@dataclass(frozen=True)
class NodeConfig(Section):
    """The ROS node's pacing and outputs."""

    SECTION = "node"
    publish_rate: float = declare(50.0, "Hz", "output publish rate (timer rate)", "(0.5, 1000]",
                                  runtime=True)
    realtime_factor: float = declare(1.0, "-", "simulated / clock time: 1 wall clock, k: "
                                     "k times faster, 0: as fast as possible", "[0, 1000]",
                                     runtime=True)
    max_catchup_steps: int = declare(2000, "-", "most solver steps per timer tick; beyond: "
                                     "overrun", "[1, 1000000]", runtime=True)
    diagnostics_rate: float = declare(1.0, "Hz", "/diagnostics publish rate", "(0.05, 100]",
                                      runtime=True)
    publish_clock: bool = declare(True, "-", "publish /clock with the simulated time (not "
                                  "with use_sim_time)", runtime=True)
    executor: str = declare("events", "-", "rclpy executor that spins riser_node: events "
                            "(rclpy.experimental.EventsExecutor, Jazzy's C++ event queue: "
                            "about half the CPU of the other at 50 Hz) or single_threaded "
                            "(rclpy.executors.SingleThreadedExecutor, which rebuilds its wait "
                            "set of every timer, subscription, service and QoS event at each "
                            "wait)")

    def __post_init__(self) -> None:
        super().__post_init__()
        _check(self.executor in ("events", "single_threaded"), "node.executor",
               f"must be one of events, single_threaded, got {self.executor!r}")


#: The MCAP chunk compressions a recording may use (recording.compression).
COMPRESSIONS = ("none", "lz4", "zstd")


@dataclass(frozen=True)
class RecordingConfig(Section):
    """MCAP recording."""

    SECTION = "recording"
    enabled: bool = declare(True, "-", "record every run to MCAP")
    directory: str = declare("runs", "-", "directory in which each run's recording "
                                    "folder is made")
    chunk_size: int = declare(262144, "bytes", "MCAP chunk size", "[1024, 268435456]")
    max_file_size: int = declare(0, "bytes", "split the recording into a new file once the "
                                 "current one holds this much (0: no limit)", "[0, 1e15]")
    max_duration: float = declare(0.0, "s", "split the recording into a new file once the "
                                  "current one spans this long in log time (0: no limit)",
                                  "[0, 1e9]")
    writer: str = declare("auto", "-", "who encodes and writes: process (a child process, "
                          "off the run's core; it finishes the file even if the run is "
                          "killed), thread (a writer thread in the run's process) or auto "
                          "(process for riser_node, thread for riser sim, whose solver runs "
                          "faster than a child can write)")
    compression: str = declare("zstd", "-", "MCAP chunk compression: none, lz4 or zstd")

    def __post_init__(self) -> None:
        super().__post_init__()
        _check(self.writer in ("auto", "process", "thread"), "recording.writer",
               f"must be one of auto, process, thread, got {self.writer!r}")
        _check(self.compression in COMPRESSIONS, "recording.compression",
               f"must be one of {', '.join(COMPRESSIONS)}, got {self.compression!r}")


@dataclass(frozen=True)
class AnalysisConfig(Section):
    """Statistics of a run."""

    SECTION = "analysis"
    transient: float = declare(5.0, "s", "start-up skipped by the statistics (RMS, spectra, "
                               "modes)", "[0, 1e6]")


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
        object.__setattr__(self, "sn_user", tuple(self.sn_user))
        super().__post_init__()
        object.__setattr__(self, "sn_user", tuple(float(v) for v in self.sn_user))
        _check(self.environment in ENVIRONMENTS, "fatigue.environment",
               f"must be one of {', '.join(ENVIRONMENTS)}, got {self.environment!r}")
        _check(self.sn_curve.upper() in dnv_classes(), "fatigue.sn_curve",
               f"must be one of {', '.join(dnv_classes())}, got {self.sn_curve!r}")
        _check(len(self.sn_user) in (0, 5), "fatigue.sn_user",
               f"must be empty or [log_a1, m1, log_a2, m2, n_switch], got {self.sn_user}")


@dataclass(frozen=True)
class ControlConfig(Section):
    """Who may control the running node (docs/security.md): with both false, a node on a
    shared domain can still be fed inputs, but not reset, paused, made to record or
    reconfigured. Read by the node only."""

    SECTION = "control"
    services: bool = declare(True, "-", "offer the ~/reset, ~/pause and ~/record services "
                             "(false: not created)")
    parameters_writable: bool = declare(True, "-", "accept parameter sets at run time "
                                        "(false: every set is refused with a reason)")


@dataclass(frozen=True)
class LiveConfig(Section):
    """The live view: the run's topics served over the Foxglove WebSocket protocol
    (riser_ros.live; plain data here: the core imports no server)."""

    SECTION = "live"
    enabled: bool = declare(False, "-", "riser_node serves its recorded topics (the same "
                            "schemas and CDR bytes) to Foxglove over WebSocket on live.host:"
                            "live.port (riser sim --live and riser replay --live serve "
                            "without it)")
    host: str = declare("127.0.0.1", "-", "address the live server binds: 127.0.0.1 exposes "
                        "nothing beyond this machine; 0.0.0.0 every interface")
    port: int = declare(8765, "-", "TCP port of the live server (0: a free port, printed)",
                        "[0, 65535]")

    def __post_init__(self) -> None:
        super().__post_init__()
        _check(bool(self.host.strip()), "live.host", "must not be empty")


@dataclass(frozen=True)
class Config:
    """The whole configuration; sections as in the YAML."""

    riser: RiserConfig = field(default_factory=RiserConfig)
    fluid: FluidConfig = field(default_factory=FluidConfig)
    hydro: HydroConfig = field(default_factory=HydroConfig)
    current: CurrentConfig = field(default_factory=CurrentConfig)
    flow: FlowConfig = field(default_factory=FlowConfig)
    top: TopConfig = field(default_factory=TopConfig)
    viv: VivConfig = field(default_factory=VivConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    node: NodeConfig = field(default_factory=NodeConfig)
    recording: RecordingConfig = field(default_factory=RecordingConfig)
    analysis: AnalysisConfig = field(default_factory=AnalysisConfig)
    fatigue: FatigueConfig = field(default_factory=FatigueConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    live: LiveConfig = field(default_factory=LiveConfig)

    def __post_init__(self) -> None:
        t, limit = self.top, self.top.limit(self.riser.length)
        offset = (t.offset_x**2 + t.offset_y**2) ** 0.5
        _check(offset <= limit, "top.offset_x",
               f"|(top.offset_x, top.offset_y)| = {offset:.6g} m beyond top.max_offset "
               f"({limit:.6g} m)")
        _check(t.motion_amplitude <= limit, "top.motion_amplitude",
               f"{t.motion_amplitude:.6g} m beyond top.max_offset ({limit:.6g} m)")
        v = self.viv
        if v.enabled and v.model == "synchronisation":
            cd = v.synchronisation_coefficients().drag_coefficient
            if cd is not None and cd != self.hydro.drag_coefficient:
                raise ConfigError(
                    f"hydro.drag_coefficient: {self.hydro.drag_coefficient:g}, but "
                    f"viv.coefficients {v.coefficients} was fitted with C_D {cd:g}: set "
                    f"hydro.drag_coefficient: {cd:g}, or viv.coefficients: custom")

    def replace(self, **dotted: Any) -> "Config":
        """A copy with ``replace(**{"riser.length": 10.0})``-style dotted overrides [SI]."""
        return from_dict(_merge(to_dict(self), {k: v for k, v in dotted.items()}))

    def flat(self) -> dict[str, Any]:
        """All parameters as ``{"section.key": value}``."""
        return {f"{s}.{k}": v for s, sec in to_dict(self).items() for k, v in sec.items()}


def declarations() -> list[tuple[str, Any, FieldSpec]]:
    """(dotted name, default, declaration) of every configuration key, in the Config's order."""
    sections: list[Any] = [f.default_factory for f in fields(Config)]
    return [row for section in sections for row in section.declarations()]


_SECTIONS = {f.name: f.type for f in fields(Config)}


def _section_class(name: str) -> type:
    return {f.name: f.default_factory for f in fields(Config)}[name]  # type: ignore[return-value]


def _coerce(cls: type, key: str, name: str, value: Any) -> Any:
    """Convert a YAML/CLI value to the type of the field's default, or raise ConfigError."""
    default = {f.name: f.default for f in fields(cls)}[name]
    # no text for a number or a truth value: a quoted '100' in a file is a string, as it is
    # to ROS (its parameter would be a string, refused by the node's declared type)
    if isinstance(default, bool):
        _check(isinstance(value, bool), key, f"must be true or false, got {value!r}")
        return value
    if isinstance(default, int):
        _check(isinstance(value, int) and not isinstance(value, bool), key,
               f"must be an integer, got {value!r}")
        return value
    if isinstance(default, float):
        _check(isinstance(value, (int, float)) and not isinstance(value, bool), key,
               f"must be a number, got {value!r}")
        return float(value)
    if isinstance(default, tuple):
        if isinstance(value, str):
            value = load_text(value, key) if value.strip() else []
        _check(isinstance(value, (list, tuple)), key, f"must be a list, got {value!r}")
        flat: list[float] = []
        for v in value:
            if isinstance(v, (list, tuple)):
                flat.extend(v)
            else:
                flat.append(v)
        for v in flat:
            _check(isinstance(v, (int, float)) and not isinstance(v, bool), key,
                   f"must hold numbers, got {v!r}")
        return tuple(float(v) for v in flat)
    _check(isinstance(value, str), key, f"must be a string, got {value!r}")
    return value


def unknown_key(dotted: str, known: Iterable[str]) -> ConfigError:
    """The error for an unknown dotted key [-], naming the nearest known key when one is close."""
    near = difflib.get_close_matches(dotted, sorted(known), n=1, cutoff=0.6)
    hint = f" (did you mean {near[0]}?)" if near else ""
    return ConfigError(f"{dotted}: unknown configuration key{hint}")


def known_keys() -> list[str]:
    """Every dotted configuration key, in declaration order."""
    return [f"{s}.{f.name}" for s in _SECTIONS for f in fields(_section_class(s))]


def from_dict(data: Mapping[str, Any]) -> Config:
    """Build a :class:`Config` from nested ``{section: {key: value}}``; unknown keys raise."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"configuration must be a mapping, got {type(data).__name__}")
    sections: dict[str, Any] = {}
    for sname, values in data.items():
        if sname not in _SECTIONS:
            raise ConfigError(f"{sname}: unknown configuration section "
                              f"(known: {', '.join(_SECTIONS)})")
        cls = _section_class(sname)
        if values is None:
            values = {}
        if not isinstance(values, Mapping):
            raise ConfigError(f"{sname}: must be a mapping of keys, got {values!r}")
        known = {f.name for f in fields(cls)}
        kwargs = {}
        for key, value in values.items():
            dotted = f"{sname}.{key}"
            if key not in known:
                err = unknown_key(dotted, known_keys())
                raise ConfigError(f"{err} (known in {sname}: {', '.join(sorted(known))})")
            kwargs[key] = _coerce(cls, dotted, key, value)
        sections[sname] = cls(**kwargs)
    return Config(**sections)


def to_dict(config: Config) -> dict[str, dict[str, Any]]:
    """Nested plain-Python form of ``config`` (tuples become lists), for YAML and JSON."""
    out: dict[str, dict[str, Any]] = {}
    for f in fields(config):
        sec = getattr(config, f.name)
        out[f.name] = {k: (list(v) if isinstance(v, tuple) else v)
                       for k, v in dataclasses.asdict(sec).items()}
    return out


def _merge(base: dict[str, dict[str, Any]], dotted: Mapping[str, Any]) -> dict[str, Any]:
    merged = {s: dict(v) for s, v in base.items()}
    for key, value in dotted.items():
        if "." not in key:
            raise ConfigError(f"{key}: expected a dotted name such as riser.length")
        sname, name = key.split(".", 1)
        if sname not in merged:
            raise ConfigError(f"{key}: unknown configuration section")
        merged[sname][name] = value
    return merged


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``"key=value"``; the value is parsed as YAML (``1e3``, ``true``, ``[0, 1, 0]``)."""
    if "=" not in text:
        raise ConfigError(f"override {text!r}: expected key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    value = load_text(raw, f"--set {key}")
    if isinstance(value, str) or value is None:
        value = raw.strip()
    return key, value


def apply_overrides(config: Config, overrides: list[str] | tuple[str, ...]) -> Config:
    """Apply ``--set key=value`` strings to ``config``; unknown keys raise ConfigError."""
    if not overrides:
        return config
    return config.replace(**dict(parse_override(o) for o in overrides))


def load_config(path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()
                ) -> Config:
    """Read a ROS 2 parameter file (``riser_node: ros__parameters: ...``) or a plain nested
    mapping; ``None`` gives the defaults. Overrides are applied after the file."""
    if path is None:
        return apply_overrides(Config(), overrides)
    return config_from_yaml(read_text(path, "parameter file"), overrides, source=str(path))


def _deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def node_parameters(data: Mapping[str, Any], source: str = "<yaml>") -> dict[str, Any]:
    """The parameters of ``riser_node`` in a parsed parameter file: the ``/**`` section, then
    the ``riser_node`` (or ``/riser_node``) section over it, key by key, as ROS 2 applies them;
    other nodes' sections and, in the wildcard section, keys that are no configuration section
    (other nodes' parameters) are ignored, as is ``use_sim_time``. A mapping without
    ``ros__parameters`` sections is taken as the nested parameters themselves."""
    nodes = {name: body for name, body in data.items()
             if isinstance(body, Mapping) and "ros__parameters" in body}
    if not nodes:
        params = dict(data)
    else:
        if len(nodes) < len(data):
            raise ConfigError(f"{source}: {sorted(map(str, set(data) - set(nodes)))} beside "
                              f"node sections (name: ros__parameters: ...)")
        chosen = [n for n in (WILDCARD, NODE_NAME, "/" + NODE_NAME) if n in nodes]
        if not chosen:
            raise ConfigError(f"{source}: no section for {NODE_NAME} or {WILDCARD} (nodes "
                              f"found: {', '.join(map(str, nodes))})")
        params = {}
        for name in chosen:
            extra = set(nodes[name]) - {"ros__parameters"}
            if extra:
                raise ConfigError(f"{name}: unknown keys {sorted(extra)} beside ros__parameters")
            section = nodes[name]["ros__parameters"] or {}
            if not isinstance(section, Mapping):
                raise ConfigError(f"{name}: ros__parameters must be a mapping")
            if name == WILDCARD:
                section = {k: v for k, v in section.items() if k in _SECTIONS}
            params = _deep_merge(params, section)
    params.pop("use_sim_time", None)
    return params


def config_from_yaml(text: str, overrides: list[str] | tuple[str, ...] = (),
                     source: str = "<yaml>") -> Config:
    """The :class:`Config` of a parameter file's text (see :func:`load_config` and
    :func:`node_parameters`)."""
    data = load_text(text, source)
    if data is None:   # an empty file is a mistake (a wrong path, a cut copy), not the defaults
        raise ConfigError(f"{source}: empty parameter file (for the defaults, write "
                          f"'{NODE_NAME}: {{ros__parameters: {{}}}}')")
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: not a YAML mapping")
    return apply_overrides(from_dict(node_parameters(data, source)), overrides)


def dump_yaml(config: Config) -> str:
    """The config as a ROS 2 parameter file (the format :func:`load_config` reads)."""
    return yaml.safe_dump({NODE_NAME: {"ros__parameters": to_dict(config)}}, sort_keys=False)
