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

Each field is declared once, in the section of its concept (:func:`~.config_fields.declare`:
default, unit, meaning, admitted interval, whether it may change at run time):
``riser.*`` and ``fluid.*`` in structure/settings.py; ``hydro.*``, ``current.*``, ``flow.*``
and ``top.*`` in loads/settings.py; ``viv.*`` in viv/settings.py; ``solver.*`` in
solver/settings.py; ``fatigue.*`` in fatigue/settings.py; ``node.*``, ``recording.*``,
``analysis.*``, ``control.*`` and ``live.*`` in runs/settings.py. :class:`Config` holds the
sections and the checks that span two of them. Unknown keys, values of the wrong type and
values outside the interval raise :class:`ConfigError` naming the key and the interval.
:func:`declarations` lists them for the ROS descriptors and docs/configuration.md's table.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from .bounded_yaml import load_text, read_text
from .config_fields import ConfigError, FieldSpec, check
from .fatigue.settings import FatigueConfig
from .loads.settings import CurrentConfig, FlowConfig, HydroConfig, TopConfig
from .runs.settings import AnalysisConfig, ControlConfig, LiveConfig, NodeConfig, RecordingConfig
from .solver.settings import SolverConfig
from .structure.settings import FluidConfig, RiserConfig
from .viv.settings import VivConfig

NODE_NAME = "riser_node"

#: The parameter-file section ROS 2 applies to every node, before the node's own section.
WILDCARD = "/**"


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
        check(offset <= limit, "top.offset_x",
              f"|(top.offset_x, top.offset_y)| = {offset:.6g} m beyond top.max_offset "
              f"({limit:.6g} m)")
        check(t.motion_amplitude <= limit, "top.motion_amplitude",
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
        check(isinstance(value, bool), key, f"must be true or false, got {value!r}")
        return value
    if isinstance(default, int):
        check(isinstance(value, int) and not isinstance(value, bool), key,
              f"must be an integer, got {value!r}")
        return value
    if isinstance(default, float):
        check(isinstance(value, (int, float)) and not isinstance(value, bool), key,
              f"must be a number, got {value!r}")
        return float(value)
    if isinstance(default, tuple):
        if isinstance(value, str):
            value = load_text(value, key) if value.strip() else []
        check(isinstance(value, (list, tuple)), key, f"must be a list, got {value!r}")
        flat: list[float] = []
        for v in value:
            if isinstance(v, (list, tuple)):
                flat.extend(v)
            else:
                flat.append(v)
        for v in flat:
            check(isinstance(v, (int, float)) and not isinstance(v, bool), key,
                  f"must hold numbers, got {v!r}")
        return tuple(float(v) for v in flat)
    check(isinstance(value, str), key, f"must be a string, got {value!r}")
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
