"""The Recorder: CDR payloads to an MCAP file in the rosbag2 layout, off the caller's thread.

``runs/<name>/<name>_0.mcap`` (or any binary stream) plus ``runs/<name>/metadata.yaml``; with a
size or duration limit the run continues in ``<name>_1.mcap``, ``<name>_2.mcap``, ... as rosbag2
splits a bag. The
caller hands over serialized messages (CDR bytes, e.g. from :mod:`.cdr`; no ROS needed here)
and they go to a bounded queue; a writer thread owns the mcap Writer and all file I/O. A full queue drops the message and
counts it; an error on the writer thread (OSError, disk full, ...) stops the recording, is kept
in ``error`` and never raised into the caller.

Thread and signal safety: ``write`` and ``close`` take no lock that the writer thread needs
(the queue is a ``collections.deque``, whose append/popleft are atomic, and the writer polls it),
so ``close()`` may be called from a signal handler while the main thread is inside ``write``.
The writer thread also finishes the file by itself when the main thread exits.

Over 400 lines on purpose: the queue, the writer thread and the file rotation share the
writer's state and its signal-safety argument above, which a split would scatter.
"""

from __future__ import annotations

import math
import operator
import os
import threading
import time
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import Any, BinaryIO

import yaml
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, IndexType, Writer

from .. import __version__
from .bag_metadata import TopicEntry, bag_information, metadata_file_yaml, serialized_metadata
from .chunk_index import install_chunk_index_store
from .definitions import split_type_name
from .failed_file import finish_failed
from .file_series import FileEntry, SplitPolicy, file_name
from .heap import trim_heap
from .run_format import CONFIG_ATTACHMENT_NAME, KEY_CONFIG, KEY_NAME, KEY_PACKAGE_VERSION, \
    RUN_METADATA_NAME
from .sink import CountingSink
from .status import RecorderStatus
from .topic_spec import TopicSpec, make_topic_spec

__all__ = ["Recorder", "RecorderStatus", "RUN_METADATA_NAME", "CONFIG_ATTACHMENT_NAME"]

_LIBRARY = f"riser_ros/{__version__}; {LIBRARY_IDENTIFIER}"
_MAX_TIME = 1 << 64
_TRIM_EVERY = 16 << 20     # payload bytes between two heap trims (at least 64 chunks) [bytes]
#: recording.compression -> the chunk compression of the mcap writer
_COMPRESSION = {"none": CompressionType.NONE, "lz4": CompressionType.LZ4,
                "zstd": CompressionType.ZSTD}


def _time_ns(value: Any, what: str) -> int:
    try:
        ns = operator.index(value)
    except TypeError:
        raise ValueError(f"{what} must be an integer number of nanoseconds [ns], "
                         f"got {value!r}") from None
    if not 0 <= ns < _MAX_TIME:
        raise ValueError(f"{what} = {ns} ns is outside [0, 2^64)")
    return ns


def _config_text(config: Mapping[str, Any] | str | None) -> str | None:
    if config is None or isinstance(config, str):
        return config
    if isinstance(config, Mapping):
        return yaml.safe_dump(dict(config), sort_keys=False, default_flow_style=False)
    raise ValueError(f"config must be a mapping or YAML text, got {type(config).__name__}")


def _string_items(items: Mapping[str, str] | None, what: str) -> dict[str, str]:
    result: dict[str, str] = {}
    for key, value in (items or {}).items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise ValueError(f"{what}: keys and values must be strings, got {key!r}: {value!r}")
        result[key] = value
    return result


