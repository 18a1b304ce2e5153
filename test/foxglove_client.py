"""Test support (no tests here): a Foxglove WebSocket client written on ``websockets``, and the
check that what it received is what the run recorded.

The client speaks the protocol as the Foxglove app does (the ws-protocol spec, subprotocol
``foxglove.sdk.v1`` which the foxglove-sdk server requires): it reads ``serverInfo`` and
``advertise``, subscribes to every advertised channel, and keeps each ``messageData`` (opcode
1: subscription id u32, log time u64 [ns], payload, little-endian) and ``time`` (opcode 2: u64
[ns]). It runs its own asyncio loop in a thread, so a test can spin ROS meanwhile. The recording
is read with mcap's own reader and the payloads decoded with mcap_ros2's decoder built from the
advertised schema text alone: independent of the package's code.
"""

from __future__ import annotations

import asyncio
import json
import struct
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any, Callable

import websockets
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

SUBPROTOCOL = "foxglove.sdk.v1"
#: Longest wait for a server's first messages [s].
CONNECT_TIMEOUT = 20.0


class LiveClient:
    """Connect to ``url`` and subscribe to every channel (``subscribe=False``: none).

    ``server_info`` (dict), ``channels`` ({channel id: advertised channel dict}),
    ``messages`` [(topic, log time [ns], payload bytes, receive time.monotonic() [s])],
    ``times`` [server time [ns]], ``closed`` (the server ended the connection)."""

    def __init__(self, url: str, subscribe: bool = True) -> None:
        self.url = url
        self.server_info: dict[str, Any] | None = None
        self.channels: dict[int, dict[str, Any]] = {}
        self.messages: list[tuple[str, int, bytes, float]] = []
        self.times: list[int] = []
        self.texts: list[dict[str, Any]] = []
        self.subprotocol: str | None = None
        self.error: BaseException | None = None
        self.closed = threading.Event()
        self._subscribe = subscribe
        self._subs: dict[int, str] = {}
        self._ws = None
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_until_complete,
                                        args=(self._run(),), daemon=True)
        self._thread.start()

    async def _run(self) -> None:
        try:
            async with websockets.connect(self.url, subprotocols=[SUBPROTOCOL],
                                          max_size=None, open_timeout=CONNECT_TIMEOUT,
                                          close_timeout=2.0) as ws:
                self._ws = ws
                self.subprotocol = ws.subprotocol
                async for frame in ws:
                    if isinstance(frame, bytes):
                        self._binary(frame)
                    else:
                        await self._text(ws, json.loads(frame))
        except (websockets.ConnectionClosed, OSError) as exc:
            self.error = exc
        finally:
            self.closed.set()

    async def _text(self, ws, msg: dict[str, Any]) -> None:
        self.texts.append(msg)
        if msg["op"] == "serverInfo":
            self.server_info = msg
        elif msg["op"] == "advertise":
            fresh = []
            for ch in msg["channels"]:
                self.channels[ch["id"]] = ch
                fresh.append(ch)
            if self._subscribe:
                subs = []
                for ch in fresh:
                    sid = len(self._subs) + 1
                    self._subs[sid] = ch["topic"]
                    subs.append({"id": sid, "channelId": ch["id"]})
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def _binary(self, frame: bytes) -> None:
        now = time.monotonic()
        if frame[0] == 1:
            sid, log_time = struct.unpack_from("<IQ", frame, 1)
            self.messages.append((self._subs[sid], log_time, frame[13:], now))
        elif frame[0] == 2:
            self.times.append(struct.unpack_from("<Q", frame, 1)[0])

    # -- from the test's thread ---------------------------------------------------------------
    def wait_until(self, pred: Callable[[], bool], timeout: float = CONNECT_TIMEOUT) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            time.sleep(0.02)
        return pred()

    def topics(self) -> dict[str, dict[str, Any]]:
        """The advertised channels by topic."""
        return {ch["topic"]: ch for ch in self.channels.values()}

    def send(self, data: str | bytes) -> None:
        """Send a raw frame (text or binary) as it is."""
        asyncio.run_coroutine_threadsafe(self._ws.send(data), self._loop).result(5.0)

    def close(self) -> None:
        """A clean close (close frame), then the thread ends."""
        if self._ws is not None and not self.closed.is_set():
            asyncio.run_coroutine_threadsafe(self._ws.close(), self._loop)
            if not self.closed.wait(10.0):
                self._loop.call_soon_threadsafe(self._ws.transport.abort)
        self._thread.join(10.0)

    def abort(self) -> None:
        """Drop the TCP connection without a close frame (a client that vanishes)."""
        self._loop.call_soon_threadsafe(self._ws.transport.abort)
        self.closed.wait(10.0)
        self._thread.join(10.0)


