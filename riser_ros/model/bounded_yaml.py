"""YAML read with bounds: every parameter, scenario and sweep file, and ``--set`` values.

A file the tools read is refused with a one-line :class:`ConfigError` (never a traceback, a
hang or unbounded memory) when it

- is larger than :data:`MAX_BYTES` (``riser sim /dev/zero``): at most that much is read;
- is not UTF-8 text, or not YAML (the parser's message, on one line);
- nests deeper than :data:`MAX_DEPTH` mappings and lists (the composer recurses per level;
  the events are checked first, by the parser's own loop, which does not);
- uses aliases (``*name``): none of the package's files need them, and a few lines of them
  expand to billions of nodes for the code that walks the result (an alias bomb).

Scalars are resolved as YAML 1.2 (and ROS 2's parser) does for numbers: a plain ``1e3`` is a
float, not the string PyYAML's YAML 1.1 rules make of it; a quoted ``'100'`` stays a string
(and is refused where a number is expected). No ROS here.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from .config_fields import ConfigError

__all__ = ["MAX_BYTES", "MAX_DEPTH", "read_text", "load_text", "load_file"]

#: Largest file read [bytes] (a 500-point current profile is about 30 kB).
MAX_BYTES = 1 << 20
#: Deepest nesting of mappings and lists [-] (a parameter file has 5 levels, a sweep file 6).
MAX_DEPTH = 32

_BASE = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_FLOAT = re.compile(r"^[-+]?(?:\d[\d_]*(?:\.\d*)?|\.\d+)[eE][-+]?\d+$")


class _Loader(_BASE):  # type: ignore[misc, valid-type]
    """The safe loader, with YAML 1.2 exponent floats (``1e3``, ``-2E-5``)."""


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def read_text(path: str | Path, what: str = "file") -> str:
    """The text of ``path`` (at most :data:`MAX_BYTES`); ConfigError if it is larger, cannot
    be read or is not UTF-8."""
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the {what}: {exc.strerror or exc}") from None
    if len(data) > MAX_BYTES:
        raise ConfigError(f"{path}: the {what} is larger than {MAX_BYTES // 1024} KiB; "
                          "refused")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: the {what} is not UTF-8 text ({exc.reason} at byte "
                          f"{exc.start})") from None


def _check_events(text: str, source: str) -> None:
    depth = 0
    for event in yaml.parse(text, Loader=_Loader):
        if isinstance(event, yaml.AliasEvent):
            raise ConfigError(f"{source}: YAML aliases (*{event.anchor}) are not accepted "
                              f"(line {event.start_mark.line + 1})")
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise ConfigError(f"{source}: nested deeper than {MAX_DEPTH} levels (line "
                                  f"{event.start_mark.line + 1}); refused")
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1


def load_text(text: str, source: str = "<yaml>") -> Any:
    """The value of YAML ``text`` (see the module doc); ConfigError naming ``source``."""
    if len(text) > MAX_BYTES:
        raise ConfigError(f"{source}: larger than {MAX_BYTES // 1024} KiB; refused")
    try:
        _check_events(text, source)
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a safe loader
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML: {_one_line(exc)}") from None
    except RecursionError:   # pragma: no cover - the depth check comes first
        raise ConfigError(f"{source}: nested too deeply; refused") from None


def load_file(path: str | Path, what: str = "file") -> Any:
    """:func:`load_text` of :func:`read_text` (``what`` names the file's role)."""
    return load_text(read_text(path, what), str(path))
