"""The live view (issue 23): riser sim --live, riser replay --live and riser_node with
live.enabled serve the recorded topics over the Foxglove WebSocket protocol.

A real client (``websockets``, test/foxglove_client.py) connects as the Foxglove app does; what
it gets is held to the recording of the same run, read by mcap's own reader: the advertised
channels are the recorded ones with the recorded schema texts, and every message received is
a recorded one, bit for bit, at its recorded log time, with none missing in between. The
payloads decode with mcap_ros2's decoder built from the advertised schema alone, and the
decoded node elevations are the uniform mesh z_i = i L / N_el (to 1e-12 m, round-off of the
mesh). Nothing listens beyond 127.0.0.1 by default (/proc/net/tcp). The node keeps its
real-time factor >= 0.99 with two clients, and a client that vanishes or sends garbage
reaches nothing in it (no input recorded, none rejected, no reset).
"""

from __future__ import annotations

import json
import math
import os
import re
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from riser_ros.model import Riser, load_config
from foxglove_client import (LiveClient, check_advertised, check_received_as_recorded,
                             decoders, listening_addresses, recorded_messages)

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "config" / "riser.yaml"
N_EL = 20
LENGTH = load_config(CONFIG).riser.length     # [m]
SMALL = ["--set", f"solver.n_elements={N_EL}", "--set", "solver.dt=0.002"]
URL = re.compile(r"live (?:view )?on (ws://127\.0\.0\.1:(\d+))")
#: ROS packages refused in the riser sim --live process (as test_layers_without_ros.py).
BLOCKED = ("rclpy", "std_msgs", "geometry_msgs", "visualization_msgs", "rosgraph_msgs",
           "diagnostic_msgs", "builtin_interfaces", "rcl_interfaces", "std_srvs",
           "ament_index_python", "mcap_ros2", "rosidl_runtime_py")
NO_ROS_CLI = r"""
import json, sys
BLOCKED = set(json.loads(sys.argv[1]))
class Refuse:
    def find_spec(self, name, path=None, target=None):
        top = name.partition(".")[0]
        if top in BLOCKED or top.startswith("rosidl_"):
            raise ImportError(f"{name} is blocked")
sys.meta_path.insert(0, Refuse())
from riser_ros.cli import main
code = main(sys.argv[2:])
loaded = sorted({m.partition(".")[0] for m in sys.modules} & BLOCKED)
print("blocked loaded:", loaded, file=sys.stderr)
sys.exit(code)
"""


def check_elevations(client: LiveClient, n_el: int) -> None:
    """The latched node_elevations, decoded from the advertised schema: z_i = i L / n_el."""
    dec = decoders(client)["/node_elevations"]
    got = [m for m in client.messages if m[0] == "/node_elevations"]
    assert got, "node_elevations never came (latched: sent on subscription)"
    msg = dec(got[-1][2])
    assert [(d.label, d.size) for d in msg.layout.dim] == [("node", n_el + 1)]
    np.testing.assert_allclose(msg.data, np.arange(n_el + 1) * LENGTH / n_el, rtol=0,
                               atol=1e-12)


def check_server_info(client: LiveClient) -> None:
    """The server speaks foxglove.sdk.v1 and offers only its time: no client publishing,
    services, parameters or connection graph."""
    assert client.subprotocol == "foxglove.sdk.v1"
    assert client.server_info is not None
    assert client.server_info["capabilities"] == ["time"], client.server_info


# -- riser sim --live ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def sim_live(tmp_path_factory):
    """riser sim --live in a process that refuses every ROS import, with a client on it from
    the moment it listens until the run ends; (client, recording, stderr)."""
    work = tmp_path_factory.mktemp("sim_live")
    argv = ["sim", str(CONFIG), *SMALL, "--duration", "6", "--current", "0.6@0",
            "--current", "0.9,20@3", "--flow", "0.0001@4", "--sample-rate", "25",
            "--set", "fatigue.publish_rate=5.0", "--set", "live.port=0", "--live",
            "--realtime-factor", "2", "--quiet", "--record", "--name", "live",
            "--directory", str(work)]
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    env.pop("AMENT_PREFIX_PATH", None)
    proc = subprocess.Popen([sys.executable, "-c", NO_ROS_CLI, json.dumps(BLOCKED), *argv],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=work)
    try:
        line = proc.stderr.readline()
        m = URL.search(line)
        assert m, f"no address printed: {line!r}"
        port = int(m.group(2))
        addresses = listening_addresses(port)
        client = LiveClient(m.group(1))
        assert client.closed.wait(120), "the live server never closed"
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "blocked loaded: []" in err, err
    return client, work / "live" / "live_0.mcap", addresses


