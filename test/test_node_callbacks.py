"""Issue 20 in this process: callbacks that raise, ~/record off the executor, the pace judged
between ticks (defects 1, 7 and 8 of the issue, unit by unit).

The node runs in this process (as in test_node_nonfinite.py), spun by the test, so that a
fault can be planted in a callback and the service callbacks can be called directly: a
``~/record`` that answers before its recorder exists is seen without any timing.
"""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest
import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import SetBool

import riser_ros.ros.node as node_module
from riser_ros.ros.node import RiserNode
from test_node_harness import CONFIG, REPO, STARTUP_TIMEOUT, new_domain, ros_env

N_EL = 20


@pytest.fixture
def inproc(tmp_path):
    """A RiserNode in this process (recording off unless asked) and a probe node, one
    executor; yields (node, probe, spin_until)."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=new_domain())
    made = []

    def make(**params):
        args = ["--ros-args", "--params-file", str(CONFIG), "-p", f"solver.n_elements:={N_EL}",
                "-p", f"recording.directory:={tmp_path / 'runs'}"]
        for k, v in {"recording.enabled": False, **params}.items():
            args += ["-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}"]
        node = RiserNode(context=ctx, cli_args=args)
        probe = Node("probe", context=ctx)
        exe = SingleThreadedExecutor(context=ctx)
        exe.add_node(node)
        exe.add_node(probe)
        made.append((exe, probe, node))

        def spin_until(pred, timeout=STARTUP_TIMEOUT) -> bool:
            end = time.monotonic() + timeout
            while time.monotonic() < end:
                if pred():
                    return True
                exe.spin_once(timeout_sec=0.01)
            return pred()
        return node, probe, spin_until
    yield make
    for exe, probe, node in made:
        exe.shutdown()
        probe.destroy_node()
        node.destroy_node()
    rclpy.try_shutdown(context=ctx)


def test_an_exception_in_the_tick_is_counted_and_the_node_ticks_on(inproc):
    """A tick that raises (anything but the solver's own, handled, faults) used to end the
    spin; now it is logged, counted under 'timer' and the next ticks run."""
    node, _, spin_until = inproc()
    sim = node.simulator
    real_step, raised = sim.step, []

    def step_once_wrong(n):
        if not raised:
            raised.append(sim.time)
            raise RuntimeError("planted fault")
        real_step(n)
    sim.step = step_once_wrong
    assert spin_until(lambda: raised and sim.time > raised[0] + 0.2)
    assert node.callback_faults.total["timer"] == 1
    assert "planted fault" in node.callback_faults.last


def test_an_exception_in_a_subscription_is_counted_and_the_input_path_runs_on(inproc):
    """An input callback that raises something other than the core's refusals (here a
    KeyError planted in the simulator) is counted under 'subscription'; the next input is
    applied."""
    node, probe, spin_until = inproc()
    sim = node.simulator
    real_set, calls = sim.set_current, []

    def set_current_wrong(*a, **k):
        calls.append(1)
        if len(calls) == 1:
            raise KeyError("planted")
        return real_set(*a, **k)
    sim.set_current = set_current_wrong
    pub = probe.create_publisher(Vector3Stamped, "current", 10)
    msg = Vector3Stamped()
    msg.vector.x = 0.6
    assert spin_until(lambda: pub.get_subscription_count() > 0)

    def sent_until(pred):
        for _ in range(200):
            pub.publish(msg)
            if spin_until(pred, 0.05):
                return True
        return False
    assert sent_until(lambda: len(calls) >= 2)
    assert node.callback_faults.total["subscription"] == 1
    assert abs(sim.current[:, 0].max() - 0.6) < 1e-12


def test_the_spin_loop_counts_what_escapes_a_callback_and_spins_on(tmp_path):
    """A callback the node did not guard (as rclpy's own parameter service was): the spin
    loop of the executables logs and counts it under 'executor' and spins on."""
    script = tmp_path / "spin_faults.py"
    script.write_text(
        "import rclpy\n"
        "from rclpy.node import Node\n"
        "from riser_ros.ros import shutdown\n"
        "class Faults:\n"                       # what the spin loop asks of the node
        "    def __init__(self):\n"
        "        self.total = {'executor': 0}\n"
        "    def record(self, kind, exc, where=''):\n"
        "        self.total[kind] += 1\n"
        "stop = shutdown.init()\n"
        "node = Node('spin_faults')\n"
        "node.callback_faults = Faults()\n"
        "calls = []\n"
        "def tick():\n"
        "    calls.append(1)\n"
        "    if len(calls) <= 3:\n"
        "        raise ZeroDivisionError('planted')\n"
        "    rclpy.try_shutdown()\n"
        "node.create_timer(0.01, tick)\n"
        "code = shutdown.spin(node, stop)\n"
        "print('RESULT', code, len(calls), node.callback_faults.total['executor'])\n"
        "shutdown.finish(node)\n")
    res = subprocess.run([sys.executable, str(script)], env=ros_env(new_domain()), cwd=REPO,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert "RESULT 0 4 3" in res.stdout, (res.stdout, res.stderr)


def test_record_answers_at_once_while_the_recorder_starts_and_stops(inproc, monkeypatch,
                                                                    tmp_path):
    """~/record started the recorder (a child process: 0.4 to 2.5 s) in the service callback,
    so the executor did nothing else meanwhile. Now the callback queues the request and
    answers 'starting' before the recorder exists, and 'stopping' before it has finished;
    the outcome shows in /diagnostics' recording state."""
    release, opened = threading.Event(), threading.Event()
    close_release, closed = threading.Event(), threading.Event()
    real_open = node_module.open_run_recorder

    def slow_open(*args, **kwargs):
        release.wait(5.0)
        rec = real_open(*args, **kwargs)
        real_close = rec.close

        def slow_close(*a, **k):
            close_release.wait(5.0)
            status = real_close(*a, **k)
            closed.set()
            return status
        rec.close = slow_close
        opened.set()
        return rec
    monkeypatch.setattr(node_module, "open_run_recorder", slow_open)
    node, _, spin_until = inproc(**{"recording.writer": "thread"})
    response = node._srv_record(SetBool.Request(data=True), SetBool.Response())
    assert not opened.is_set(), "the service waited for the recorder"
    assert response.success and response.message.startswith("starting")
    again = node._srv_record(SetBool.Request(data=True), SetBool.Response())
    assert not again.success and "already starting" in again.message
    release.set()
    assert spin_until(lambda: node._recording.state().startswith("recording "))
    response = node._srv_record(SetBool.Request(data=False), SetBool.Response())
    assert not closed.is_set(), "the service waited for the recording to finish"
    assert response.success and response.message.startswith("stopping")
    close_release.set()
    assert spin_until(lambda: closed.is_set() and node._recording.state() == "off")
    assert len(list((tmp_path / "runs").glob("*/metadata.yaml"))) == 1   # finished


def test_the_pace_is_judged_between_tick_starts():
    """PaceWindow: periods without a tick judge nothing; a window between ticks gives the
    simulated time over the wall time of those ticks; a node with no tick for longer than
    the stall time is judged up to now (a stall still shows)."""
    from riser_ros.ros.diagnostics import PaceWindow
    w = PaceWindow()
    assert w.take(0.0, 0.0, 1.0) is None
    w.tick(10.0, 5.0)
    assert w.take(10.01, 5.0, 1.0) is None           # one tick: no span yet
    w.tick(10.1, 5.1)
    assert w.take(10.12, 5.1, 1.0) == pytest.approx(1.0)
    assert w.take(10.13, 5.1, 1.0) is None           # no tick since: not judged
    w.tick(10.2, 5.15)
    assert w.take(10.21, 5.15, 1.0) == pytest.approx(0.5)
    assert w.take(12.2, 5.15, 1.0) == pytest.approx(0.0)   # stalled 2 s: judged to now
    w.restart()
    assert w.take(13.0, 6.0, 1.0) is None
