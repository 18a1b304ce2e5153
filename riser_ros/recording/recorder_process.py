"""A run recorder in a child process: encoding and writing off the run's process.

:class:`RecorderProcess` offers the write API of :class:`~.run_recorder.RunRecorder` and
carries every call out in a RunRecorder of its own child process
(``python -m riser_ros.recording.recorder_process``), so the CDR encoding, the MCAP records,
the zstd chunks and the file I/O take the other core, not the solver's. The calls keep their
order; each is pickled in the caller (so the caller may reuse its arrays at once) and a sender
thread hands them over (polling every 20 ms) through the child's stdin; the child reports its
:class:`~.status.RecorderStatus` back on its stdout (about every 250 ms, and at the end).

The child runs in a session of its own and ignores SIGINT and SIGTERM: a Ctrl-C in a terminal
reaches the run, which closes the recording, never the child first. When the run's process
ends in any way (``close``, an exception, SIGKILL) the child reads the end of its input and
finishes the file (summary, indexes, metadata.yaml). A child that fails or dies shows in
``status.error``; the caller is never raised into. Calls offered while more than
``queue_size`` of them wait unsent, or (``max_unsent``) while the oldest unsent one has waited
longer than ``max_unsent`` seconds, are dropped and counted (in messages).

What a SIGKILL of the run loses: only the calls not yet written into the child's input pipe.
The pipe is made as large as the system allows (``/proc/sys/fs/pipe-max-size``, 1 MiB by
default: 2 s of a 100-element node at 50 Hz), the sender writes each call as soon as the pipe
has room (never more than one call in hand), and the node gives ``max_unsent`` = 1 s
(:data:`NODE_MAX_UNSENT`): so a node killed while its recording process lags (a loaded
machine, the child still importing) loses at most the last second of calls. (Before, a child
whose status report hit the dead parent's closed pipe stopped reading its input there and
finished the file without what the pipe still held: under load, every sample.)

``recording.writer: process`` makes ``riser sim`` and the node record this way; ``thread``
keeps the writer thread of :class:`~.recorder.Recorder` in the run's process; ``auto`` (the
default) is process for the node and thread for ``riser sim``: a solver stepping 100 times
faster than real time outruns a child that must also start up (about 0.45 s) and write five
messages per sample in Python (measured: a 60 s run records at 0.40 x the speed of no
recording in a child, 0.66 x with the thread).

Over 400 lines on purpose: the parent's sender and the child's loop are the two ends of one
pipe protocol, kept side by side.
"""

from __future__ import annotations

import fcntl
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import threading
import time
from collections import deque
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from ..model.config import Config
from .run_format import SOURCE_OFFLINE
from .output_messages import messages_of_outputs
from .run_recorder import SIM_EPOCH_NS, RunRecorder, run_name
from .status import RecorderStatus

__all__ = ["RecorderProcess", "open_run_recorder"]

_LENGTH = struct.Struct("<Q")
_CALLS = frozenset({"write_serialized", "write_elevations", "write_outputs",
                    "write_output_block", "write_clock", "write_profile", "write_current",
                    "write_vessel_offset", "write_scalar", "count_fatigue", "write_encoded"})
_STATUS_EVERY = 0.25     # child: seconds between two status reports [s] (diagnostics: 1 Hz)
_HEADROOM = 1024         # child: room in its writer's queue above queue_size for one call [-]
#: parent sender: its poll of the queue [s] (a call is not handed over at once: waking the
#: sender for each call cost the node a thread switch per call, ~1 ms of its tick under load)
_IDLE = 0.02
#: What the node gives as ``max_unsent`` [s]: the most of its calls a SIGKILL may lose.
NODE_MAX_UNSENT = 1.0
_PIPE_MAX = Path("/proc/sys/fs/pipe-max-size")


class RecordingProcessError(RuntimeError):
    """The recording child failed or exited early (its message says how)."""


def _write_frame(stream: BinaryIO, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)


def _read_frame(stream: BinaryIO) -> Any | None:
    head = stream.read(_LENGTH.size)
    if len(head) < _LENGTH.size:
        return None
    (size,) = _LENGTH.unpack(head)
    data = stream.read(size)
    if len(data) < size:
        return None
    return pickle.loads(data)