def test_sim_live_listens_on_localhost_only(sim_live):
    client, _, addresses = sim_live
    assert addresses == ["127.0.0.1"]
    check_server_info(client)


def test_sim_live_advertises_every_recorded_topic_with_its_schema(sim_live):
    client, path, _ = sim_live
    schemas, _ = recorded_messages(path)
    check_advertised(client, schemas)
    assert {"/displacements", "/fatigue", "/riser_marker", "/clock", "/current",
            "/node_elevations"} <= set(schemas)


def test_sim_live_serves_the_recording_bit_for_bit(sim_live):
    client, path, _ = sim_live
    _, recorded = recorded_messages(path)
    n = check_received_as_recorded(client.messages, recorded)
    topics = {m[0] for m in client.messages}
    assert {"/displacements", "/bending_moments", "/tension", "/riser_marker", "/clock",
            "/fatigue", "/node_elevations"} <= topics, topics
    # the inputs of t = 3 s and 4 s come after any plausible connection delay
    assert {"/current", "/flow_rate"} <= topics, topics
    assert n > 200
    check_elevations(client, N_EL)
    dec = decoders(client)
    for topic, log_time, data, _ in client.messages:
        msg = dec[topic](data)
        if topic == "/clock":     # offline: log time = simulated time from epoch 0
            assert msg.clock.sec * 1_000_000_000 + msg.clock.nanosec == log_time
        if topic == "/displacements":
            assert [(d.label, d.size) for d in msg.layout.dim] == [("node", N_EL + 1),
                                                                  ("u_v_w", 3)]


def test_sim_live_sends_the_server_time_of_the_data(sim_live):
    """The server's time follows the log time of what it serves."""
    client, _, _ = sim_live
    times = client.times
    assert times and times == sorted(times)
    served = {m[1] for m in client.messages}
    assert set(times) <= served | {min(times)}, "a time that no served message carries"
    assert max(times) == max(served)


def test_sim_live_port_in_use_is_a_one_line_error(tmp_path, capsys):
    import socket
    from riser_ros.cli import main
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        code = main(["sim", str(CONFIG), *SMALL, "--duration", "0.1", "--live", "--set",
                     f"live.port={port}", "--quiet", "--no-record"])
    err = capsys.readouterr().err
    assert code == 2
    assert re.search(rf"error: live server on 127\.0\.0\.1:{port}: .*in use", err), err
    assert "Traceback" not in err


def test_realtime_factor_without_live_is_refused(capsys):
    from riser_ros.cli import main
    assert main(["sim", str(CONFIG), "--duration", "0.1", "--realtime-factor", "2",
                 "--no-record", "--quiet"]) == 2
    assert "--realtime-factor paces the live view" in capsys.readouterr().err


# -- riser replay --live ---------------------------------------------------------------------------

