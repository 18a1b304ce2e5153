"""Test support (no tests here): riser_node as a subprocess over real DDS, and a client node.

Every node and client runs on a ROS_DOMAIN_ID from :func:`ros_domain.new_domain` (held by this
process alone, machine-wide) with localhost-only discovery, so that modules, other suites and
other programs on the machine do not see each other's topics. A node's log and recordings go to
the directory the test gives it (its ``tmp_path``), never to the system temp folder.
"""

from __future__ import annotations

import atexit
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Callable

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ros_domain import new_domain

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "riser.yaml"
#: config/riser.yaml as a structure only (conftest.PLAIN as node parameters): no VIV, no top
#: spring, dt 1 ms; for the node tests that check the structure's response, not the VIV's.
PLAIN_PARAMS = {"viv.enabled": False, "riser.top_spring": 0.0, "solver.dt": 0.001}
#: Longest wait for discovery and the first outputs of a freshly started node [s].
STARTUP_TIMEOUT = 25.0

RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def ros_env(domain: int) -> dict[str, str]:
    """Environment for the node subprocess: the domain, localhost discovery, the package."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    rest = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + rest)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def ros_value(v: Any) -> str:
    """A -p value in the ROS YAML syntax (floats keep a decimal point)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


class NodeProcess:
    """``python -m riser_ros.ros.node --ros-args --params-file CONFIG -p k:=v ...``; its
    output goes to ``workdir/<module>.log``, its recordings (unless ``recording.directory`` is
    given) to ``workdir/runs``."""

    def __init__(self, domain: int, params: dict[str, Any] | None = None, *, workdir: Path,
                 params_file: Path = CONFIG, module: str = "riser_ros.ros.node") -> None:
        cmd = [sys.executable, "-m", module, "--ros-args", "--params-file", str(params_file)]
        params = dict(params or {})
        if module == "riser_ros.ros.node":  # record, as by default, but never into the checkout
            self.runs = Path(params.setdefault("recording.directory", str(workdir / "runs")))
        for k, v in params.items():
            cmd += ["-p", f"{k}:={ros_value(v)}"]
        self._log_path = Path(workdir) / f"{module.rsplit('.', 1)[-1]}.log"
        self._log = open(self._log_path, "w+")
        self.proc = subprocess.Popen(cmd, env=ros_env(domain), cwd=REPO, stdout=self._log,
                                     stderr=subprocess.STDOUT)
        atexit.register(self._kill)

    def _kill(self) -> None:
        """Never leave a node running after the tests (it would talk on its domain)."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()

    def log(self) -> str:
        """Everything the node printed so far."""
        self._log.flush()
        return self._log_path.read_text()

    def stop(self, sig: int = signal.SIGINT, timeout: float = 5.0) -> int:
        """Send ``sig`` and wait up to ``timeout`` [s]; the exit code. A node that hangs is
        asked for every thread's stack (SIGUSR1, faulthandler in ros/startup.py), then killed,
        and the AssertionError carries its log with those stacks."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                return self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.send_signal(signal.SIGUSR1)
                time.sleep(1.0)
                self.proc.kill()
                self.proc.wait()
                raise AssertionError(f"the node did not stop within {timeout} s of signal "
                                     f"{sig}; its log and stacks:\n{self.log()}") from None
        return self.proc.returncode


class Inbox:
    """Messages received on one topic: ``items`` of (wall time [s], message)."""

    def __init__(self) -> None:
        self.items: list[tuple[float, Any]] = []

    def __call__(self, msg) -> None:
        self.items.append((time.monotonic(), msg))

    def __len__(self) -> int:
        return len(self.items)

    @property
    def last(self):
        return self.items[-1][1]

    def since(self, t: float) -> list:
        """Messages received after wall time ``t`` [s]."""
        return [m for (tr, m) in self.items if tr > t]


def diag_values(msg: DiagnosticArray) -> dict[str, str]:
    """The riser_node status of a DiagnosticArray as {key: value}."""
    return {kv.key: kv.value for kv in msg.status[0].values}


