"""Benchmark the live view of riser_node (prints figures; not a test).

    python bench/bench_live.py [--duration 15] [--rounds 3] [--config config/riser.yaml]

Runs riser_node at real time (50 Hz, the default config, recording off so that only the live
view differs) in three conditions, in ``--rounds`` rounds of a shuffled order (interleaved, so
the machine's load falls on all of them alike):

- ``off``: ``live.enabled`` false;
- ``idle``: ``live.enabled`` true, no client;
- ``client``: ``live.enabled`` true, one WebSocket client (``websockets``, subprotocol
  foxglove.sdk.v1) subscribed to every channel.

Per run, once the node publishes (its first /diagnostics, and with a client the first
message received) and after a 3 s warm-up, the node's CPU over ``--duration`` seconds (utime + stime of the
node and its children from /proc, in % of one core). In the ``client`` runs, the latency from
the sample's log time (the node's ROS time, the system clock, read just before it encodes and
publishes the tick) to the client's receipt of ``/displacements`` (p50, p99 [ms]). Printed:
the medians per condition, the differences to ``off`` in % of a core and their ratios, and a
JSON line.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import random
import socket
import struct
import sys
import threading
import time
from pathlib import Path

import numpy as np
import websockets

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))
sys.path.insert(0, str(REPO / "test"))
from bench_node import Probe, cpu_seconds, start_node  # noqa: E402
from ros_domain import new_domain  # noqa: E402

WARM_UP = 3.0      # [s]
CONNECT = 30.0     # [s] longest wait for the node's server


def free_port() -> int:
    """A TCP port free on 127.0.0.1 just now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Subscriber:
    """A client subscribed to everything; keeps the receive latency of /displacements [s]."""

    def __init__(self, url: str) -> None:
        self.latency: list[float] = []
        self.count = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=lambda: asyncio.run(self._run(url)),
                                        daemon=True)
        self._thread.start()

    async def _run(self, url: str) -> None:
        end = time.monotonic() + CONNECT
        while True:
            try:
                ws = await websockets.connect(url, subprotocols=["foxglove.sdk.v1"],
                                              max_size=None)
                break
            except OSError:
                if time.monotonic() > end:
                    raise
                await asyncio.sleep(0.2)
        subs: dict[int, str] = {}
        async with ws:
            while not self._stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.5)
                except asyncio.TimeoutError:
                    continue
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg["op"] == "advertise":
                        new = [{"id": len(subs) + i + 1, "channelId": ch["id"]}
                               for i, ch in enumerate(msg["channels"])]
                        for s, ch in zip(new, msg["channels"]):
                            subs[s["id"]] = ch["topic"]
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                elif frame[0] == 1:
                    now = time.time_ns()
                    sid, log_time = struct.unpack_from("<IQ", frame, 1)
                    self.count += 1
                    if subs.get(sid) == "/displacements":
                        self.latency.append((now - log_time) * 1e-9)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)


def run(config: Path, condition: str, duration: float) -> dict:
    port = free_port()
    params = {"node.realtime_factor": "1.0", "recording.enabled": "false",
              "live.enabled": "false" if condition == "off" else "true",
              "live.port": str(port)}
    domain = new_domain()
    proc = start_node(domain, config, params)
    client = None
    try:
        # up: its first /diagnostics (the probe leaves before the measurement)
        probe = Probe(domain)
        up = probe.spin(60.0, until=lambda: bool(probe.diag))
        probe.close()
        if not up:
            raise RuntimeError("the node never published /diagnostics")
        if condition == "client":
            client = Subscriber(f"ws://127.0.0.1:{port}")
            end = time.monotonic() + CONNECT
            while not client.latency and time.monotonic() < end:
                time.sleep(0.05)
        time.sleep(WARM_UP)
        if client is not None:
            client.latency.clear()
        t0, c0 = time.monotonic(), cpu_seconds(proc.pid)
        time.sleep(duration)
        t1, c1 = time.monotonic(), cpu_seconds(proc.pid)
        out = {"cpu_percent": 100.0 * (c1 - c0) / (t1 - t0)}
        if client is not None:
            lat = np.asarray(client.latency)
            out.update(latency_p50_ms=float(np.percentile(lat, 50) * 1e3) if lat.size else None,
                       latency_p99_ms=float(np.percentile(lat, 99) * 1e3) if lat.size else None,
                       samples=int(lat.size))
        return out
    finally:
        if client is not None:
            client.close()
        proc.send_signal(2)
        try:
            proc.wait(15)
        except Exception:
            proc.kill()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=15.0, help="measured seconds per run")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--config", type=Path, default=REPO / "config" / "riser.yaml")
    args = ap.parse_args(argv)
    runs: dict[str, list[dict]] = {"off": [], "idle": [], "client": []}
    for r in range(args.rounds):
        order = list(runs)
        random.shuffle(order)
        for cond in order:
            res = run(args.config, cond, args.duration)
            runs[cond].append(res)
            print(f"round {r + 1} {cond:6s} {json.dumps(res)}", flush=True)
    med = {c: float(np.median([x["cpu_percent"] for x in v])) for c, v in runs.items()}
    # per round, the difference to that round's off run (the pairs share the machine's load)
    diff = {c: [a["cpu_percent"] - b["cpu_percent"] for a, b in zip(runs[c], runs["off"])]
            for c in ("idle", "client")}
    p50 = [x["latency_p50_ms"] for x in runs["client"] if x.get("latency_p50_ms") is not None]
    p99 = [x["latency_p99_ms"] for x in runs["client"] if x.get("latency_p99_ms") is not None]
    summary = {
        "cpu_percent_median": med,
        "idle_minus_off_percent_median": float(np.median(diff["idle"])),
        "client_minus_off_percent_median": float(np.median(diff["client"])),
        "idle_over_off_ratio": med["idle"] / med["off"],
        "client_over_off_ratio": med["client"] / med["off"],
        "latency_p50_ms_median": float(np.median(p50)) if p50 else None,
        "latency_p99_ms_median": float(np.median(p99)) if p99 else None,
        "duration_s": args.duration, "rounds": args.rounds,
    }
    print(f"node CPU [% of one core], medians of {args.rounds}: off {med['off']:.2f}, live idle "
          f"{med['idle']:.2f} ({summary['idle_minus_off_percent_median']:+.2f} in pairs, "
          f"{summary['idle_over_off_ratio']:.3f} x), one client {med['client']:.2f} "
          f"({summary['client_minus_off_percent_median']:+.2f}, "
          f"{summary['client_over_off_ratio']:.3f} x)")
    if p50:
        print(f"latency log time -> client receipt of /displacements: p50 "
              f"{summary['latency_p50_ms_median']:.2f} ms, p99 "
              f"{summary['latency_p99_ms_median']:.2f} ms (medians over the client runs)")
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