def test_replay_live_serves_a_recording_bit_for_bit(tmp_path):
    """Everything of the recording, in order, with the recorded bytes and log times: the
    server waits (on_start) until the client subscribed to every channel."""
    from riser_ros.cli import main
    from riser_ros.live.replay import serve_recording
    assert main(["sim", str(CONFIG), *SMALL, "--duration", "3", "--current", "0.7@0",
                 "--current", "0.9@1.5", "--sample-rate", "25", "--quiet", "--record",
                 "--name", "src", "--directory", str(tmp_path)]) == 0
    path = tmp_path / "src" / "src_0.mcap"
    schemas, recorded = recorded_messages(path)
    box: dict = {}

    def started(server) -> None:
        box["client"] = client = LiveClient(server.url)
        assert client.wait_until(lambda: server.subscriptions == len(schemas))
        box["addresses"] = listening_addresses(server.port)

    def ended(server, served) -> None:
        box["client"].wait_until(lambda: len(box["client"].messages) >= served)

    served = serve_recording(path, rate=6.0, port=0, on_start=started, on_end=ended)
    client = box["client"]
    client.closed.wait(20)
    assert served == len(recorded)
    assert box["addresses"] == ["127.0.0.1"]
    check_server_info(client)
    check_advertised(client, schemas)
    got = [(t, lt, data) for t, lt, data, _ in client.messages]
    # node_elevations may come twice (once logged, once latched on subscription)
    assert [m for m in got if m[0] != "/node_elevations"] == \
        [m for m in recorded if m[0] != "/node_elevations"]
    check_elevations(client, N_EL)


# -- riser_node with live.enabled -----------------------------------------------------------------

def _garbage() -> list:
    """Frames a broken or hostile client might send: not JSON, unknown ops, a client channel
    and a message on it (a current of 5 m/s to /current), a parameter set, a service call,
    a subscription to no channel, binary junk."""
    from riser_ros.recording.cdr import encode_vector3_stamped
    current = encode_vector3_stamped(5.0, 0.0, 0.0, 0)
    return [
        "this is not json", "{\"op\": 42}", json.dumps({"op": "unknownOp"}),
        json.dumps({"op": "advertise", "channels": [
            {"id": 1, "topic": "/current", "encoding": "cdr",
             "schemaName": "geometry_msgs/msg/Vector3Stamped"}]}),
        b"\x01" + struct.pack("<I", 1) + current,
        json.dumps({"op": "setParameters", "parameters": [
            {"name": "current.speed", "value": 2.0}]}),
        b"\x02" + struct.pack("<III", 1, 1, 3) + b"cdr" + b"\x00" * 8,
        json.dumps({"op": "subscribe", "subscriptions": [{"id": 99, "channelId": 123456}]}),
        json.dumps({"op": "unsubscribe", "subscriptionIds": [12345]}),
        b"\xff" * 64, b"",
    ]


def _window_rtf(diags: list) -> float:
    """Real-time factor over a run of /diagnostics: simulated time advanced over the wall
    time between their arrivals [-] (the node's own per-period figure jitters with the tick
    that closes each period; over several periods the jitter divides out)."""
    (w0, d0), (w1, d1) = diags[0], diags[-1]
    return (float(d1["simulated time [s]"]) - float(d0["simulated time [s]"])) / (w1 - w0)