def _messages_in(method: str, args: tuple, kwargs: dict) -> int:
    """How many messages a call records (for the drop count) [-]."""
    if method == "write_outputs":
        return messages_of_outputs(kwargs.get("sim_time_ns") is not None,
                                   kwargs.get("fatigue") is not None,
                                   kwargs.get("viv_state") is not None)
    if method == "write_output_block":     # (the fatigue updates it may add not counted)
        viv = sum(v is not None for v in kwargs.get("viv_state") or ())
        return len(args[0]) * messages_of_outputs(kwargs.get("sim_time_ns") is not None,
                                                  False) + viv
    if method == "write_encoded":
        return len(args[1])
    return 0 if method == "count_fatigue" else 1


class RecorderProcess:
    """A :class:`~.run_recorder.RunRecorder` in a child process (see the module docstring).

    Takes RunRecorder's arguments; ``name`` is chosen (and its directory reserved) here, so
    ``name``, ``path`` and ``directory`` are known at once. queue_size: calls that may wait
    unsent before further ones are dropped [calls]; max_unsent: the longest the oldest unsent
    call may wait before further ones are dropped [s] (None: no limit; the node's:
    :data:`NODE_MAX_UNSENT`); child: a recording process already started with this module's
    command and pipes (riser_node starts one with the executable), taken if it still runs.
    """

    def __init__(self, config: Config, elevation: np.ndarray, name: str | None = None,
                 directory: str | Path | None = None, namespace: str = "/",
                 source: str = SOURCE_OFFLINE, frame_id: str = "riser",
                 chunk_size: int | None = None, queue_size: int = 4096,
                 overwrite: bool = False, sim_epoch_ns: int = SIM_EPOCH_NS,
                 max_file_size: int | None = None, max_duration: float | None = None,
                 max_unsent: float | None = None,
                 child: subprocess.Popen | None = None) -> None:
        directory = Path(directory or config.recording.directory)
        self.name = name or run_name(directory=directory)
        self.namespace = namespace if namespace.endswith("/") else namespace + "/"
        self._dir = directory / self.name
        self._frame_id = frame_id
        self._queue_size = int(queue_size)
        self._max_unsent = max_unsent
        self._out: deque[tuple[bytes, float]] = deque()   # (framed call, when offered [s])
        self._closing = False
        self._dropped = 0
        self._offered = 0        # calls queued here [calls]
        self._handed = 0         # calls written to the child's input [calls]
        self._error: str | None = None
        self._files = [f"{self.name}_0.mcap"]
        self._status = RecorderStatus(path=self._dir / self._files[0], is_open=True,
                                      message_count=0, bytes_written=0, dropped=0, queued=0,
                                      error=None)
        root = str(Path(__file__).resolve().parent.parent.parent)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]),
            # one BLAS thread: idle OpenBLAS threads spin and would take the run's core
            OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
        if child is not None and child.poll() is None:
            self._proc = child    # started before (its imports done meanwhile): the same child
        else:
            self._proc = subprocess.Popen([sys.executable, "-m", __name__],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          env=env, start_new_session=True)
        _enlarge_pipe(self._proc.stdin)
        self._put(("open", (config, np.asarray(elevation, float)), dict(
            name=self.name, directory=str(directory), namespace=namespace, source=source,
            frame_id=frame_id, chunk_size=chunk_size, queue_size=queue_size,
            overwrite=overwrite, sim_epoch_ns=sim_epoch_ns, max_file_size=max_file_size,
            max_duration=max_duration)))
        self._sender = threading.Thread(target=self._send, name=f"riser-recorder-send-{self.name}")
        self._reader = threading.Thread(target=self._receive, daemon=True,
                                        name=f"riser-recorder-status-{self.name}")
        self._sender.start()
        self._reader.start()

    # ------------------------------------------------------------------ the RunRecorder API
    @property
    def frame_id(self) -> str:
        """The marker's frame."""
        return self._frame_id

    @frame_id.setter
    def frame_id(self, value: str) -> None:
        if value != self._frame_id:
            self._frame_id = value
            self._put(("set", "frame_id", value))

    def topic(self, name: str) -> str:
        """The recorded (fully qualified) name of a topic."""
        return name if name.startswith("/") else self.namespace + name

    @property
    def path(self) -> Path:
        """The first .mcap file, ``<name>_0.mcap``."""
        return self._dir / self._files[0]

    @property
    def directory(self) -> Path:
        """The run directory."""
        return self._dir

    @property
    def paths(self) -> list[Path]:
        """The .mcap files written so far, in order."""
        return [self._dir / f for f in list(self._files)]

    @property
    def error(self) -> BaseException | None:
        """What stopped the recording (the child's error, or its early exit), or None."""
        text = self._error or self._status.error
        return None if text is None else RecordingProcessError(text)

    @property
    def status(self) -> RecorderStatus:
        """The child's last report, with the calls still waiting here and those dropped."""
        st = self._status
        err = self._error or st.error
        return RecorderStatus(path=st.path, is_open=st.is_open and not self._closing and err is None,
                              message_count=st.message_count, bytes_written=st.bytes_written,
                              dropped=st.dropped + self._dropped,
                              queued=st.queued + len(self._out), error=err)

    def __getattr__(self, method: str):
        if method not in _CALLS:
            raise AttributeError(method)

        def call(*args, **kwargs) -> bool:
            return self._put(("call", method, args, kwargs),
                             _messages_in(method, args, kwargs))
        call.__doc__ = getattr(RunRecorder, method).__doc__
        return call

    def close(self, timeout: float | None = None) -> RecorderStatus:
        """Hand over what waits, let the child finish the file (and metadata.yaml) and wait up
        to ``timeout`` [s] (None: until done). Idempotent; safe from a signal handler."""
        self._closing = True
        if threading.current_thread() is not self._sender:
            self._sender.join(timeout)
            # the child's final report says the file is finished: no need to wait for its exit
            self._reader.join(None if timeout is None else max(0.0, timeout))
        return self.status

    def __enter__(self) -> RecorderProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ caller side
    def _put(self, item: tuple, messages: int = 0) -> bool:
        now = time.monotonic()
        out = self._out
        if (self._closing or self._error is not None or len(out) >= self._queue_size
                or (self._max_unsent is not None and out
                    and now - out[0][1] > self._max_unsent)):
            self._dropped += messages
            return False
        data = pickle.dumps(item, protocol=pickle.HIGHEST_PROTOCOL)
        out.append((_LENGTH.pack(len(data)) + data, now))
        self._offered += 1
        return True

    @property
    def pending(self) -> int:
        """Calls accepted but not yet handed to the child [calls] (0: a SIGKILL of this
        process now loses nothing: the child has it all)."""
        return 0 if self._error is not None else self._offered - self._handed

    # ------------------------------------------------------------------ sender thread
    def _send(self) -> None:
        """Write the calls into the child's input in order, each as soon as the pipe has room
        (non-blocking writes: at most one call is in hand here, the rest wait in the queue,
        where the age limit applies)."""
        main = threading.main_thread()
        stdin = self._proc.stdin
        assert stdin is not None
        fd = stdin.fileno()
        os.set_blocking(fd, False)
        pending = memoryview(b"")
        try:
            while True:
                if not pending:
                    if self._out:
                        pending = memoryview(self._out.popleft()[0])
                    elif self._closing or not main.is_alive():
                        break
                    else:
                        # the next calls, close() (maybe from a signal handler, so it takes
                        # no lock) and the main thread's end are seen within _IDLE
                        time.sleep(_IDLE)
                        continue
                try:
                    n = os.write(fd, pending)
                except BlockingIOError:
                    select.select([], [fd], [], _IDLE)   # the child reads: room again
                    continue
                pending = pending[n:]
                if not pending:
                    self._handed += 1
            os.set_blocking(fd, True)
            _write_frame(stdin, ("close",))
            stdin.flush()
        except (OSError, ValueError) as exc:     # the child is gone: say so, drop the rest
            code = self._proc.poll()
            self._error = self._error or (f"recording process exited (code {code})"
                                          if code is not None else f"{type(exc).__name__}: {exc}")
            self._out.clear()
        finally:
            try:
                stdin.close()
            except OSError:
                pass

    # ------------------------------------------------------------------ status thread
    def _receive(self) -> None:
        stdout = self._proc.stdout
        assert stdout is not None
        final = False
        while True:
            try:
                frame = _read_frame(stdout)
            except (OSError, pickle.UnpicklingError, EOFError):
                frame = None
            if frame is None:
                break
            self._status, files, final = frame
            self._files = files
            if final:
                return    # the file is finished (the child exits on its own)
        code = self._proc.wait()
        if self._error is None:
            self._error = f"recording process exited (code {code}) before finishing the file"


