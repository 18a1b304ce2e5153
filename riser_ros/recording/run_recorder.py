"""Recording a run: the node's inputs and outputs in one MCAP file, written without ROS.

The one writer of run recordings: the live node, ``riser sim`` and the test fixtures record
through :class:`RunRecorder`, so their files have the same channels (the topics of
:mod:`.run_format`, fully qualified), message types, offered QoS and metadata: the run's
config (the same YAML the node reads), the package version and the node elevations in the
``riser_ros`` metadata record, the config file as an attachment. Payloads are encoded by
:mod:`.cdr`; a caller holding serialized messages (the node's received inputs, its
/diagnostics) hands their bytes to :meth:`RunRecorder.write_serialized`. Log times are
nanoseconds of the time a sample represents: ROS time at publication for the node,
``SIM_EPOCH_NS`` + simulated time for offline runs.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..model.config import Config, dump_yaml
from ..model.fatigue import FatigueMonitor
from . import run_format as rf
from .cdr import encode_clock, encode_float64, encode_vector3_stamped
from .output_messages import OutputEncoder
from .recorder import Recorder, RecorderStatus
from .run_format import SOURCE_NODE, SOURCE_OFFLINE

__all__ = ["SIM_EPOCH_NS", "SOURCE_OFFLINE", "SOURCE_NODE", "run_name", "stamp_ns",
           "RunRecorder", "RunArrays", "record_arrays"]

#: Log time of simulated time zero in offline runs [ns] (the Unix epoch: sim time reads as is).
SIM_EPOCH_NS = 0


_MAX_NAME_TRIES = 100000


def run_name(prefix: str = "riser", directory: str | Path | None = None) -> str:
    """A run name from the wall clock, e.g. ``riser_20261212_093015`` (local time), with a
    ``_2``, ``_3``, ... suffix if ``directory`` already holds a run of that name.

    With ``directory`` the name is reserved: its run directory is created here with one atomic
    ``os.mkdir`` per candidate (made with its parents if needed), so two processes or threads
    picking a name in the same second get distinct names. The Recorder then writes into that
    (empty) directory. OSError if the directory cannot be made.
    """
    base = f"{prefix}_{time.strftime('%Y%m%d_%H%M%S')}"
    if directory is None:
        return base
    parent = Path(directory)
    parent.mkdir(parents=True, exist_ok=True)
    name = base
    for k in range(2, _MAX_NAME_TRIES + 2):
        try:
            os.mkdir(parent / name)
            return name
        except FileExistsError:
            name = f"{base}_{k}"
    raise OSError(f"no free run name {base}_N in {parent} after {_MAX_NAME_TRIES} tries")


def stamp_ns(seconds: float) -> int:
    """Log time [ns] of a simulated time [s] in an offline run."""
    return SIM_EPOCH_NS + int(round(seconds * 1e9))


class RunRecorder:
    """Record one run of a riser model to ``<directory>/<name>/<name>_0.mcap``.

    config: the run's :class:`Config`; elevation: node elevations (n,) [m]; namespace: the
    prefix of the recorded topic names ("/" for a node at the root); source:
    :data:`SOURCE_OFFLINE` (inputs logged at the simulated time they were applied) or
    :data:`SOURCE_NODE` (inputs logged at reception; each tick logs /clock, so an input applies
    at the simulated time of the last /clock before it); frame_id: the marker's frame;
    chunk_size [bytes] and queue_size [messages] default to the config's / the Recorder's;
    overwrite: replace an existing recording of that name; sim_epoch_ns: the log time of
    simulated time zero [ns] that offline writers use (stored in the metadata for replay);
    max_file_size [bytes] / max_duration [s] default to the config's ``recording.*`` (0: one
    file); beyond them the run continues in ``<name>_1.mcap``, ``<name>_2.mcap``, ...
    sink: where the messages go instead of an MCAP file: an object with the message API of
    :class:`~.recorder.Recorder` (``add_topic``, ``write``, ``write_batch``, ``close``,
    ``status``, ``error``, ``path``, ``paths``, ``directory``), e.g. the live view's
    :class:`riser_ros.live.server.LiveServer`; it gets the channels and bytes a file would
    (no run directory is made, the file's arguments are unused).
    """

    def __init__(self, config: Config, elevation: np.ndarray, name: str | None = None,
                 directory: str | Path | None = None, namespace: str = "/",
                 source: str = SOURCE_OFFLINE, frame_id: str = "riser",
                 chunk_size: int | None = None, queue_size: int = 4096,
                 overwrite: bool = False, sim_epoch_ns: int = SIM_EPOCH_NS,
                 max_file_size: int | None = None, max_duration: float | None = None,
                 sink=None) -> None:
        rec = config.recording
        directory = directory or rec.directory
        self.name = name or ("live" if sink is not None else run_name(directory=directory))
        self.namespace = namespace if namespace.endswith("/") else namespace + "/"
        self._elevation = np.asarray(elevation, float).ravel()
        self.recorder = Recorder(self.name, directory=directory,
                                 chunk_size=chunk_size or rec.chunk_size,
                                 queue_size=queue_size, config=dump_yaml(config),
                                 overwrite=overwrite,
                                 max_file_size=(rec.max_file_size if max_file_size is None
                                                else max_file_size),
                                 max_duration=(rec.max_duration if max_duration is None
                                               else max_duration),
                                 compression=rec.compression,
                                 metadata={rf.KEY_PACKAGE_VERSION: __version__,
                                           rf.KEY_NODE_ELEVATIONS: json.dumps(
                                               self._elevation.tolist()),
                                           rf.KEY_RUN_NAME: self.name, rf.KEY_SOURCE: source,
                                           rf.KEY_SIM_EPOCH_NS: str(int(sim_epoch_ns))}
                                 ) if sink is None else sink
        for t in rf.TOPICS:
            self.recorder.add_topic(self.topic(t.name), t.type_name, t.qos)
        self._encoder = OutputEncoder(self._elevation, config.riser.outer_diameter, frame_id)
        self._monitor: FatigueMonitor | None = None

    @property
    def frame_id(self) -> str:
        """The marker's frame."""
        return self._encoder.frame_id

    @frame_id.setter
    def frame_id(self, value: str) -> None:
        self._encoder.frame_id = value

    def topic(self, name: str) -> str:
        """The recorded (fully qualified) name of a topic."""
        return name if name.startswith("/") else self.namespace + name

    @property
    def path(self) -> Path | None:
        """The first .mcap file, ``<name>_0.mcap``."""
        return self.recorder.path

    @property
    def directory(self) -> Path | None:
        """The run directory (what readers take for a split recording)."""
        return self.recorder.directory

    @property
    def paths(self) -> list[Path]:
        """The .mcap files written so far, in order."""
        return self.recorder.paths

    @property
    def status(self) -> RecorderStatus:
        """Messages written, dropped, bytes, error (for diagnostics)."""
        return self.recorder.status

    @property
    def error(self) -> BaseException | None:
        """What stopped the recording (disk full, ...), or None."""
        return self.recorder.error

    def write_serialized(self, topic: str, data: bytes, log_time_ns: int) -> bool:
        """Record the CDR bytes of a message of a table topic (an input as received, an output
        as published) at log time [ns]."""
        return self.recorder.write(self.topic(topic), data, int(log_time_ns))

    def _array(self, topic: str, values: np.ndarray, log_time_ns: int) -> None:
        self.write_serialized(topic, self._encoder.array(topic, values), log_time_ns)

    def write_elevations(self, log_time_ns: int) -> None:
        """The node_elevations message (n,) [m], once at the start."""
        self._array("node_elevations", self._elevation, log_time_ns)

    def write_outputs(self, log_time_ns: int, displacement: np.ndarray, moments: np.ndarray,
                      effective: np.ndarray, wall: np.ndarray, marker_scale: float = 1.0,
                      stamp_ns: int | None = None, sim_time_ns: int | None = None,
                      fatigue: np.ndarray | None = None,
                      viv_state: np.ndarray | None = None) -> bool:
        """One output sample, written as one unit (all its messages or none): displacements
        (n, 3) [m], moments (n, 2) [N m], effective and wall tension (n,) [N], the marker
        (points (s u, s v, z + s w) [m] for ``marker_scale`` s, header stamp ``stamp_ns``
        [ns], default the log time), as the node publishes them, and, when ``sim_time_ns``
        [ns] is given, the /clock sample of the tick first; then the fatigue update (n, 3)
        (rate [1/year], damage [-], angle [deg]) when the tick made one, and the VIV state
        (2, 4) (:meth:`~riser_ros.model.viv.monitor.VivState.as_array`) when it made one."""
        stamp = log_time_ns if stamp_ns is None else stamp_ns
        return self.write_encoded(log_time_ns, self._encoder.encode(
            displacement, moments, effective, wall, stamp, marker_scale, sim_time_ns, fatigue,
            viv_state))

    def write_encoded(self, log_time_ns: int, messages) -> bool:
        """One output sample already encoded (:class:`~.output_messages.OutputEncoder`:
        (topic, CDR bytes) pairs, as the node publishes them), written as one unit at log time
        [ns]."""
        t = int(log_time_ns)
        return self.recorder.write_batch([(self.topic(name), data, t) for name, data in messages])

    def count_fatigue(self, config: Config, start: float = 0.0) -> None:
        """Count fatigue here, live, on the samples :meth:`write_output_block` writes (from
        simulated time ``start`` [s]), and record its updates with them, as the node does on
        its published outputs (riser sim records this way, so the count runs wherever the
        recorder runs)."""
        self._monitor = FatigueMonitor(config, self._elevation.size, start=start)

    def write_output_block(self, log_time_ns, time_s, displacement, moments, effective,
                           wall, sim_time_ns=None, viv_state=None) -> bool:
        """K output samples, each as :meth:`write_outputs` writes one: log times (K,) [ns],
        simulated times (K,) [s], displacements (K, n, 3) [m], moments (K, n, 2) [N m],
        effective and wall tension (K, n) [N], /clock times (K,) [ns] or None, VIV states
        (K entries, each (2, 4) or None) or None; with :meth:`count_fatigue` each sample is
        counted and a due update written with it. True if every sample was queued."""
        ok = True
        monitor = self._monitor
        for k in range(len(log_time_ns)):
            state = None if monitor is None else monitor.sample(float(time_s[k]), wall[k],
                                                                moments[k])
            fatigue = None if state is None else state.as_array()
            ok &= self.write_outputs(int(log_time_ns[k]), displacement[k], moments[k],
                                     effective[k], wall[k],
                                     sim_time_ns=None if sim_time_ns is None
                                     else int(sim_time_ns[k]), fatigue=fatigue,
                                     viv_state=None if viv_state is None else viv_state[k])
        return ok

    def write_clock(self, log_time_ns: int, sim_time_ns: int) -> None:
        """A /clock sample carrying the simulated time [ns]."""
        self.write_serialized("/clock", encode_clock(sim_time_ns), log_time_ns)

    def write_profile(self, log_time_ns: int, table: np.ndarray) -> None:
        """A current_profile input, K x 3 (z [m], c_x, c_y [m/s])."""
        self._array("current_profile", np.asarray(table, float).reshape(-1, 3), log_time_ns)

    def write_current(self, log_time_ns: int, cx: float, cy: float) -> None:
        """A uniform current input (c_x, c_y) [m/s] as the node would receive it (stamped at
        the log time)."""
        self.write_serialized("current", encode_vector3_stamped(cx, cy, 0.0, log_time_ns),
                              log_time_ns)

    def write_vessel_offset(self, log_time_ns: int, x: float, y: float) -> None:
        """A vessel_offset input (x, y) [m] as the node would receive it (stamped at the log
        time)."""
        self.write_serialized("vessel_offset", encode_vector3_stamped(x, y, 0.0, log_time_ns),
                              log_time_ns)

    def write_scalar(self, topic: str, log_time_ns: int, value: float) -> None:
        """A std_msgs/Float64 input (flow_rate [m^3/s], top_tension [N])."""
        self.write_serialized(topic, encode_float64(value), log_time_ns)

    def close(self) -> RecorderStatus:
        """Finish the file (and metadata.yaml); idempotent."""
        return self.recorder.close()


@dataclass
class RunArrays:
    """A run held as arrays, for :func:`record_arrays`: time (n_s,) [s]; displacement
    (n_s, n, 3) [m]; elevation (n,) [m]; bending_moment (n_s, n, 2) [N m]; tension (n_s, n, 2)
    (effective, wall) [N]; inputs ``{"current": (times (k,) [s], values (k, 2) [m/s]),
    "flow_rate": (times, (k,) [m^3/s]), "top_tension": (times, (k,) [N]), "vessel_offset":
    (times, (k, 2) [m])}`` (any subset)."""

    time: np.ndarray
    displacement: np.ndarray
    elevation: np.ndarray
    bending_moment: np.ndarray
    tension: np.ndarray
    inputs: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


def record_arrays(run: RunArrays, config: Config, name: str, directory: str | os.PathLike[str],
                  *, namespace: str = "/", epoch_ns: int = SIM_EPOCH_NS,
                  chunk_size: int = 1 << 20) -> Path:
    """Record ``run`` as ``riser sim`` would (node elevations, then per sample the inputs due
    by then, the outputs with the marker and /clock; log time = ``epoch_ns`` + time [ns]) to
    ``<directory>/<name>/<name>_0.mcap``, replacing it; returns the MCAP path, or the run
    directory if the config's ``recording.max_file_size``/``max_duration`` split it into several
    files. ValueError for inconsistent shapes, OSError if the recording failed or dropped
    messages."""
    t = np.asarray(run.time, dtype=float)
    n_s, n = t.size, np.asarray(run.elevation).size
    for key, arr, cols in (("displacement", run.displacement, 3),
                           ("bending_moment", run.bending_moment, 2),
                           ("tension", run.tension, 2)):
        if np.shape(arr) != (n_s, n, cols):
            raise ValueError(f"{key} of shape {np.shape(arr)}: expected {(n_s, n, cols)}")
    writers = {"current": lambda rec, ti, v: rec.write_current(ti, v[0], v[1]),
               "flow_rate": lambda rec, ti, v: rec.write_scalar("flow_rate", ti, v),
               "top_tension": lambda rec, ti, v: rec.write_scalar("top_tension", ti, v),
               "vessel_offset": lambda rec, ti, v: rec.write_vessel_offset(ti, v[0], v[1])}
    unknown = set(run.inputs) - set(writers)
    if unknown:
        raise ValueError(f"unknown inputs {sorted(unknown)} (known: {', '.join(writers)})")
    events = list((int(round(ti * 1e9)) + epoch_ns, key, v)
                    for key, (times, values) in run.inputs.items()
                    for ti, v in zip(np.asarray(times, dtype=float), np.asarray(values)))
    events.sort(key=lambda e: e[0])
    rec = RunRecorder(config, run.elevation, name=name, directory=directory,
                      namespace=namespace, chunk_size=chunk_size, queue_size=1 << 22,
                      overwrite=True, sim_epoch_ns=epoch_ns)
    k = 0
    for i in range(n_s):
        sim_ns = int(round(t[i] * 1e9))
        log = sim_ns + epoch_ns
        if i == 0:
            rec.write_elevations(log)
        while k < len(events) and events[k][0] <= log:
            writers[events[k][1]](rec, events[k][0], events[k][2])
            k += 1
        tension = run.tension[i]
        rec.write_outputs(log, run.displacement[i], run.bending_moment[i], tension[:, 0],
                          tension[:, 1], sim_time_ns=sim_ns)
    for ti, key, v in events[k:]:
        writers[key](rec, ti, v)
    status = rec.close()
    if status.error or status.dropped:
        raise OSError(f"recording {name} failed: {status.error or ''} "
                      f"({status.dropped} messages dropped)")
    assert rec.path is not None and rec.directory is not None
    return rec.path if len(rec.paths) == 1 else rec.directory