def test_node_serves_two_clients_in_real_time_and_ignores_a_bad_one(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from test_node_harness import Client, NodeProcess, STARTUP_TIMEOUT, diag_values, new_domain
    domain = new_domain()
    node = NodeProcess(domain, {"solver.n_elements": 40, "live.enabled": True,
                                "live.port": 0, "node.diagnostics_rate": 2.0},
                       workdir=tmp_path)
    ros = Client(domain)
    diag = ros.subscribe(DiagnosticArray, "/diagnostics")
    clients = []
    try:
        assert ros.spin_until(lambda: URL.search(node.log()) and len(diag), STARTUP_TIMEOUT), \
            node.log()
        url, port = URL.search(node.log()).groups()
        assert listening_addresses(int(port)) == ["127.0.0.1"]
        a, b = LiveClient(url), LiveClient(url)
        clients += [a, b]
        for c in (a, b):
            assert c.wait_until(lambda c=c: any(m[0] == "/displacements" for m in c.messages))
            check_server_info(c)
        # two clients subscribed to everything: 6 s of diagnostics
        t0 = time.monotonic()
        ros.spin_for(6.0)
        both = [(w, diag_values(m)) for w, m in diag.items if w > t0]
        assert len(both) >= 8
        assert _window_rtf(both) >= 0.99, [d["realtime factor achieved"] for _, d in both]
        assert both[-1][1]["overrun steps total"] == "0"
        # one vanishes without a close frame, the other sends garbage
        a.abort()
        for frame in _garbage():
            if b.closed.is_set():
                break
            try:
                b.send(frame)
            except Exception:         # the server may drop it: that is its answer
                break
        t1 = time.monotonic()
        ros.spin_for(4.0)
        after = [(w, diag_values(m)) for w, m in diag.items if w > t1]
        assert node.proc.poll() is None, node.log()
        assert len(after) >= 5
        last = after[-1][1]
        assert last["age current [s]"] == "never"
        assert last["solver resets total"] == "0"
        assert all(v == "0" for k, v in last.items() if k.startswith("rejected ")), last
        assert _window_rtf(after) >= 0.99
        # a third client still gets everything
        c = LiveClient(url)
        clients.append(c)
        assert c.wait_until(lambda: any(m[0] == "/displacements" for m in c.messages))
        ros.spin_for(1.0)
    finally:
        for c in clients:
            if not c.closed.is_set():
                c.close()
        ros.close()
        rc = node.stop()
    assert rc == 0, node.log()
    path = next(node.runs.glob("*/*.mcap"))
    schemas, recorded = recorded_messages(path)
    assert not [m for m in recorded if m[0] == "/current"], "a client's input reached the node"
    for cl in clients:
        check_advertised(cl, schemas)
        assert check_received_as_recorded(cl.messages, recorded) > 0
    assert {m[0] for m in clients[0].messages} >= {"/displacements", "/tension", "/clock",
                                                    "/riser_marker", "/diagnostics"}
    check_elevations(clients[2], 40)


# -- layers ------------------------------------------------------------------------------------

NO_FOXGLOVE = r"""
import importlib, pkgutil, sys
class Refuse:
    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] == "foxglove":
            raise ImportError(f"{name} is blocked")
sys.meta_path.insert(0, Refuse())
names = ["riser_ros.cli", "riser_ros.ros.node"]
for pkg in ("model", "recording", "analysis", "sweep"):
    mod = importlib.import_module(f"riser_ros.{pkg}")
    names += [m.name for m in pkgutil.iter_modules(mod.__path__, mod.__name__ + ".")]
for name in names:
    importlib.import_module(name)
print(sorted(m for m in sys.modules if m.partition(".")[0] == "foxglove"))
"""


def test_only_the_live_layer_imports_the_server():
    """model, recording, analysis, sweep, the CLI and the node import without foxglove-sdk
    (the node and the CLI load riser_ros.live only for a live view)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    res = subprocess.run([sys.executable, "-c", NO_FOXGLOVE], env=env, capture_output=True,
                         text=True, timeout=120, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().splitlines()[-1] == "[]"


# -- the Foxglove layout -------------------------------------------------------------------------

LAYOUT = ROOT / "config" / "foxglove" / "riser.json"
PATH_TOPIC = re.compile(r"^(/[A-Za-z0-9_/]+?)(?:\.|$)")


def _layout_topics(layout: dict) -> set[str]:
    topics = set()
    for panel_id, cfg in layout["configById"].items():
        for p in cfg.get("paths", []):
            topics.add(PATH_TOPIC.match(p["value"]).group(1))
        topics.update(cfg.get("topics", {}))
    return topics


def test_the_layout_shows_served_topics_at_the_right_indices(tmp_path):
    """Every topic the layout plots is served (the run format's table, or the layout's own
    script output); its indices address, for config/riser.yaml's run, the top node's wall and
    effective tension (both the static top tension at the top pin, no gauge pressure there:
    docs/physics.md §3) and v of the node nearest the middle of the current band."""
    from riser_ros.cli import main
    from riser_ros.recording import run_format as rf
    from mcap_ros2.decoder import DecoderFactory
    layout = json.loads(LAYOUT.read_text())
    served = {t.name if t.name.startswith("/") else "/" + t.name for t in rf.TOPICS}
    script = layout["userNodes"]["riser_watch"]["sourceCode"]
    script_inputs = set(re.findall(r'"(/[a-z_]+)"', script.split("export const output")[0]))
    out = re.search(r'export const output = "([^"]+)"', script).group(1)
    assert script_inputs == {"/displacements", "/fatigue"} and script_inputs <= served
    assert _layout_topics(layout) - served == {out}
    assert layout["configById"]["3D!riser"]["topics"] == {"/riser_marker": {"visible": True}}
    assert rf.topic("tension").labels[1] == "effective_wall"     # columns T_e, T_w
    assert rf.topic("displacements").labels[1] == "u_v_w"         # columns u, v, w
    # the indices on a run of config/riser.yaml itself
    assert main(["sim", str(CONFIG), "--duration", "0.04", "--quiet", "--record", "--name",
                 "layout", "--directory", str(tmp_path)]) == 0
    schemas, msgs = recorded_messages(tmp_path / "layout" / "layout_0.mcap")
    factory = DecoderFactory()
    first = {}
    for topic, _, data in msgs:
        first.setdefault(topic, factory.decoder_for("cdr", schemas[topic])(data))
    cfg = load_config(CONFIG)
    var = layout["globalVariables"]
    tension = first["/tension"].data
    top = Riser(cfg).static_state().top_tension     # the static state's (the top spring's)
    assert math.isclose(tension[var["top_wall_tension"]], top, rel_tol=1e-9)
    assert math.isclose(tension[var["top_effective_tension"]], top, rel_tol=1e-9)
    assert var["top_wall_tension"] == len(tension) - 1           # the last entry: top, T_w
    z = np.asarray(first["/node_elevations"].data)
    node, column = divmod(var["mid_band_crossflow"], 3)
    assert column == 1
    middle, h = 0.5 * (cfg.current.z_min + cfg.current.z_max), z[1] - z[0]
    assert abs(z[node] - middle) <= 0.5 * h + 1e-12, (z[node], middle)
    assert first["/riser_marker"].header.frame_id == layout["configById"]["3D!riser"][
        "followTf"]


def test_replay_live_refuses_a_port_out_of_range(tmp_path, capsys):
    """--port is held to live.port's declared interval [0, 65535] (one line, exit 2)."""
    from riser_ros.cli import main
    assert main(["replay", str(tmp_path), "--live", "--port", "65536"]) == 2
    err = capsys.readouterr().err
    assert "live.port" in err and "[0, 65535]" in err and "Traceback" not in err, err


def test_a_topic_added_to_the_table_is_served_without_a_change(monkeypatch):
    """The channels come from the run format's table: a table with one more topic (issue 15's
    viv_state, std_msgs/Float64MultiArray 2 x 4) is advertised with that type's schema, and a
    message written to it reaches a client as written."""
    from riser_ros.live import open_live_run
    from riser_ros.recording import run_format as rf
    from riser_ros.recording.cdr import encode_multiarray
    extra = rf.Topic("viv_state", "std_msgs/msg/Float64MultiArray", rf.OUTPUT_QOS, False,
                     ("direction", "mode_frequency_rms_elevation"))
    if not any(t.name == "viv_state" for t in rf.TOPICS):
        monkeypatch.setattr(rf, "TOPICS", rf.TOPICS + (extra,))
    cfg = load_config(CONFIG, overrides=["live.port=0", f"solver.n_elements={N_EL}"])
    run = open_live_run(cfg, np.linspace(0.0, LENGTH, N_EL + 1))
    client = LiveClient(run.recorder.url)
    try:
        assert client.wait_until(lambda: run.recorder.subscriptions == len(rf.TOPICS))
        ch = client.topics()["/viv_state"]
        assert ch["schemaName"] == "std_msgs/msg/Float64MultiArray"
        assert ch["schema"].startswith("# This was originally provided as an example")
        data = encode_multiarray(np.array([[3.0, 1.2, 0.4, 5.1], [1.0, 0.6, 0.1, 2.0]]),
                                 extra.labels)
        run.write_serialized("viv_state", data, 123)
        assert client.wait_until(lambda: any(m[0] == "/viv_state" for m in client.messages))
        got = [m for m in client.messages if m[0] == "/viv_state"][0]
        assert (got[1], got[2]) == (123, data)
        msg = decoders(client)["/viv_state"](got[2])
        assert list(msg.data) == [3.0, 1.2, 0.4, 5.1, 1.0, 0.6, 0.1, 2.0]
    finally:
        client.close()
        run.close()