def _enlarge_pipe(stream: BinaryIO) -> None:
    """Make the pipe behind ``stream`` as large as the system allows (what it holds survives
    a SIGKILL of the writer: the reader still reads it)."""
    try:
        size = int(_PIPE_MAX.read_text())
        fcntl.fcntl(stream.fileno(), fcntl.F_SETPIPE_SZ, size)
    except (OSError, ValueError, AttributeError):
        pass   # the default pipe (64 KiB) then


def open_run_recorder(config: Config, elevation: np.ndarray, auto: str = "process",
                      max_unsent: float | None = None, child: subprocess.Popen | None = None,
                      **kwargs) -> RunRecorder | RecorderProcess:
    """The run recorder ``recording.writer`` asks for: a :class:`RecorderProcess` (process,
    with ``max_unsent`` and ``child``) or a :class:`~.run_recorder.RunRecorder` (thread);
    ``auto`` is what "auto" means for the caller. Same arguments, same API."""
    writer = config.recording.writer
    writer = auto if writer == "auto" else writer
    if writer == "process":
        return RecorderProcess(config, elevation, max_unsent=max_unsent, child=child, **kwargs)
    return RunRecorder(config, elevation, **kwargs)


# ---------------------------------------------------------------------- the child
def _report(out: BinaryIO, rec: RunRecorder | None, final: bool, error: str | None) -> None:
    """Status to the run (which may be gone: a report it cannot read changes nothing)."""
    try:
        _send_report(out, rec, final, error)
    except (OSError, ValueError):
        pass   # the run's end of the pipe is closed (it died): go on reading its input


