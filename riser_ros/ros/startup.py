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


def riser_node() -> int:
    """Console script ``riser_node``."""
    from .node import main
    return main()


def riser_scenario() -> int:
    """Console script ``riser_scenario``."""
    from .scenario import main
    return main()


def riser() -> int:
    """Console script ``riser`` (its ``main()`` takes the signals over: :mod:`riser_ros.cli`)."""
    from ..cli import main
    return main()
