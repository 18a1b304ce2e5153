"""How riser_node and riser_scenario meet SIGINT and SIGTERM, whenever they come.

=====================================  =======================================  ============
a signal arrives ...                   what happens                             exit status
=====================================  =======================================  ============
while Python imports                   :mod:`.startup` ends the process at      128 + signal
                                       once, no traceback (nothing was done)    (130, 143)
while ``main()`` builds the node       the build is abandoned at once           128 + signal
                                       (:class:`StartAborted`; nothing was
                                       recorded: the recording begins once the
                                       node is built)
between the build and the spin         remembered (:class:`StopRequest`); the   128 + signal
                                       node is shut down as below at once
while the node spins                   rclpy's handlers end the spin; the node  0
                                       is shut down
once shutdown has begun (a second      ignored: nothing cuts finishing the      unchanged
Ctrl-C from a terminal and make, or    recording short
launch forwarding one, a SIGTERM)
=====================================  =======================================  ============

So 0 means the executable ran and stopped cleanly, 128 + signal that it was stopped before it
ran (``ros2 run`` and launch report the child's status), 1 a bad configuration.
"""

from __future__ import annotations

import signal
import sys
from contextlib import contextmanager

import rclpy
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions, install_signal_handlers

from . import heap_freeze

#: The signals that stop an executable.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _ignore(signum: int, frame) -> None:
    """A Python-level handler that does nothing. While rclpy can still restore its saved
    handlers (until its shutdown), this rather than SIG_IGN: a signal caught at the C level
    and then dispatched to SIG_IGN prints "Signal 2 ignored due to race condition"."""


class StartAborted(Exception):
    """A signal came while the executable was being built (:meth:`StopRequest.building`)."""


class StopRequest:
    """The first SIGINT or SIGTERM from :func:`init` on. Its handler stays the Python-level
    one under rclpy's (which chain to it): it never raises once the node is built, so a signal
    never cuts a callback in half; rclpy's handler shuts the context down and the spin ends
    between callbacks. While the node is being built (:meth:`building`) it raises
    :class:`StartAborted`, so that a long build (the step kernel loading, a loaded machine)
    never holds the signal."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._building = False
        for sig in STOP_SIGNALS:
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum: int, frame) -> None:
        if self.signum is None:
            self.signum = signum
        if self._building:
            raise StartAborted(signal.Signals(signum).name)

    @contextmanager
    def building(self):
        """The with-block builds the node (and begins nothing that must be finished): a
        signal in it (or before it) abandons it with :class:`StartAborted`. (A signal handled
        where Python swallows exceptions, e.g. in logging's fork hooks while a child process
        is started, is not lost: the block's end raises it, and it is not printed.)"""
        if self.signum is not None:
            raise StartAborted(signal.Signals(self.signum).name)
        hook = sys.unraisablehook

        def quiet(unraisable) -> None:
            if not isinstance(unraisable.exc_value, StartAborted):
                hook(unraisable)

        sys.unraisablehook = quiet
        self._building = True
        try:
            yield
        finally:
            self._building = False
            sys.unraisablehook = hook
        if self.signum is not None:
            raise StartAborted(signal.Signals(self.signum).name)

    @property
    def exit_status(self) -> int:
        """128 + the signal's number [-] (130 for SIGINT); 0 if none came."""
        return 0 if self.signum is None else 128 + self.signum


def init(args=None) -> StopRequest:
    """``rclpy.init(args)`` with SIGINT and SIGTERM only noted in a :class:`StopRequest` (rclpy
    installs its handlers in :func:`install_rclpy_handlers`), so that a signal while the node
    is built never leaves it half-built."""
    stop = StopRequest()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    return stop


def install_rclpy_handlers() -> None:
    """rclpy's SIGINT and SIGTERM handlers, on top of the :class:`StopRequest`'s: from now on a
    signal shuts the rclpy context down, which ends a spin."""
    install_signal_handlers(SignalHandlerOptions.ALL)


#: Longest wait of one spin_once [s]: a shutdown is noticed within it.
SPIN_TIMEOUT = 0.25


def spin(node: Node, stop: StopRequest, executor: Executor | None = None) -> int:
    """Spin ``node`` (with ``executor``, default rclpy's) until SIGINT, SIGTERM or an external
    shutdown; the exit status: 0, or 128 + signal if one came while the node was built (then it
    is not spun at all)."""
    install_rclpy_handlers()
    if stop.signum is not None:
        return stop.exit_status
    executor = executor or rclpy.get_global_executor()
    heap_freeze.settle()   # no full garbage collection inside a tick later
    try:
        # rclpy.spin(node, executor) but with a bounded wait: Jazzy's EventsExecutor returns
        # from spin_once only with a timeout (without one it blocks past the shutdown)
        executor.add_node(node)
        while node.context.ok():
            try:
                executor.spin_once(timeout_sec=SPIN_TIMEOUT)
            except (KeyboardInterrupt, ExternalShutdownException):
                raise
            except Exception as exc:  # noqa: BLE001 - no callback may end the node
                if not node.context.ok():
                    break   # a signal shut the context down in the middle of a callback
                _fault(node, exc)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        try:
            executor.remove_node(node)
        except Exception:  # noqa: BLE001 - the node is destroyed next in any case
            pass
    return 0


def _fault(node: Node, exc: Exception) -> None:
    """An exception that escaped a callback (rclpy's own, or one not guarded): counted
    under ``executor`` in the node's :class:`~.callback_faults.CallbackFaults` if it has
    them, logged; the spin goes on."""
    faults = getattr(node, "callback_faults", None)
    if faults is not None:
        faults.record("executor", exc)
    else:
        node.get_logger().error(f"callback error: {type(exc).__name__}: {exc}; spinning on",
                                throttle_duration_sec=2.0)


def ignore_signals() -> None:
    """From now on SIGINT and SIGTERM do nothing (rclpy's handlers are replaced too)."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, _ignore)


def finish(node: Node | None) -> None:
    """Destroy ``node`` (a node finishes its recording there) and shut rclpy down, with every
    further SIGINT or SIGTERM ignored from the first line on."""
    ignore_signals()
    if node is not None:
        node.destroy_node()
    rclpy.try_shutdown()
    # SIG_IGN at last: Python's finalization, after main() returns, resets a signal that has a
    # Python-level handler to SIG_DFL (a late signal would then kill the process: status -2),
    # but leaves an ignored one ignored
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
