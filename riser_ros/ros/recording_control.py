"""The node's recording, started and stopped off the executor.

Starting a recorder (a child process: about 0.45 s) or finishing one (joining its writer:
up to seconds) must not block the executor, which would then answer nothing else and stop
stepping. :class:`RecordingControl` owns the recorder's life on a worker thread of its own:
``~/record`` only queues the request and answers at once ("starting ..." / "stopping ..."),
the worker opens or finishes the recorder, and the outcome goes to the log and /diagnostics
(:meth:`RecordingControl.state`). The executor hands each tick to the running recorder
(:meth:`RecordingControl.write`) without a lock: a recorder accepts writes from one thread
while another closes it (the write is then dropped, whole).

A recorder that fails (full disk, a dead child) is detached at the next write, reported
(``error``, ERROR in /diagnostics, the log) and finished by the worker: the file is finished
to its last whole tick, or removed if it holds none (:mod:`riser_ros.recording.recorder`).
The node keeps running; ``~/record true`` starts a new recording.
"""

from __future__ import annotations

import queue
import threading
from pathlib import Path
from typing import Any, Callable

__all__ = ["RecordingControl"]

#: Longest wait [s] for the worker to finish the recording when the node is destroyed
#: (a recorder's own finishing has no time limit: the file must be complete).
SHUTDOWN_TIMEOUT = None


class RecordingControl:
    """The node's recorder, owned by a worker thread.

    open_recorder: makes a new recorder (a RunRecorder or RecorderProcess); on_started(rec):
    called on the worker with a new recorder before it is attached (e.g. to write the latched
    node_elevations); now_ns: the node's clock [ns]; logger: an rclpy logger.
    """

    def __init__(self, open_recorder: Callable[[], Any], on_started: Callable[[Any], None],
                 now_ns: Callable[[], int], logger: Any) -> None:
        self._open = open_recorder
        self._on_started = on_started
        self._now_ns = now_ns
        self._log = logger
        self._recorder: Any = None
        self._finishing: Any = None            # the recorder the worker is finishing
        self._pending: str | None = None       # "start" / "stop" while the worker is busy
        self._lock = threading.Lock()          # requests and attach/detach, never writes
        self.error: str | None = None          # what stopped the last recording
        self._requests: queue.Queue = queue.Queue()
        self._worker = threading.Thread(target=self._run, name="riser-recording-control",
                                        daemon=True)
        self._worker.start()

    # -- requests (executor thread) -----------------------------------------------------------
    def request(self, start: bool) -> tuple[bool, str]:
        """Queue a start (True) or stop (False); the answer at once: (accepted, text)."""
        with self._lock:
            rec, pending = self._recorder, self._pending
            if start:
                if pending == "start":
                    return False, "a recording is already starting"
                if rec is not None and pending != "stop":
                    return False, f"already recording to {rec.path}"
            elif rec is None and pending != "start":
                return False, "no recording is running"
            elif pending == "stop":
                return False, "the recording is already stopping"
            self._pending = "start" if start else "stop"
        self._requests.put("start" if start else "stop")
        if start:
            return True, "starting a recording (its path follows in the log and /diagnostics)"
        return True, f"stopping the recording {rec.path if rec is not None else ''}".rstrip()

    def write(self, write: Callable[[Any, int], object], now: int | None = None) -> None:
        """``write(recorder, now)`` on the running recorder, if one runs (now: the node's
        clock [ns], read here unless given); a recorder found failed is detached, reported
        and finished by the worker."""
        rec = self._recorder
        if rec is None:
            return
        write(rec, self._now_ns() if now is None else now)
        if rec.error is not None:
            self._failed(rec)

    def _failed(self, rec: Any) -> None:
        with self._lock:
            if self._recorder is not rec:
                return
            self._recorder = None
        self.error = f"{type(rec.error).__name__}: {rec.error}"
        self._log.error(f"recording {rec.path} stopped: {self.error}; the node keeps running")
        self._requests.put(("finish", rec))

    def start_now(self) -> None:
        """Start a recording on the calling thread (before the node spins, so that its first
        tick is recorded); a failure is logged and reported, not raised."""
        try:
            self._start()
        except Exception as exc:  # noqa: BLE001 - reported, the node runs without a recording
            self.error = f"{type(exc).__name__}: {exc}"
            self._log.error(f"recording: {self.error}")

    # -- state (any thread) -------------------------------------------------------------------
    @property
    def recorder(self) -> Any:
        """The running recorder, or None."""
        return self._recorder

    def state(self) -> str:
        """The recording state for /diagnostics: path, messages, dropped, or the error."""
        rec = self._recorder
        if rec is None:
            if self._pending == "start":
                return "starting"
            finishing = self._finishing
            if finishing is not None:
                return f"finishing {finishing.path}"
            return "off" if self.error is None else f"error: {self.error}"
        st = rec.status
        return (f"recording {st.path}: {st.message_count} messages, {st.bytes_written} bytes, "
                f"{st.dropped} dropped")

    # -- the worker ---------------------------------------------------------------------------
    def _run(self) -> None:
        while True:
            item = self._requests.get()
            if item is None:
                return
            try:
                if item == "start":
                    self._start()
                elif item == "stop":
                    self._stop()
                else:
                    self._finish(item[1])
            except Exception as exc:  # noqa: BLE001 - reported, the node keeps running
                self.error = f"{type(exc).__name__}: {exc}"
                self._log.error(f"recording: {self.error}")
            finally:
                with self._lock:
                    if item in ("start", "stop") and self._pending == item:
                        self._pending = None

    def _start(self) -> None:
        if self._recorder is not None:
            return
        rec = self._open()
        self.error = None
        self._on_started(rec)
        with self._lock:
            self._recorder = rec
        self._log.info(f"recording to {rec.path}")
        if rec.error is not None:
            self._failed(rec)

    def _stop(self) -> None:
        with self._lock:
            rec, self._recorder = self._recorder, None
        if rec is not None:
            self._finish(rec)

    def _finish(self, rec: Any) -> None:
        self._finishing = rec
        try:
            status = rec.close()
        finally:
            self._finishing = None
        if status.error:
            self.error = status.error      # with what became of the file
            where = _where(rec)
            self._log.error(f"recording {rec.path} ended with an error: {status.error}"
                            f"{'; ' + where if where else ''}")
        else:
            self._log.info(f"recording finished: {status.path} ({status.message_count} "
                           f"messages, {status.dropped} dropped)")

    def close(self, timeout: float | None = SHUTDOWN_TIMEOUT) -> None:
        """Stop the recording (the file complete) and end the worker; waits for both."""
        with self._lock:
            self._pending = "stop"
        self._requests.put("stop")
        self._requests.put(None)
        self._worker.join(timeout)


def _where(rec: Any) -> str:
    """What became of a failed recording's file, for the log."""
    path = rec.path
    if path is None:
        return ""
    path = Path(path)
    if not path.exists():
        return f"{path} removed (it held no whole tick)"
    return f"{path} holds its whole ticks"
