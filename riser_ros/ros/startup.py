"""Start-up of the ROS executables: a Ctrl-C while Python imports ends the process quietly.

The console scripts ``riser_node``, ``riser_scenario`` and ``riser`` enter here (setup.py; this
module imports nothing of ROS, so ``riser`` still runs without it), and
``python -m riser_ros.ros.node`` / ``.scenario`` / ``.demo`` import this module before anything
else. Importing it is the point: the first thing it does is make SIGINT and SIGTERM end the
process at once with status 128 + signal (130 for Ctrl-C, 143 for SIGTERM) and no traceback,
while Python imports rclpy, NumPy, SciPy and the package (about a second, during which Python's
default handler would print a KeyboardInterrupt traceback of 10 to 90 lines). Nothing has been
done yet then, so there is nothing to finish. Each executable's ``main()`` then takes the
signals over (:mod:`.shutdown`). Only an executable imports this module: a library import of
the package never changes its signal handlers.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import sys
from typing import NoReturn


#: Exit status of a process stopped while it starts up; None: 128 + the signal's number.
#: (``make run``'s demo sets 0: Ctrl-C is how it is stopped, at any moment.)
early_exit_status: int | None = None


def _exit_at_once(signum: int, frame) -> None:
    os._exit(128 + signum if early_exit_status is None else early_exit_status)


for _sig in (signal.SIGINT, signal.SIGTERM):
    signal.signal(_sig, _exit_at_once)
# SIGUSR1 prints every thread's stack to stderr (what a hung executable is doing), and goes on
faulthandler.register(signal.SIGUSR1, all_threads=True)
# a parent may start us with both blocked (the demo does, so that a Ctrl-C inside Python's own
# start-up, before this line, waits here instead of printing Python's traceback): take them now
signal.pthread_sigmask(signal.SIG_UNBLOCK, (signal.SIGINT, signal.SIGTERM))


#: riser_node's recording process, started with the executable (:func:`prestart_recorder`).
recorder_child = None


def prestart_recorder() -> None:
    """Start riser_node's recording process (``python -m
    riser_ros.recording.recorder_process``, as :class:`RecorderProcess` would) now, so that
    its imports (0.5 s, several on a loaded machine) run beside the node's own instead of
    after them: the node's first recording adopts it (:func:`take_recorder_child`), and a
    node stopped just after it started need not wait for them to finish its file. Unused (no
    recording), it ends at the node's exit, at the end of its input."""
    global recorder_child
    import subprocess
    import sys
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]),
        OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    try:
        recorder_child = subprocess.Popen(
            [sys.executable, "-m", "riser_ros.recording.recorder_process"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, start_new_session=True)
    except OSError:
        recorder_child = None


def take_recorder_child():
    """The pre-started recording process, once (None if there is none or it was taken)."""
    global recorder_child
    child, recorder_child = recorder_child, None
    return child


def exit_now(status: int) -> NoReturn:
    """End the executable with ``status`` at once: stdout and stderr flushed, Python's own
    finalization skipped. That takes 0.5 to 1 s with rclpy, Numba and SciPy loaded (module
    teardown, garbage collection), and there is nothing left for it to do: ``main()`` has
    finished the recording and shut rclpy down."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(status)


def riser_node() -> int:
    """Console script ``riser_node``."""
    prestart_recorder()
    from .node import main
    exit_now(main())


def riser_scenario() -> int:
    """Console script ``riser_scenario``."""
    from .scenario import main
    exit_now(main())


def riser() -> int:
    """Console script ``riser`` (its ``main()`` takes the signals over: :mod:`riser_ros.cli`)."""
    from ..cli import main
    exit_now(main())
