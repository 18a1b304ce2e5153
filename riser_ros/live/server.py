"""The live server: a run's topics over the Foxglove WebSocket protocol (``foxglove-sdk``).

:class:`LiveServer` is a message sink with the message API of the MCAP
:class:`~riser_ros.recording.recorder.Recorder` (``add_topic``, ``write``, ``write_batch``,
``close``, ``status``), so the one writer of run recordings,
:class:`~riser_ros.recording.run_recorder.RunRecorder`, can write to it instead of a file
(:func:`open_live_run`): its channels are the run format's topic table with the ros2msg
schema texts of :func:`~riser_ros.recording.topic_spec.make_topic_spec`, its messages the CDR
bytes at the log times a recording of the run holds. A topic added to the table is served
without a change here.

What a client gets (subprotocol :data:`SUBPROTOCOL`): ``serverInfo`` with the one capability
``time``, ``advertise`` of every channel (message encoding ``cdr``, schema encoding
``ros2msg``), ``messageData`` of the channels it subscribes to, stamped with the log time
[ns], and the server's time: the log time of the latest message [ns] (simulated time for an
offline run, the node's ROS time for the node). Clients cannot publish, call services or set
parameters (no such capability is offered; a client's advertise or garbage is refused by the
SDK and reaches nothing here). A latched topic (transient local, ``node_elevations``) keeps its
last message and sends it again when a client subscribes, as a late ROS subscriber gets it.

The server runs in the SDK's own threads (Rust); logging a message copies it into the queue of
each subscribed client (at most ``message_backlog_size``, the oldest dropped first), so a slow
or vanished client never blocks the run.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any, Iterable

import foxglove
from foxglove import Channel, Context, Schema
from foxglove.websocket import Capability

from ..recording import run_format as rf
from ..recording.run_recorder import RunRecorder, SOURCE_NODE
from ..recording.status import RecorderStatus
from ..recording.topic_spec import make_topic_spec

__all__ = ["SUBPROTOCOL", "MESSAGE_ENCODING", "SCHEMA_ENCODING", "LiveServer", "open_live_run"]

#: The WebSocket subprotocol the server requires of a client (foxglove-sdk 0.30).
SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_ENCODING = "cdr"
SCHEMA_ENCODING = "ros2msg"
#: Messages queued per client before the oldest is dropped [messages] (20 s of a 50 Hz run's
#: five output topics).
BACKLOG = 5000
#: How long :meth:`LiveServer.close` keeps serving while a client is subscribed [s]: the
#: SDK's stop drops what its client queues still hold, so the last sample gets this long to
#: leave (one tick of a loaded machine, many times over).
LINGER = 0.5


class _Listener:
    """The SDK's server listener: counts subscriptions and sends a latched topic's last
    message to a new subscriber (called from the server's threads)."""

    def __init__(self, server: "LiveServer") -> None:
        self._server = server

    def on_subscribe(self, client, channel) -> None:
        self._server._subscribed(channel.topic, +1)

    def on_unsubscribe(self, client, channel) -> None:
        self._server._subscribed(channel.topic, -1)


class LiveServer:
    """A Foxglove WebSocket server on ``host``:``port`` (0: a free port; :attr:`port` tells
    which) serving the channels added with :meth:`add_topic`. ``name`` is sent in
    ``serverInfo``. OSError (one line) if the address cannot be bound."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8765,
                 name: str = "riser_ros") -> None:
        self.host = str(host)
        self._context = Context()          # this server's channels only (several per process)
        self._channels: dict[str, Channel] = {}
        self._latched: dict[str, bytes | None] = {}
        self._latched_time: dict[str, int] = {}
        self._subscriptions = 0
        self._lock = threading.Lock()
        self._time = -1
        self.message_count = 0
        self.bytes_served = 0
        self._closed = False
        try:
            self._server = foxglove.start_server(
                name=name, host=self.host, port=int(port), capabilities=[Capability.Time],
                server_listener=_Listener(self), context=self._context,
                message_backlog_size=BACKLOG)
        except RuntimeError as exc:      # the SDK's FoxgloveError: "Failed to bind port: ..."
            raise OSError(f"live server on {self.host}:{port}: {exc}") from None

    # -- where it listens ---------------------------------------------------------------------
    @property
    def port(self) -> int:
        """The bound TCP port."""
        return int(self._server.port)

    @property
    def url(self) -> str:
        """``ws://host:port`` (what Foxglove's Open connection takes)."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    @property
    def subscriptions(self) -> int:
        """Channel subscriptions of the connected clients [-]."""
        return self._subscriptions

    # -- the Recorder's message API -----------------------------------------------------------
    def add_topic(self, topic: str, type_name: str, qos: Any = None) -> None:
        """Advertise ``topic`` of ``pkg/msg/Type`` with its ros2msg schema (as the recording's
        channel); a transient-local ``qos`` makes it latched. Re-adding is a no-op."""
        if topic in self._channels:
            return
        spec = make_topic_spec(topic, type_name, qos)
        schema = Schema(name=spec.type_name, encoding=SCHEMA_ENCODING,
                        data=spec.schema_text.encode("utf-8"))
        self._channels[topic] = Channel(topic, schema=schema, message_encoding=MESSAGE_ENCODING,
                                        context=self._context)
        if any(p.get("durability") == "transient_local" for p in spec.qos_profiles):
            self._latched[topic] = None

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> bool:
        """Serve one message (CDR bytes of the topic's type) at log time [ns]; False once
        closed. ValueError for a topic never added (as the Recorder)."""
        return self.write_batch(((topic, data, log_time_ns),))

    def write_batch(self, messages: Iterable[tuple]) -> bool:
        """Serve several messages ``(topic, data, log_time_ns[, publish_time_ns])`` (one
        sample), then the server's time: the latest log time."""
        if self._closed:
            return False
        latest = self._time
        for entry in messages:
            topic, data, t = entry[0], entry[1], int(entry[2])
            channel = self._channels.get(topic)
            if channel is None:
                raise ValueError(f"topic {topic!r} has no type: add_topic() it before writing")
            if topic in self._latched:
                with self._lock:
                    self._latched[topic], self._latched_time[topic] = bytes(data), t
            if channel.has_sinks():      # a subscribed client: no work for the SDK otherwise
                channel.log(bytes(data), log_time=t)
                self.message_count += 1
                self.bytes_served += len(data)
            latest = max(latest, t)
        self._time, was = latest, self._time
        if latest > was and self._subscriptions:
            self._server.broadcast_time(latest)
        return True

    def close(self, timeout: float | None = None) -> RecorderStatus:
        """Stop serving (clients are disconnected) after :data:`LINGER` if a client is
        subscribed; idempotent."""
        if not self._closed:
            self._closed = True
            if self._subscriptions:
                time.sleep(LINGER)
            self._server.stop()
            for channel in self._channels.values():
                channel.close()
        return self.status

    @property
    def status(self) -> RecorderStatus:
        """Messages served (logged to a channel a client subscribes to), bytes, no file."""
        return RecorderStatus(path=None, is_open=not self._closed,
                              message_count=self.message_count,
                              bytes_written=self.bytes_served, dropped=0, queued=0, error=None)

    @property
    def error(self) -> BaseException | None:
        """Always None: a client that fails is the SDK's business, never the run's."""
        return None

    @property
    def path(self) -> Path | None:
        return None

    @property
    def paths(self) -> list[Path]:
        return []

    @property
    def directory(self) -> Path | None:
        return None

    # -- called by the listener (server threads) ----------------------------------------------
    def _subscribed(self, topic: str, change: int) -> None:
        with self._lock:
            self._subscriptions = max(0, self._subscriptions + change)
            data = self._latched.get(topic) if change > 0 else None
            t = self._latched_time.get(topic, 0)
        if data is not None and not self._closed:
            # every subscriber of the channel gets it again (the SDK logs to a channel, not
            # to one client): the same message at the same log time
            self._channels[topic].log(data, log_time=t)


def open_live_run(config, elevation, host: str | None = None, port: int | None = None,
                  name: str = "riser_ros", namespace: str = "/", source: str = SOURCE_NODE,
                  frame_id: str = "riser") -> RunRecorder:
    """A :class:`RunRecorder` whose messages are served by a new :class:`LiveServer` on
    ``host``:``port`` (default ``live.host``, ``live.port`` of ``config``) instead of being
    written to a file; its ``recorder`` attribute is the server. Arguments as for the
    RunRecorder."""
    live = config.live
    server = LiveServer(live.host if host is None else host,
                        live.port if port is None else port, name=name)
    try:
        return RunRecorder(config, elevation, namespace=namespace, source=source,
                           frame_id=frame_id, sink=server)
    except BaseException:
        server.close()
        raise


def topic_qos(topic: str) -> rf.Qos:
    """The table's QoS of a recorded topic name (``/clock``, ``/ns/displacements``), or the
    default for a topic the table does not know."""
    for name in (topic, topic.rsplit("/", 1)[-1]):
        try:
            entry = rf.topic(name)
        except KeyError:
            continue
        if name == topic or not entry.name.startswith("/"):
            return entry.qos
    return rf.DEFAULT_QOS