def warm_up(client: "Client", diag: Inbox, inputs: dict[str, tuple[Any, Any]],
            timeout: float = STARTUP_TIMEOUT) -> None:
    """Publish ``inputs`` ({topic: (publisher, message)}) until the node's /diagnostics (in
    ``diag``) report an age for every topic. The inputs are best effort, and a sample sent
    after the publisher has matched the node's reader but before that reader has matched the
    publisher (discovery completes on each side on its own) is dropped; once the node has
    received one sample from a publisher, both sides have matched and nothing more is lost."""
    def heard_all() -> bool:
        if not len(diag):
            return False
        d = diag_values(diag.last)
        return all(d[f"age {t} [s]"] != "never" for t in inputs)
    end = time.monotonic() + timeout
    for pub, _ in inputs.values():
        assert client.wait_for_subscriber(pub, timeout), "the node never subscribed"
    while time.monotonic() < end:
        for pub, msg in inputs.values():
            pub.publish(msg)
        if client.spin_until(heard_all, 0.5):
            return
    raise AssertionError("the node never received the inputs")


class Client:
    """A test node in its own context on ``domain``, spun by the test."""

    def __init__(self, domain: int, name: str = "riser_test_client") -> None:
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = Node(name, context=self.ctx)
        self.exe = SingleThreadedExecutor(context=self.ctx)
        self.exe.add_node(self.node)
        self._clients: dict[str, Any] = {}
        self._param_clients: dict[str, AsyncParameterClient] = {}

    def subscribe(self, msg_type, topic: str, qos: QoSProfile = RELIABLE) -> Inbox:
        inbox = Inbox()
        self.node.create_subscription(msg_type, topic, inbox, qos)
        return inbox

    def publisher(self, msg_type, topic: str):
        return self.node.create_publisher(msg_type, topic, QoSProfile(depth=10))

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.exe.spin_once(timeout_sec=0.02)

    def spin_until(self, pred: Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            self.exe.spin_once(timeout_sec=0.02)
        return pred()

    def wait_for_subscriber(self, pub, timeout: float = STARTUP_TIMEOUT) -> bool:
        return self.spin_until(lambda: pub.get_subscription_count() > 0, timeout)

    def service(self, srv_type, name: str):
        """A (cached) client of service ``name``; create early so that discovery completes."""
        if name not in self._clients:
            self._clients[name] = self.node.create_client(srv_type, name)
        return self._clients[name]

    def call(self, srv_type, name: str, request, timeout: float = 10.0, attempts: int = 4):
        """Call a service; retried, since a response can be lost while the server has not yet
        discovered this client's response reader (the service discovery race)."""
        cli = self.service(srv_type, name)
        assert self.spin_until(cli.service_is_ready, timeout), f"service {name} not available"
        for _ in range(attempts):
            fut = cli.call_async(request)
            if self.spin_until(fut.done, timeout / attempts):
                return fut.result()
            cli.remove_pending_request(fut)
        raise AssertionError(f"service {name} did not answer")

    def set_parameters(self, params: list[Parameter], node_name: str = "/riser_node",
                       timeout: float = 10.0):
        """SetParameters on ``node_name`` (rcl_interfaces/srv/SetParameters); the results."""
        pc = self._parameter_client(node_name)
        fut = pc.set_parameters(params)
        assert self.spin_until(fut.done, timeout), "set_parameters did not answer"
        return fut.result().results

    def _parameter_client(self, node_name: str) -> AsyncParameterClient:
        if node_name not in self._param_clients:
            self._param_clients[node_name] = AsyncParameterClient(self.node, node_name)
        pc = self._param_clients[node_name]
        assert pc.wait_for_services(timeout_sec=10.0), "parameter services not available"
        return pc

    def get_parameters(self, names: list[str], node_name: str = "/riser_node",
                       timeout: float = 10.0):
        pc = self._parameter_client(node_name)
        fut = pc.get_parameters(names)
        assert self.spin_until(fut.done, timeout)
        return fut.result().values

    def close(self) -> None:
        self.exe.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)
