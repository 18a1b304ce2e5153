"""Where a recording is: an ``.mcap`` path, a run directory (one file or a split series) or its
metadata.yaml, or an open binary stream."""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO, Union

import yaml

__all__ = ["Source", "recording_files", "resolve_recording", "open_source"]

Source = Union[str, "os.PathLike[str]", BinaryIO]


_PART = re.compile(r"^(?P<stem>.+)_(?P<index>\d+)\.mcap$")


def _listed_files(directory: Path) -> list[Path] | None:
    """The files metadata.yaml lists (relative_file_paths), or None without a usable list."""
    meta = directory / "metadata.yaml"
    if not meta.is_file():
        return None
    try:
        info = (yaml.safe_load(meta.read_text(encoding="utf-8")) or {}).get(
            "rosbag2_bagfile_information", {})
        names = info.get("relative_file_paths") or []
    except (yaml.YAMLError, UnicodeDecodeError, AttributeError) as exc:
        raise ValueError(f"{meta}: not a rosbag2 metadata file ({type(exc).__name__})") from None
    if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
        raise ValueError(f"{meta}: relative_file_paths is not a list of file names")
    if not names:
        return None
    files = [directory / n for n in names]
    missing = [f.name for f in files if not f.is_file()]
    if len(missing) == len(files):
        return None     # a stale metadata.yaml (files renamed): go by the *.mcap files
    if missing:
        raise FileNotFoundError(f"{meta} lists {', '.join(missing)}, which "
                                f"{'is' if len(missing) == 1 else 'are'} missing")
    return files


def recording_files(path: str | os.PathLike[str]) -> list[Path]:
    """The MCAP files of a recording, in recording order.

    ``path`` is a run directory or its ``metadata.yaml``: every file listed in
    relative_file_paths, or without a metadata.yaml (a run that was killed) its ``*.mcap``
    files, which must be one file or one split series ``<name>_0.mcap``, ``<name>_1.mcap``, ...
    (ordered by the number). An ``.mcap`` file is that file alone, even when it is one part of
    a split recording. FileNotFoundError / ValueError (one line) otherwise.
    """
    p = Path(path)
    if p.name == "metadata.yaml" and p.is_file():
        p = p.parent
    if p.is_dir():
        listed = _listed_files(p)
        if listed is not None:
            return listed
        found = sorted(p.glob("*.mcap"))
        if len(found) <= 1:
            if not found:
                raise ValueError(f"run directory {p} holds no .mcap file")
            return found
        parts = [_PART.match(f.name) for f in found]
        stems = {m.group("stem") for m in parts if m is not None}
        if None in parts or len(stems) != 1:
            raise ValueError(f"run directory {p} holds {len(found)} .mcap files that are not one "
                             f"split recording (<name>_0.mcap, <name>_1.mcap, ...)")
        return [f for _, f in sorted((int(m.group("index")), f)
                                     for m, f in zip(parts, found))]
    if not p.is_file():
        raise FileNotFoundError(f"recording {p} does not exist")
    return [p]


def resolve_recording(path: str | os.PathLike[str]) -> Path:
    """The (first) MCAP file of ``path``: the file itself, or for a run directory (or its
    metadata.yaml) the first of :func:`recording_files`. FileNotFoundError / ValueError
    otherwise."""
    return recording_files(path)[0]


@contextlib.contextmanager
def open_source(source: Source) -> Iterator[BinaryIO]:
    """A seekable binary stream positioned at 0; files are opened and closed here, streams are
    borrowed (rewound, not closed)."""
    if hasattr(source, "read"):
        stream = source  # type: ignore[assignment]
        if not stream.seekable():  # type: ignore[union-attr]
            raise ValueError("the recording stream must be seekable")
        stream.seek(0)  # type: ignore[union-attr]
        yield stream  # type: ignore[misc]
        return
    with open(resolve_recording(source), "rb") as f:  # type: ignore[arg-type]
        yield f