def recorded_messages(path: Path) -> tuple[dict[str, Schema], list[tuple[str, int, bytes]]]:
    """({topic: schema}, [(topic, log time [ns], payload)]) of one MCAP file, by mcap's reader."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {ch.topic: summary.schemas[ch.schema_id] for ch in summary.channels.values()}
        msgs = [(ch.topic, m.log_time, bytes(m.data))
                for _, ch, m in reader.iter_messages(log_time_order=True)]
    return schemas, msgs


def decoders(client: LiveClient) -> dict[str, Callable[[bytes], Any]]:
    """mcap_ros2 decoders per topic, built from the advertised schemas alone."""
    factory = DecoderFactory()
    out = {}
    for ch in client.channels.values():
        schema = Schema(id=ch["id"], name=ch["schemaName"], encoding=ch["schemaEncoding"],
                        data=ch["schema"].encode("utf-8"))
        out[ch["topic"]] = factory.decoder_for(ch["encoding"], schema)
    return out


def check_advertised(client: LiveClient, schemas: dict[str, Schema]) -> None:
    """Every recorded topic advertised, and only those, each with the recorded schema (name,
    encoding, text) and the cdr message encoding."""
    adv = client.topics()
    assert set(adv) == set(schemas), (sorted(adv), sorted(schemas))
    for topic, schema in schemas.items():
        ch = adv[topic]
        assert ch["encoding"] == "cdr", ch
        assert ch["schemaEncoding"] == schema.encoding == "ros2msg", ch
        assert ch["schemaName"] == schema.name, (ch["schemaName"], schema.name)
        assert ch["schema"].encode("utf-8") == schema.data, topic


def check_received_as_recorded(received, recorded, latched=("/node_elevations",)) -> int:
    """Every received (topic, log time, payload) is in the recording, bit for bit, and per
    topic nothing recorded between the first and the last received log time is missing or
    repeated (a latched topic may come again on a later subscription: set membership only).
    Returns the number of messages compared."""
    rec = Counter(recorded)
    got = [(t, lt, data) for t, lt, data, *_ in received]
    for m in got:
        assert rec[m] > 0, f"received {m[0]} at {m[1]} ns: not in the recording (bytes differ)"
    by_topic: dict[str, list[tuple[str, int, bytes]]] = {}
    for m in got:
        by_topic.setdefault(m[0], []).append(m)
    for topic, ms in by_topic.items():
        if topic in latched:
            continue
        lo, hi = min(m[1] for m in ms), max(m[1] for m in ms)
        span = Counter(m for m in recorded if m[0] == topic and lo <= m[1] <= hi)
        assert Counter(ms) == span, (f"{topic}: received {len(ms)} messages, recorded "
                                     f"{sum(span.values())} between {lo} and {hi} ns")
    return len(got)


def listening_addresses(port: int) -> list[str]:
    """Local addresses of the TCP sockets listening on ``port`` (from /proc/net/tcp{,6})."""
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            addr, hexport = fields[1].rsplit(":", 1)
            if int(hexport, 16) != port or fields[3] != "0A":      # 0A: LISTEN
                continue
            if len(addr) == 8:
                out.append(".".join(str(b) for b in bytes.fromhex(addr)[::-1]))
            else:
                words = [bytes.fromhex(addr[i:i + 8])[::-1] for i in range(0, 32, 8)]
                out.append(b"".join(words).hex())
    return out
