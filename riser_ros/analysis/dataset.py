"""A recording loaded into arrays: outputs, inputs with their own times, config, elevations.

One streaming pass over the MCAP (finished files through their index in log-time order,
truncated files through :class:`riser_ros.recording.Salvage`), raw CDR payloads decoded by
:mod:`riser_ros.recording.cdr` straight into preallocated arrays, with a text progress bar on
stderr. Topics are matched on their last name component, so ``/displacements`` and ``/ns/displacements`` both
count as ``displacements``.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

import numpy as np

from ..model import Config, Riser, load_config
from ..recording import (IncompleteRecordingError, Salvage, is_complete, read_config_text,
                         read_recording, read_run_metadata, recording_files,
                         recording_summary)
from ..recording.cdr import CdrError, MultiArrayDecoder
from ..recording.inputs import INPUT_TOPICS, decode_input
from ..recording.run_format import (CONFIG_ATTACHMENT_NAME, KEY_CONFIG, KEY_NODE_ELEVATIONS,
                                    RUN_METADATA_NAME)
from .input_admission import admit_inputs
from .progress import TextProgress

__all__ = ["OUTPUT_COLUMNS", "Series", "Recovery", "Dataset",
           "load_dataset", "topic_key", "config_from_text"]

#: Output topics and their columns per node: displacements u, v, w [m]; bending moments
#: M_x, M_y [N m]; tension effective, wall [N]; live fatigue damage rate [1/year], damage [-],
#: hot-spot angle [deg].
OUTPUT_COLUMNS = {"displacements": 3, "bending_moments": 2, "tension": 2, "fatigue": 3}
_PROGRESS_EVERY = 2048
#: The most a row buffer preallocates from the message counts of a summary [bytes]: the counts
#: are read from the file, so a damaged one must not size an allocation (the buffer doubles).
_PREALLOCATE_BYTES = 1 << 26


def topic_key(topic: str) -> str:
    """The last component of a topic name: ``/ns/displacements`` -> ``displacements``."""
    return topic.rstrip("/").rsplit("/", 1)[-1]


@dataclass(frozen=True)
class Series:
    """A recorded topic as arrays: time (k,) [s] from the dataset start; values (k, ...) in the
    topic's units: an output (k, n_nodes, n_cols), a scalar input (k,), the current (k, 2)
    (c_x, c_y [m/s]), the vessel offset (k, 2) (x, y [m])."""

    time: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class Recovery:
    """How much of the file was read: complete (finished file, read through its index), or
    the salvage figures: chunks/messages recovered, bytes recovered of the total [bytes], and
    why reading stopped."""

    complete: bool
    messages_recovered: int
    chunks_recovered: int | None = None
    bytes_total: int | None = None
    bytes_recovered: int | None = None
    stop_reason: str = ""

    def as_dict(self) -> dict:
        out = {"complete": self.complete, "messages_recovered": self.messages_recovered}
        if not self.complete or self.bytes_total is not None:
            out.update(chunks_recovered=self.chunks_recovered, bytes_total=self.bytes_total,
                       bytes_recovered=self.bytes_recovered, stop_reason=self.stop_reason,
                       fraction_of_bytes=(self.bytes_recovered / self.bytes_total
                                          if self.bytes_total else None))
        return out


@dataclass
class Dataset:
    """A loaded recording. Times are [s] from ``t0_ns`` (the earliest log time in the file).

    outputs: ``displacements`` (n_s, n, 3) [m], ``bending_moments`` (n_s, n, 2) [N m],
    ``tension`` (n_s, n, 2) [N], ``fatigue`` (n_f, n, 3) [1/year, -, deg] (those present); current (k, 2) [m/s]; current_profile
    times (k,) [s] with tables (K, 3) [m, m/s, m/s]; flow_rate [m^3/s]; top_tension [N];
    vessel_offset (k, 2) [m];
    elevation (n,) [m]; counts: messages per recorded topic name.
    """

    source: str
    t0_ns: int
    config: Config
    config_source: str
    elevation: np.ndarray
    elevation_source: str
    outputs: dict[str, Series]
    inputs: dict[str, Series]
    profiles: list[tuple[float, np.ndarray]]
    counts: dict[str, int]
    recovery: Recovery
    metadata: dict[str, str]
    read_s: float
    warnings: list[str] = field(default_factory=list)
    #: recorded inputs left out because the node rejected them, per reason [-]
    inputs_rejected: dict[str, int] = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return int(self.elevation.size)

    def output(self, key: str) -> Series | None:
        """The output series ``key`` (see OUTPUT_COLUMNS) or None if not recorded."""
        return self.outputs.get(key)


class _Rows:
    """Rows (time [ns], array) appended into a preallocated, doubling buffer."""

    def __init__(self, capacity: int) -> None:
        self.capacity = max(min(int(capacity), _PREALLOCATE_BYTES // 8), 16)
        self.times = np.empty(self.capacity, dtype=np.int64)
        self.values: np.ndarray | None = None
        self.n = 0

    def append(self, t_ns: int, row: np.ndarray) -> bool:
        if self.values is None:
            self.capacity = max(min(self.capacity, _PREALLOCATE_BYTES // max(row.nbytes, 1)), 16)
            self.times = np.empty(self.capacity, dtype=np.int64)
            self.values = np.empty((self.capacity,) + row.shape, dtype=np.float64)
        elif row.shape != self.values.shape[1:]:
            return False
        if self.n == self.capacity:
            self.capacity *= 2
            self.times = np.resize(self.times, self.capacity)
            grown = np.empty((self.capacity,) + self.values.shape[1:])
            grown[:self.n] = self.values[:self.n]
            self.values = grown
        self.times[self.n] = t_ns
        self.values[self.n] = row
        self.n += 1
        return True

    def finish(self) -> tuple[np.ndarray, np.ndarray]:
        assert self.values is not None
        return self.times[:self.n], self.values[:self.n]


def config_from_text(text: str) -> Config:
    """A Config from YAML text in the format of ``riser_ros.model.dump_yaml`` (a ROS 2
    parameter file) or a plain nested mapping, read by ``riser_ros.model.load_config``."""
    fd, name = tempfile.mkstemp(suffix=".yaml", prefix="riser_recorded_")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        return load_config(name)
    finally:
        os.unlink(name)


class _Collector:
    """Routes raw messages to the arrays; counts everything."""

    def __init__(self, expected: dict[str, int], wanted: set[str] | None) -> None:
        self.expected = expected
        self.wanted = wanted
        self.rows: dict[str, _Rows] = {}
        self.decoders = {key: MultiArrayDecoder() for key in OUTPUT_COLUMNS}
        self.inputs: dict[str, list[tuple[int, object]]] = {"current": [], "flow_rate": [],
                                                            "top_tension": [],
                                                            "vessel_offset": []}
        self.profiles: list[tuple[int, np.ndarray]] = []
        #: every input as recorded: (log time [ns], topic key, decoded fields)
        self.received: list[tuple[int, str, object]] = []
        self.elevation: np.ndarray | None = None
        self.counts: dict[str, int] = {}
        self.rejected: dict[str, int] = {}
        self.t0: int | None = None

    def _reject(self, key: str) -> None:
        self.rejected[key] = self.rejected.get(key, 0) + 1

    def add(self, topic: str, t_ns: int, data: bytes) -> None:
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self.t0 = t_ns if self.t0 is None or t_ns < self.t0 else self.t0
        key = topic_key(topic)
        try:
            if key in OUTPUT_COLUMNS:
                if self.wanted is not None and key not in self.wanted:
                    return
                values = self.decoders[key](data)
                cols = OUTPUT_COLUMNS[key]
                if values.ndim == 1 and values.size % cols == 0:
                    values = values.reshape(-1, cols)
                rows = self.rows.get(key)
                if rows is None:
                    rows = self.rows[key] = _Rows(self.expected.get(topic, 1024))
                if values.ndim != 2 or values.shape[1] != cols or not rows.append(t_ns, values):
                    self._reject(key)
            elif key in INPUT_TOPICS:    # kept once the node's decision is known
                self.received.append((t_ns, key, decode_input(key, data)))
            elif key == "node_elevations" and self.elevation is None:
                self.elevation = np.array(MultiArrayDecoder()(data), dtype=float).ravel()
        except (CdrError, ValueError):
            self._reject(key)


class _Files:
    """The files of a recording (one, or the parts of a split one), read as one stream:
    finished files through their index, unfinished ones (a killed run's last file) by salvage."""

    def __init__(self, source: str | os.PathLike[str], allow_incomplete: bool) -> None:
        self.source = source
        self.files = recording_files(source)
        self.salvages = {f: Salvage(f) for f in self.files if not is_complete(f)}
        if self.salvages and not allow_incomplete:
            raise IncompleteRecordingError(
                f"recording {next(iter(self.salvages))} is incomplete (not finished)")
        self.summaries = {f: recording_summary(f) for f in self.files
                          if f not in self.salvages}
        self.expected: dict[str, int] = {}
        for summary in self.summaries.values():
            for topic, count in summary.topic_counts.items():
                self.expected[topic] = self.expected.get(topic, 0) + count
        self.total = None if self.salvages else sum(s.message_count
                                                     for s in self.summaries.values())

    @property
    def label(self) -> Path:
        """The file, or the run directory of a split recording."""
        return self.files[0] if len(self.files) == 1 else self.files[0].parent

    def messages(self):
        if not self.salvages:
            yield from read_recording(self.source, decoder="raw")
            return
        for f in self.files:
            salvage = self.salvages.get(f)
            yield from (read_recording(f, decoder="raw") if salvage is None
                        else salvage.messages(decoder="raw"))

    def recovery(self, n: int, warnings: list[str]) -> Recovery:
        """How much was read, after :meth:`messages` (n messages); warns of truncation."""
        reports = {f: s.report for f, s in self.salvages.items() if s.report is not None}
        if not reports:
            return Recovery(True, n)
        whole = [f for f in self.files if f not in self.salvages]
        sizes = sum(f.stat().st_size for f in whole)
        where = (lambda f: f"{f.name}: ") if len(self.files) > 1 else (lambda f: "")
        for f, r in reports.items():
            if not r.complete:
                warnings.append(f"truncated recording: {where(f)}recovered "
                                f"{r.messages_recovered} messages, {r.bytes_recovered} of "
                                f"{r.bytes_total} bytes ({r.stop_reason})")
        return Recovery(all(r.complete for r in reports.values()),
                        sum(self.summaries[f].message_count for f in whole)
                        + sum(r.messages_recovered for r in reports.values()),
                        sum(self.summaries[f].chunk_count for f in whole)
                        + sum(r.chunks_recovered for r in reports.values()),
                        sizes + sum(r.bytes_total for r in reports.values()),
                        sizes + sum(r.bytes_recovered for r in reports.values()),
                        "; ".join(where(f) + r.stop_reason for f, r in reports.items()
                                  if r.stop_reason))

    def run_metadata(self) -> tuple[dict[str, str], str | None]:
        """(the ``riser_ros`` metadata items, the config.yaml attachment text or None) of the
        first file (every file of a split recording carries them)."""
        return _run_metadata(self.files[0], self.salvages.get(self.files[0]))


def _split_part_warning(source: str | os.PathLike[str], files: list[Path]) -> str | None:
    """A warning if ``source`` is one file of a split recording (read alone)."""
    p = Path(source)
    if len(files) != 1 or p.is_dir() or p.name == "metadata.yaml":
        return None
    try:
        parts = recording_files(p.parent)
    except (OSError, ValueError):
        return None
    if len(parts) > 1 and p.resolve() in {f.resolve() for f in parts}:
        return (f"{p.name} is one of the {len(parts)} files of a split recording: read alone; "
                f"give the directory {p.parent} to read the whole run")
    return None


def _run_metadata(path: Path, salvage: Salvage | None) -> tuple[dict[str, str], str | None]:
    """(the ``riser_ros`` metadata items, the config.yaml attachment text or None)."""
    if salvage is None:
        return read_run_metadata(path), read_config_text(path)
    merged: dict[str, str] = {}
    for record in salvage.metadata:
        if record.name == RUN_METADATA_NAME:
            merged.update(record.metadata)
    text = next((bytes(a.data).decode("utf-8") for a in salvage.attachments
                 if a.name == CONFIG_ATTACHMENT_NAME), None)
    return merged, text


def _config(meta: dict[str, str], attachment: str | None, warnings: list[str]
            ) -> tuple[Config, str]:
    for text, where in ((meta.get(KEY_CONFIG), "metadata"), (attachment, "attachment")):
        if text:
            try:
                return config_from_text(text), where
            except ValueError as exc:
                warnings.append(f"recorded config ({where}) unreadable: {exc}")
    warnings.append("no recorded config: using the defaults")
    return Config(), "default"


def _elevation(col: _Collector, meta: dict[str, str], cfg: Config, n_nodes: int | None,
               warnings: list[str]) -> tuple[np.ndarray, str]:
    if col.elevation is not None and (n_nodes is None or col.elevation.size == n_nodes):
        return col.elevation, "node_elevations"
    text = meta.get(KEY_NODE_ELEVATIONS)
    if text:
        try:
            z = np.asarray(json.loads(text), dtype=float).ravel()
            if n_nodes is None or z.size == n_nodes:
                return z, "metadata"
        except (ValueError, TypeError):
            warnings.append(f"metadata {KEY_NODE_ELEVATIONS} unreadable")
    z = Riser(cfg).z if n_nodes in (None, cfg.solver.n_elements + 1) else \
        np.linspace(0.0, cfg.riser.length, int(n_nodes))
    warnings.append("no recorded node elevations: computed from the config")
    return z, "config"


def load_dataset(source: str | os.PathLike[str], *,
                 topics: Iterable[str] | None = None, progress: bool = True,
                 allow_incomplete: bool = True) -> Dataset:
    """Load a recording: an ``.mcap`` file (read alone, even if it is one part of a split
    recording: a warning says so), or a run directory or its metadata.yaml (every file of a
    split recording, as one run).

    topics: output topics to load (keys of OUTPUT_COLUMNS; default all); inputs,
    elevations and counts are always read. A truncated file is read by salvage (unless
    ``allow_incomplete`` is False: IncompleteRecordingError) and ``recovery`` says how much
    was recovered. progress: a text bar on stderr.
    """
    wanted = None if topics is None else {topic_key(t) for t in topics}
    if wanted is not None and not wanted <= set(OUTPUT_COLUMNS):
        raise ValueError(f"unknown output topics {sorted(wanted - set(OUTPUT_COLUMNS))} "
                         f"(known: {', '.join(OUTPUT_COLUMNS)})")
    t_start = time.perf_counter()
    files = _Files(source, allow_incomplete)
    col = _Collector(files.expected, wanted)
    bar = TextProgress(files.total, f"reading {files.label.name}", enabled=progress)
    n = 0
    for topic, t_ns, data, *_ in files.messages():
        col.add(topic, t_ns, data)
        n += 1
        if n % _PROGRESS_EVERY == 0:
            bar.update(n)
    bar.update(n)
    bar.close()
    warnings: list[str] = []
    part = _split_part_warning(source, files.files)
    if part:
        warnings.append(part)
    recovery = files.recovery(n, warnings)
    meta, attachment = files.run_metadata()
    cfg, cfg_source = _config(meta, attachment, warnings)
    t0 = 0 if col.t0 is None else col.t0
    outputs: dict[str, Series] = {}
    for key, rows in col.rows.items():
        if rows.values is None:
            continue
        t_ns, values = rows.finish()
        if t_ns.size > 1 and np.any(np.diff(t_ns) < 0):  # salvage reads in file order
            order = np.argsort(t_ns, kind="stable")
            t_ns, values = t_ns[order], values[order]
        outputs[key] = Series((t_ns - t0) * 1e-9, values)
    for key, count in col.rejected.items():
        warnings.append(f"{count} {key} messages could not be decoded or had another shape")
    shapes = {s.values.shape[1] for s in outputs.values()}
    if len(shapes) > 1:
        raise ValueError(f"output topics disagree on the number of nodes: {sorted(shapes)}")
    n_nodes = shapes.pop() if shapes else None
    elevation, z_source = _elevation(col, meta, cfg, n_nodes, warnings)
    accepted, rejected, unchecked = admit_inputs(cfg, col.received)
    if unchecked:
        warnings.append(unchecked)
    if rejected:
        warnings.append(f"{sum(rejected.values())} recorded inputs left out, as the node "
                        f"rejected them ({', '.join(f'{k} {v}' for k, v in rejected.items())})")
    _hold_accepted(col, accepted)
    inputs: dict[str, Series] = {}
    for key, items in col.inputs.items():
        if items:
            times = (np.array([t for t, _ in items], dtype=np.int64) - t0) * 1e-9
            inputs[key] = Series(times, np.array([v for _, v in items], dtype=float))
    profiles = [((t - t0) * 1e-9, table) for t, table in col.profiles]
    return Dataset(str(files.label), t0, cfg, cfg_source, elevation, z_source, outputs, inputs,
                   profiles, col.counts, recovery, meta, time.perf_counter() - t_start, warnings,
                   rejected)


def _hold_accepted(col: _Collector, accepted: list[tuple[int, str, object]]) -> None:
    """The accepted inputs into the collector's series: (x, y) of current and vessel_offset
    [m/s, m], the scalars, the K x 3 profile tables."""
    for t_ns, key, fields in accepted:
        if key in ("current", "vessel_offset"):
            col.inputs[key].append((t_ns, (float(fields[0]), float(fields[1]))))
        elif key == "current_profile":
            col.profiles.append((t_ns, np.asarray(fields[0], dtype=float).reshape(-1, 3)))
        else:
            col.inputs[key].append((t_ns, float(fields)))