def _send_report(out: BinaryIO, rec: RunRecorder | None, final: bool,
                 error: str | None) -> None:
    if rec is None:
        status = RecorderStatus(None, False, 0, 0, 0, 0, error)
        files: list[str] = []
    else:
        status = rec.status
        if error is not None and status.error is None:
            status = RecorderStatus(status.path, False, status.message_count,
                                    status.bytes_written, status.dropped, status.queued, error)
        files = [p.name for p in rec.paths]
    try:
        _write_frame(out, (status, files, final))
        out.flush()
    except (BrokenPipeError, ValueError):
        # the run is gone (killed before this child had even started): nobody reads the
        # status, but the calls already handed over are still recorded and the file finished
        pass


def _serve(inp: BinaryIO, out: BinaryIO) -> None:
    """Carry out the calls read from ``inp`` in a RunRecorder; report on ``out``."""
    rec = None
    error = None
    try:
        frame = _read_frame(inp)
        if frame is None or frame[0] != "open":
            return
        (config, elevation), kwargs = frame[1], frame[2]
        limit = int(kwargs.get("queue_size") or 4096)
        kwargs["queue_size"] = limit + _HEADROOM
        rec = RunRecorder(config, elevation, **kwargs)
        _report(out, rec, False, None)
        last = time.monotonic()
        while (frame := _read_frame(inp)) is not None and frame[0] != "close":
            # a full writer queue holds the input back (the pipe fills, the run drops and
            # counts) rather than drop here what the run was told is recorded
            while rec.recorder.queued >= limit and rec.recorder.is_open:
                time.sleep(0.001)
            if frame[0] == "set":
                setattr(rec, frame[1], frame[2])
            elif frame[0] == "call" and frame[1] in _CALLS:
                getattr(rec, frame[1])(*frame[2], **frame[3])
            now = time.monotonic()
            if now - last >= _STATUS_EVERY:
                last = now
                _report(out, rec, False, None)
    except BaseException as exc:  # noqa: BLE001 - reported to the run; the file is finished
        error = f"recording process: {type(exc).__name__}: {exc}"
    finally:
        if rec is not None:
            rec.close()
        _report(out, rec, True, error)


def main() -> None:
    """The child: ignore the terminal's signals, serve stdin until its end."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _serve(sys.stdin.buffer, sys.stdout.buffer)
    os._exit(0)   # the file is finished and reported: Python's finalization would only delay


if __name__ == "__main__":
    main()
