"""Declarations of configuration fields: unit, meaning, admitted interval, run-time flag.

Every field of the configuration dataclasses is declared once, with :func:`declare`, and carries
its :class:`FieldSpec` in the dataclass field's metadata. From that one declaration come the
core's validation (:class:`Section` checks every field of a section on construction), the node's
ROS parameter descriptors (:mod:`riser_ros.ros.parameters`) and the key table of
docs/configuration.md (:func:`key_table`). Intervals are written as in mathematics: ``"(0, 1]"``
excludes 0 and includes 1.
"""

from __future__ import annotations

import re
from dataclasses import Field, dataclass, field, fields
from typing import Any, ClassVar, Iterable

from .solver.inputs import finite_number

#: Key of the :class:`FieldSpec` in a dataclass field's metadata.
SPEC = "riser_ros.spec"

_INTERVAL = re.compile(r"^\s*([\[(])\s*([^,\s]+)\s*,\s*([^\])\s]+)\s*([\])])\s*$")


class ConfigError(ValueError):
    """A configuration value that is unknown, of the wrong type or out of range."""


def check(cond: bool, key: str, msg: str) -> None:
    """:class:`ConfigError` ``"key: msg"`` unless ``cond``: a section's own check of a key."""
    if not cond:
        raise ConfigError(f"{key}: {msg}")


def _number(v: float) -> str:
    short = f"{v:.6g}"
    return short if float(short) == v else f"{v:.15g}"


@dataclass(frozen=True)
class Interval:
    """The values ``low .. high`` [unit of the field]; an open end excludes its bound."""

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False

    @classmethod
    def parse(cls, text: str) -> "Interval":
        """``"[0, 1)"``-style text (numbers as Python reads them) as an Interval."""
        m = _INTERVAL.match(text)
        if not m:
            raise ValueError(f"interval {text!r}: expected e.g. '(0, 1]'")
        low, high = float(m.group(2)), float(m.group(3))
        if not low < high:
            raise ValueError(f"interval {text!r}: low end not below the high end")
        return cls(low, high, m.group(1) == "(", m.group(4) == ")")

    def __contains__(self, value: float) -> bool:
        lo_ok = value > self.low if self.low_open else value >= self.low
        hi_ok = value < self.high if self.high_open else value <= self.high
        return bool(lo_ok and hi_ok)   # False for NaN

    def __str__(self) -> str:
        return (f"{'(' if self.low_open else '['}{_number(self.low)}, "
                f"{_number(self.high)}{')' if self.high_open else ']'}")


@dataclass(frozen=True)
class FieldSpec:
    """One configuration field: ``unit`` (``-`` for none), ``meaning``, the admitted
    ``interval`` of a number (None for other types) and whether it may change at ``runtime``
    (without a restart of the node)."""

    unit: str
    meaning: str
    interval: Interval | None = None
    runtime: bool = False


def declare(default: Any, unit: str, meaning: str, interval: str | None = None,
            runtime: bool = False) -> Any:
    """A dataclass field with ``default`` whose metadata holds its :class:`FieldSpec`."""
    spec = FieldSpec(unit, meaning, Interval.parse(interval) if interval else None, runtime)
    return field(default=default, metadata={SPEC: spec})


def spec_of(f: Field) -> FieldSpec:
    """The :class:`FieldSpec` of a declared dataclass field."""
    return f.metadata[SPEC]


def kind_of(default: Any) -> str:
    """The value type of a field by its default: bool, integer, number, numbers or text."""
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "integer"
    if isinstance(default, float):
        return "number"
    if isinstance(default, (tuple, list)):
        return "numbers"
    return "text"


def check_value(key: str, value: Any, default: Any, spec: FieldSpec) -> None:
    """:class:`ConfigError` naming ``key`` (and the interval) unless ``value`` is of the
    field's type and inside its interval."""
    kind = kind_of(default)
    if kind == "bool":
        ok = isinstance(value, bool)
    elif kind == "integer":
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif kind == "number":
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif kind == "numbers":
        ok = isinstance(value, tuple)
        for v in value if ok else ():
            finite_number(v, key, error=ConfigError)
    else:
        ok = isinstance(value, str)
    if not ok:
        raise ConfigError(f"{key}: must be {'a' if kind != 'integer' else 'an'} {kind}, "
                          f"got {value!r}")
    if spec.interval is not None and value not in spec.interval:
        raise ConfigError(f"{key}: must be in {spec.interval} [{spec.unit}], got {value!r}")


class Section:
    """Base of a frozen configuration dataclass: on construction, every declared field is
    checked against its declaration (a field of numbers is held as a tuple of floats, a list
    given for it too); subclasses add their cross-field checks after ``super().__post_init__()``.
    ``SECTION`` is the prefix of the dotted names."""

    SECTION: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            numbers = kind_of(f.default) == "numbers"
            if numbers:
                object.__setattr__(self, f.name, tuple(getattr(self, f.name)))
            check_value(f"{self.SECTION}.{f.name}", getattr(self, f.name), f.default,
                        spec_of(f))
            if numbers:
                object.__setattr__(self, f.name, tuple(float(v) for v in getattr(self, f.name)))

    @classmethod
    def declarations(cls) -> list[tuple[str, Any, FieldSpec]]:
        """(dotted name, default, spec) of every field, in declaration order."""
        return [(f"{cls.SECTION}.{f.name}", f.default, spec_of(f))
                for f in fields(cls)]  # type: ignore[arg-type]


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return _number(value)
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_cell(v) for v in value) + "]"
    return str(value) if value != "" else '""'


def key_table(rows: Iterable[tuple[str, Any, FieldSpec]]) -> str:
    """The markdown table of the keys ``rows`` (dotted name, default, spec): key, unit,
    admitted values, default, whether it may change at run time, meaning."""
    lines = ["| key | unit | admitted | default | run time | meaning |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name, default, spec in rows:
        admitted = str(spec.interval) if spec.interval else kind_of(default)
        lines.append(f"| `{name}` | {spec.unit} | {admitted} | {_cell(default)} | "
                     f"{'yes' if spec.runtime else 'no'} | {spec.meaning} |")
    return "\n".join(lines) + "\n"


__all__ = ["ConfigError", "Interval", "FieldSpec", "Section", "declare", "spec_of", "kind_of",
           "check_value", "key_table", "SPEC"]
