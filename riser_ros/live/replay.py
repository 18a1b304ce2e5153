"""``riser replay --live``: serve a recording over WebSocket, paced by its log times.

The channels are the recording's topics with the schema texts of the run format
(:func:`~riser_ros.recording.topic_spec.make_topic_spec`, the same ones the recorder wrote);
each message is served with its recorded bytes and log time, ``rate`` times the recorded
pace. A topic whose type the package does not know is left out (and named).
"""

from __future__ import annotations

import sys
from typing import Callable

from ..recording import read_recording, recording_summary
from ..recording.definitions import MessageDefinitionError
from .pace import WallPace
from .server import LiveServer, topic_qos

__all__ = ["serve_recording"]


def serve_recording(path, rate: float = 1.0, host: str = "127.0.0.1", port: int = 8765,
                    on_start: Callable[[LiveServer], None] | None = None,
                    on_end: Callable[[LiveServer, int], None] | None = None) -> int:
    """Serve every message of the recording at ``path``; returns the number served.

    rate [-] > 0: playback speed over the recorded pace; host, port: as ``live.host``,
    ``live.port`` (0: a free port); ``on_start(server)`` is called once the server listens
    (e.g. to print its address), ``on_end(server, served)`` after the last message, before
    the server stops. Ctrl-C stops it (what was served is counted)."""
    if not rate > 0:
        raise ValueError(f"rate must be > 0, got {rate}")
    summary = recording_summary(path)
    server = LiveServer(host, port, name="riser replay")
    served = 0
    try:
        skipped = []
        for topic, type_name in summary.topics.items():
            try:
                server.add_topic(topic, type_name, topic_qos(topic))
            except MessageDefinitionError:
                skipped.append(topic)
        if skipped:
            print(f"riser replay: not served (type unknown): {', '.join(skipped)}",
                  file=sys.stderr)
        if on_start is not None:
            on_start(server)
        pace = WallPace(rate)
        for rec in read_recording(path, decoder="raw"):
            if rec.topic in skipped:
                continue
            pace.wait(rec.log_time_ns * 1e-9)
            server.write(rec.topic, bytes(rec.message), rec.log_time_ns)
            served += 1
        if on_end is not None:
            on_end(server, served)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    return served