class Recorder:
    """Record serialized ROS 2 messages to MCAP (profile ros2, zstd chunks, all indexes and statistics).

    name: the run name; the file is ``<directory>/<name>/<name>_0.mcap`` unless ``stream`` is
    given (then the MCAP goes to that binary stream, which is left open, and no metadata.yaml
    is written). chunk_size: uncompressed bytes per chunk [bytes]. queue_size: messages the
    writer may lag behind [messages]. config: the run configuration (mapping or YAML text),
    stored in the ``riser_ros`` metadata record and as the ``config.yaml`` attachment.
    metadata: extra string items for the ``riser_ros`` record (e.g. node elevations as JSON).
    overwrite: replace an existing file (otherwise that is an error). poll_interval: writer
    idle poll [s]. max_file_size [bytes] / max_duration [s] (0: no limit) split the recording
    into ``<name>_0.mcap``, ``<name>_1.mcap``, ... (see :mod:`.file_series`); each file is
    complete on its own (header, the ``riser_ros`` record, config attachment, the metadata
    records so far, every schema and channel, summary) and metadata.yaml lists them all.
    compression: the chunks' ``none``, ``lz4`` or ``zstd`` (recording.compression).
    I/O problems never raise here: they show in ``error``/``status``.
    """

    def __init__(self, name: str, *, directory: str | os.PathLike[str] = "runs",
                 stream: BinaryIO | None = None, chunk_size: int = 262144,
                 queue_size: int = 4096, config: Mapping[str, Any] | str | None = None,
                 metadata: Mapping[str, str] | None = None, overwrite: bool = False,
                 ros_distro: str = "jazzy", poll_interval: float = 0.02,
                 max_file_size: int = 0, max_duration: float = 0.0,
                 compression: str = "zstd") -> None:
        if not isinstance(name, str) or not name or name in (".", "..") or "/" in name \
                or os.sep in name or "\0" in name:
            raise ValueError(f"recording name {name!r} must be a non-empty single path component")
        if not isinstance(chunk_size, int) or chunk_size < 1:
            raise ValueError(f"chunk_size must be a positive integer [bytes], got {chunk_size!r}")
        if not isinstance(queue_size, int) or queue_size < 1:
            raise ValueError(f"queue_size must be a positive integer, got {queue_size!r}")
        if not (isinstance(poll_interval, (int, float)) and math.isfinite(poll_interval)
                and 0 < poll_interval <= 1):
            raise ValueError(f"poll_interval must be in (0, 1] s, got {poll_interval!r}")
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be one of {', '.join(_COMPRESSION)}, got "
                             f"{compression!r}")
        self._compression = _COMPRESSION[compression]
        self._policy = SplitPolicy(max_file_size, max_duration)
        if stream is not None and self._policy.enabled:
            raise ValueError("max_file_size/max_duration split a recording into files: "
                             "they need a directory, not a stream")
        self._name = name
        self._stream = stream
        self._dir = None if stream is not None else Path(directory) / name
        self._path = None if self._dir is None else self._dir / file_name(name, 0)
        self._chunk_size = chunk_size
        self._queue_size = queue_size
        self._config = _config_text(config)
        self._extra = _string_items(metadata, "metadata")
        self._overwrite = bool(overwrite)
        self._ros_distro = str(ros_distro)
        self._poll = float(poll_interval)
        #: entries are batches: tuples of (topic, CDR bytes, log time [ns], publish time [ns])
        self._queue: deque[tuple[tuple[str, bytes, int, int], ...]] = deque()
        self._control: deque[tuple[str, dict[str, str]]] = deque()
        self._topics: dict[str, TopicSpec] = {}
        self._topics_version = 0
        self._count_lock = threading.Lock()   # producers only; never taken by the writer
        self._dropped_producer = 0
        self._dropped_writer = 0
        self._written = 0
        self._sink: CountingSink | None = None
        self._files: list[FileEntry] = [FileEntry(file_name(name, 0))]
        self._bytes_closed = 0     # bytes of the files already finished [bytes]
        self._closing = False
        self._drained = False      # set by the writer once it stops taking messages
        self._finished = False
        self._error: BaseException | None = None
        self._outcome = ""         # what became of the file after an error (failed_file.py)
        self._made: Path | None = None
        # writer-thread state
        self._channels: dict[str, int] = {}
        self._schema_ids: dict[str, int] = {}
        self._sequence: dict[str, int] = {}
        self._counts: dict[str, int] = {}
        self._metadata_log: list[tuple[str, dict[str, str]]] = []  # repeated in every file
        self._start_ns: int | None = None
        self._end_ns = 0
        self._thread = threading.Thread(target=self._run, name=f"riser-recorder-{name}")
        self._thread.start()

    # ------------------------------------------------------------------ caller side
    @property
    def path(self) -> Path | None:
        """The (first) MCAP file, ``<name>_0.mcap``, or None when recording to a stream."""
        return self._path

    @property
    def directory(self) -> Path | None:
        """The run directory ``<directory>/<name>``, or None when recording to a stream."""
        return self._dir

    @property
    def paths(self) -> list[Path]:
        """The MCAP files so far, in order (more than one once the recording was split)."""
        if self._dir is None:
            return []
        return [self._dir / f.relative_path for f in list(self._files)]

    @property
    def metadata_path(self) -> Path | None:
        """The metadata.yaml beside the MCAP file (written at close), or None."""
        return None if self._dir is None else self._dir / "metadata.yaml"

    @property
    def error(self) -> BaseException | None:
        """The exception that stopped the writer thread, or None."""
        return self._error

    @property
    def dropped(self) -> int:
        """Messages offered while open but not recorded (queue full or recorder failed)."""
        return self._dropped_producer + self._dropped_writer

    @property
    def message_count(self) -> int:
        """Messages handed to the MCAP writer so far."""
        return self._written

    @property
    def queued(self) -> int:
        """Batches waiting for the writer thread [-]."""
        return len(self._queue)

    @property
    def is_open(self) -> bool:
        """True while the recorder accepts messages (not closing, not failed)."""
        return not (self._closing or self._finished or self._error is not None)

    @property
    def status(self) -> RecorderStatus:
        err = self._error
        current = None if self._dir is None else self._dir / self._files[-1].relative_path
        sink = self._sink
        return RecorderStatus(
            path=current, is_open=self.is_open, message_count=self._written,
            bytes_written=self._bytes_closed + (0 if sink is None else sink.bytes_written),
            dropped=self.dropped, queued=len(self._queue),
            error=None if err is None else f"{type(err).__name__}: {err}"
            + (f"; {self._outcome}" if self._outcome else ""))

    def add_topic(self, topic: str, type_name: str, qos: Any = None) -> None:
        """Declare a topic: one channel (cdr) with its schema, QoS and type hash.

        type_name: ``pkg/msg/Type``; qos: the offered :class:`~.run_format.Qos` (or a list of
        them; default :data:`~.run_format.DEFAULT_QOS`). Reads the .msg/.json files (or the
        shipped table) once per type (cached).
        Re-adding with the same type is a no-op; another type is a ValueError.
        """
        existing = self._topics.get(topic)
        if existing is not None:
            package, namespace, name = split_type_name(type_name)
            full = f"{package}/{namespace}/{name}"
            if existing.type_name != full:
                raise ValueError(f"topic {topic!r} is already recorded as {existing.type_name}, "
                                 f"not {full}")
            return
        self._topics[topic] = make_topic_spec(topic, type_name, qos)
        self._topics_version += 1

    def add_metadata(self, name: str, items: Mapping[str, str]) -> None:
        """Queue one more MCAP metadata record (string items); never dropped."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"metadata record name must be a non-empty string, got {name!r}")
        self._control.append((name, _string_items(items, f"metadata record {name!r}")))

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> bool:
        """Record one message; returns True if queued, False if dropped or closed.

        data: the CDR bytes of a message of the declared topic's type. log_time_ns: the time
        the sample represents [ns]; publish_time_ns defaults to it. Never blocks on the disk.
        """
        return self.write_batch(((topic, data, log_time_ns, publish_time_ns),))

    def write_batch(self, messages) -> bool:
        """Record several messages as one unit: all of them or none (one queue entry, so a
        signal that interrupts the caller cannot leave half a sample in the file).

        messages: an iterable of ``(topic, data, log_time_ns)`` or ``(topic, data,
        log_time_ns, publish_time_ns)`` as for :meth:`write`. Returns True if queued.
        """
        batch = []
        for entry in messages:
            topic, data, log_time_ns = entry[:3]
            publish_time_ns = entry[3] if len(entry) > 3 else None
            log_time = _time_ns(log_time_ns, "log_time_ns")
            publish = log_time if publish_time_ns is None else _time_ns(publish_time_ns,
                                                                         "publish_time_ns")
            if topic not in self._topics:
                raise ValueError(f"topic {topic!r} has no type: add_topic() it before writing")
            if not isinstance(data, (bytes, bytearray, memoryview)):
                raise ValueError(f"topic {topic!r}: expected CDR bytes, got "
                                 f"{type(data).__name__}")
            batch.append((topic, bytes(data), log_time, publish))
        if self._closing or self._finished:
            return False
        if self._error is not None or len(self._queue) >= self._queue_size:
            with self._count_lock:
                self._dropped_producer += len(batch)
            return False
        item = tuple(batch)
        self._queue.append(item)
        if self._drained:
            # The writer stopped consuming (close or failure) around this append: take the
            # item back unless the writer already took it, so that True means "written".
            try:
                self._queue.remove(item)
            except ValueError:
                return True
            if self._error is not None:
                with self._count_lock:
                    self._dropped_producer += len(batch)
            return False
        return True

    def close(self, timeout: float | None = None) -> RecorderStatus:
        """Finish the recording (summary, footer, metadata.yaml) and wait up to ``timeout`` [s]
        (None: until done). Idempotent; safe from a signal handler."""
        self._closing = True
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout)
        return self.status

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ writer thread
    def _run(self) -> None:
        try:
            writer = self._open()
            writer = self._loop(writer)
            self._finish(writer)
        except BaseException as exc:  # noqa: BLE001 - any failure stops the recording
            self._error = exc
            self._close_sink()
            self._outcome = self._finish_failed()
            self._drain_after_error()
        finally:
            self._drained = True
            self._close_sink()
            self._finished = True

    def _open(self) -> Writer:
        """Start the current file: header, the ``riser_ros`` record, the config attachment,
        the metadata records so far and every declared topic (so each file reads alone)."""
        if self._stream is None:
            assert self._dir is not None
            self._dir.mkdir(parents=True, exist_ok=True)
            path = self._dir / self._files[-1].relative_path
            if self._overwrite and len(self._files) == 1:
                self._remove_stale()
            sink = CountingSink(open(path, "wb" if self._overwrite else "xb"), owned=True)
            self._made = path        # this recorder's file: the one finish_failed may touch
        else:
            sink = CountingSink(self._stream, owned=False)
        self._sink = sink
        writer = Writer(sink, chunk_size=self._chunk_size, compression=self._compression,
                        index_types=IndexType.ALL, repeat_channels=True, repeat_schemas=True,
                        use_chunking=True, use_statistics=True, use_summary_offsets=True,
                        enable_crcs=True)
        install_chunk_index_store(writer)
        writer.start(profile="ros2", library=_LIBRARY)
        record = {KEY_NAME: self._name, KEY_PACKAGE_VERSION: __version__}
        if self._config is not None:
            record[KEY_CONFIG] = self._config
        record.update(self._extra)
        writer.add_metadata(RUN_METADATA_NAME, record)
        if self._config is not None:
            now = time.time_ns()
            writer.add_attachment(create_time=now, log_time=now, name=CONFIG_ATTACHMENT_NAME,
                                  media_type="application/yaml",
                                  data=self._config.encode("utf-8"))
        for name, items in self._metadata_log:
            writer.add_metadata(name, items)
        self._channels.clear()
        self._schema_ids.clear()
        self._register_new(writer)
        return writer

    def _remove_stale(self) -> None:
        """Overwriting: drop the old metadata.yaml and the later files of an old split run."""
        assert self._dir is not None
        stale = [self._dir / "metadata.yaml"]
        k = 1
        while (self._dir / file_name(self._name, k)).exists():
            stale.append(self._dir / file_name(self._name, k))
            k += 1
        for path in stale:
            path.unlink(missing_ok=True)

    def _register(self, writer: Writer, spec: TopicSpec) -> int:
        schema_id = self._schema_ids.get(spec.type_name)
        if schema_id is None:
            schema_id = writer.register_schema(spec.type_name, "ros2msg",
                                               spec.schema_text.encode("utf-8"))
            self._schema_ids[spec.type_name] = schema_id
        channel = writer.register_channel(
            spec.name, "cdr", schema_id,
            {"offered_qos_profiles": spec.qos_yaml, "topic_type_hash": spec.type_hash})
        self._channels[spec.name] = channel
        self._counts.setdefault(spec.name, 0)
        return channel

    def _register_new(self, writer: Writer) -> None:
        for spec in list(self._topics.values()):
            if spec.name not in self._channels:
                self._register(writer, spec)

    def _process_control(self, writer: Writer) -> None:
        while self._control:
            name, items = self._control.popleft()
            writer.add_metadata(name, items)
            if self._policy.enabled:
                self._metadata_log.append((name, items))

    def _next_file(self, writer: Writer) -> Writer:
        """Finish the current file and start ``<name>_<k+1>.mcap``; returns its writer."""
        self._finish_file(writer)
        self._files.append(FileEntry(file_name(self._name, len(self._files))))
        return self._open()

    def _loop(self, writer: Writer) -> Writer:
        seen_version = -1
        main = threading.main_thread()
        policy = self._policy
        trim_every = max(_TRIM_EVERY, 64 * self._chunk_size)
        since_trim = 0
        while True:
            if self._topics_version != seen_version:
                seen_version = self._topics_version
                self._register_new(writer)
            if self._control:
                self._process_control(writer)
            try:
                batch = self._queue.popleft()
            except IndexError:
                if self._closing or not main.is_alive():
                    self._drained = True
                    if not self._queue:
                        return writer
                    continue
                time.sleep(self._poll)
                continue
            current = self._files[-1]
            if policy.enabled and self._sink is not None and policy.should_split(
                    current, self._sink.bytes_written, batch[0][2]):
                writer = self._next_file(writer)
                current = self._files[-1]
            if since_trim >= trim_every:   # flat RSS: see .heap
                since_trim = 0
                trim_heap()
            for k, (topic, data, log_time, publish) in enumerate(batch):
                channel = self._channels.get(topic)
                if channel is None:
                    channel = self._register(writer, self._topics[topic])
                sequence = self._sequence.get(topic, 0)
                try:
                    writer.add_message(channel, log_time, data, publish, sequence & 0xFFFFFFFF)
                except BaseException:
                    self._dropped_writer += len(batch) - k   # the messages in hand are lost too
                    raise
                self._sequence[topic] = sequence + 1
                self._counts[topic] += 1
                self._written += 1
                current.add(log_time)
                since_trim += len(data)
                self._start_ns = (log_time if self._start_ns is None
                                  else min(self._start_ns, log_time))
                self._end_ns = max(self._end_ns, log_time)

    def bag_information(self) -> dict[str, Any]:
        """The rosbag2 (v9) bag information of what has been written so far (every file)."""
        topics = [TopicEntry(s.name, s.type_name, list(s.qos_profiles), s.type_hash,
                             self._counts.get(s.name, 0))
                  for s in list(self._topics.values()) if s.name in self._counts]
        start = 0 if self._start_ns is None else self._start_ns
        end = 0 if self._start_ns is None else self._end_ns
        files = [(f.relative_path, f.start_ns or 0, f.end_ns if f.start_ns is not None else 0,
                  f.message_count) for f in list(self._files)]
        return bag_information(topics=topics, message_count=self._written, start_ns=start,
                               end_ns=end, ros_distro=self._ros_distro, files=files)

    def _finish_file(self, writer: Writer) -> dict[str, Any]:
        """Complete the current file (rosbag2 record, summary, footer) and close it."""
        self._register_new(writer)
        self._process_control(writer)
        info = self.bag_information()
        writer.add_metadata("rosbag2", {"serialized_metadata": serialized_metadata(info)})
        writer.finish()
        sink = self._sink
        if sink is not None:
            self._files[-1].bytes_written = sink.bytes_written
            self._close_sink()
            self._sink = None
            self._bytes_closed += sink.bytes_written
        return info

    def _finish(self, writer: Writer) -> None:
        info = self._finish_file(writer)
        if self._dir is not None:
            target = self._dir / "metadata.yaml"
            temporary = self._dir / ".metadata.yaml.tmp"
            temporary.write_text(metadata_file_yaml(info), encoding="utf-8")
            os.replace(temporary, target)

    def _close_sink(self) -> None:
        sink = self._sink
        if sink is None:
            return
        try:
            sink.close()
        except Exception as exc:  # noqa: BLE001 - keep the first error
            if self._error is None:
                self._error = exc

    def _finish_failed(self) -> str:
        """After a write error: the current file finished to its last whole tick, or removed
        if it holds none (:mod:`.failed_file`); what became of it."""
        paths = [] if self._dir is None else [self._dir / f.relative_path
                                              for f in list(self._files)]
        if not paths or self._made != paths[-1]:   # not ours (e.g. it existed): untouched
            return ""
        try:
            return finish_failed(paths[-1], paths[:-1])
        except Exception as exc:  # noqa: BLE001 - the first error is the one reported
            return f"{paths[-1].name} left as it was ({type(exc).__name__}: {exc})"

    def _drain_after_error(self) -> None:
        main = threading.main_thread()
        while True:
            while self._queue:
                self._dropped_writer += len(self._queue.popleft())
            if self._closing or not main.is_alive():
                self._drained = True
                while self._queue:
                    self._dropped_writer += len(self._queue.popleft())
                return
            time.sleep(self._poll)
