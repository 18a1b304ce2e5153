"""The CDR codec of riser_ros.recording.cdr against rclpy's own serialization.

Encoders: for every message type the package writes offline (Float64MultiArray, Float64,
Vector3Stamped, rosgraph_msgs/Clock, visualization_msgs/Marker), the bytes equal
``rclpy.serialization.serialize_message`` of the same message built from rclpy's message
classes (the marker by test/ros_marker_reference.py), for several values. rclpy does not initialise the alignment padding
(its bytes there are whatever the allocator left), so rclpy serializes every message in two
subprocesses whose allocator fills fresh and freed memory differently (glibc's
``malloc.perturb`` tunable, with the thread cache off): the bytes the two runs agree on are rclpy's, the ones they disagree on
are padding, where ours must be zero. Decoders: every value and layout field must agree with
``deserialize_message``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from riser_ros.model import load_config
from riser_ros.recording import run_format as rf
from riser_ros.recording.cdr import (CdrError, MultiArrayDecoder, decode_clock, decode_float64,
                                     decode_multiarray, decode_vector3_stamped, encode_clock,
                                     encode_float64, encode_multiarray, encode_vector3_stamped)
from riser_ros.recording.run_recorder import RunRecorder

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parent / "config" / "riser.yaml"
# (label of a multiarray topic, shape) of the arrays compared; (0,) and (0, 3): empty data
ARRAYS = [("displacements", (41, 3)), ("displacements", (2, 3)), ("bending_moments", (7, 2)),
          ("tension", (101, 2)), ("node_elevations", (5,)), ("node_elevations", (0,)),
          ("current_profile", (3, 3)), ("current_profile", (0, 3)), ("viv_state", (2, 4))]
SCALARS = [0.0, -1.25e-7, 3.5e6, float("inf")]
VECTORS = [(0.75, -0.125, 2.0, 12_000_000_345, ""), (0.3, 0.0, 0.0, 0, "w"),
           (-1.0, 2.5, 0.0, 1_700_000_000_123_456_789, "world_frame")]
CLOCKS = [0, 7, 1_500_000_007, 2_147_483_647_999_999_999]
# (number of nodes, frame id, displacement scale, stamp [ns])
MARKERS = [(41, "riser", 1.0, 5_000_000_000), (2, "map", 10.0, 7), (1, "", 1.0, 0),
           (6, "a_frame_of_odd_length", 0.5, 123_456_789_012)]


def _values(shape, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal(shape) * 10.0 ** rng.integers(-6, 6, shape)


def _marker_case(k: int):
    """(config, elevations (n,) [m], displacements (n, 3) [m]) of marker case k."""
    n, _, _, _ = MARKERS[k]
    cfg = load_config(CONFIG)
    z = np.linspace(0.0, cfg.riser.length, n) if n > 1 else np.zeros(1)
    return cfg, z, _values((n, 3), 100 + k) * 1e-3


def rclpy_messages() -> list:
    """Every case as an rclpy message, built as the node builds it."""
    from geometry_msgs.msg import Vector3Stamped
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64

    import ros_marker_reference as ref
    from riser_ros.ros import messages as m
    out = []
    for k, (name, shape) in enumerate(ARRAYS):
        labels = rf.topic(name).labels
        msg = m.multiarray(shape[0], shape[1] if len(shape) > 1 else None,
                           labels[1] if len(labels) > 1 else "")
        msg.layout.dim[0].label = labels[0]      # "node", or viv_state's row label
        out.append(m.fill(msg, _values(shape, k)))
    out += [Float64(data=v) for v in SCALARS]
    for x, y, z, stamp, frame in VECTORS:
        v = Vector3Stamped()
        v.header.stamp.sec, v.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        v.header.frame_id = frame
        v.vector.x, v.vector.y, v.vector.z = x, y, z
        out.append(v)
    for t in CLOCKS:
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(t, 1_000_000_000)
        out.append(c)
    for k, (_, frame, scale, stamp) in enumerate(MARKERS):
        cfg, z, d = _marker_case(k)
        mk = ref.riser_marker(frame, z, cfg.riser.outer_diameter)
        ref.update_marker(mk, z, d, scale)
        mk.header.stamp.sec, mk.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        out.append(mk)
    return out


def our_payloads(tmp_path: Path) -> list[bytes]:
    """The same cases from riser_ros.recording alone (the marker through the run recorder)."""
    out = [encode_multiarray(_values(shape, k), rf.topic(name).labels)
           for k, (name, shape) in enumerate(ARRAYS)]
    out += [encode_float64(v) for v in SCALARS]
    out += [encode_vector3_stamped(x, y, z, stamp, frame) for x, y, z, stamp, frame in VECTORS]
    out += [encode_clock(t) for t in CLOCKS]
    for k, (_, frame, scale, stamp) in enumerate(MARKERS):
        cfg, z, d = _marker_case(k)
        rec = RunRecorder(cfg, z, name=f"marker{k}", directory=tmp_path, frame_id=frame)
        captured = []
        rec.recorder.write_batch = lambda batch, captured=captured: captured.extend(
            e[1] for e in batch)
        n = z.size
        rec.write_outputs(0, d, np.zeros((n, 2)), np.zeros(n), np.zeros(n), scale, stamp)
        rec.recorder.close()
        out.append(captured[-1])
    return out


def _print_rclpy_payloads() -> None:
    print(json.dumps([serialize_message(msg).hex() for msg in rclpy_messages()]))


def _rclpy_runs() -> tuple[list[bytes], list[bytes]]:
    """rclpy's payloads from two subprocesses with different allocator fill bytes."""
    runs = []
    for perturb in ("85", "15"):          # fills 0xaa / 0x55 and 0xf0 / 0x0f
        # without the per-thread cache, every malloc and free goes through the perturbation
        tunables = f"glibc.malloc.tcache_count=0:glibc.malloc.perturb={perturb}"
        env = dict(os.environ, GLIBC_TUNABLES=tunables,
                   PYTHONPATH=os.pathsep.join([str(HERE), str(HERE.parent),
                                               os.environ.get("PYTHONPATH", "")]))
        res = subprocess.run([sys.executable, "-c", "import test_recording_cdr as t; "
                              "t._print_rclpy_payloads()"], env=env, capture_output=True,
                             text=True, timeout=120, cwd=HERE)
        assert res.returncode == 0, res.stderr
        runs.append([bytes.fromhex(h) for h in json.loads(res.stdout.splitlines()[-1])])
    return runs[0], runs[1]


def test_encoders_write_rclpys_bytes(tmp_path):
    a, b = _rclpy_runs()
    ours = our_payloads(tmp_path)
    assert len(ours) == len(a) == len(b) == len(ARRAYS) + len(SCALARS) + len(VECTORS) \
        + len(CLOCKS) + len(MARKERS)
    padding_seen = 0
    for k, (mine, x, y) in enumerate(zip(ours, a, b)):
        assert len(mine) == len(x) == len(y), k
        pad = [i for i in range(len(x)) if x[i] != y[i]]
        padding_seen += len(pad)
        assert all(mine[i] == 0 for i in pad), (k, pad)
        keep = [i for i in range(len(x)) if x[i] == y[i]]
        assert bytes(mine[i] for i in keep) == bytes(x[i] for i in keep), k
    # the comparison is not vacuous: rclpy leaves padding in the layouts with strings
    assert padding_seen > 0


def test_payloads_decode_to_the_messages(tmp_path):
    """Independently of the padding: rclpy decodes our bytes to the messages the node builds
    (as they arrive: round-tripped, so the marker colour is float32)."""
    for msg, data in zip(rclpy_messages(), our_payloads(tmp_path)):
        cls = type(msg)
        assert deserialize_message(data, cls) == deserialize_message(serialize_message(msg), cls)


def _message(values: np.ndarray, labels: tuple[str, ...], offset: int = 0) -> Float64MultiArray:
    msg = Float64MultiArray()
    shape = values.shape
    msg.layout.dim = [MultiArrayDimension(label=labels[k], size=shape[k],
                                          stride=int(np.prod(shape[k:])))
                      for k in range(len(labels))]
    msg.layout.data_offset = offset
    msg.data = [0.0] * offset + values.ravel().tolist()
    return msg


@pytest.mark.parametrize("shape,labels", [((101, 3), ("node", "u_v_w")),
                                          ((7, 2), ("n", "mx_my")),
                                          ((5,), ("node",)),
                                          ((4, 3), ("a_label_of_odd_length", "xyz")),
                                          ((2, 3, 2), ("i", "j", "k"))])
def test_multiarray_matches_rclpy(shape, labels):
    rng = np.random.default_rng(1)
    values = rng.standard_normal(shape) * 10.0 ** rng.integers(-6, 6, shape)
    payload = serialize_message(_message(values, labels))
    decoded = decode_multiarray(payload)
    reference = deserialize_message(payload, Float64MultiArray)
    assert decoded.labels == tuple(d.label for d in reference.layout.dim)
    assert decoded.values.shape == shape
    np.testing.assert_array_equal(decoded.values.ravel(), np.asarray(reference.data))
    np.testing.assert_array_equal(decoded.values, values)


def test_multiarray_without_layout_and_with_offset():
    flat = Float64MultiArray()
    flat.data = [1.5, -2.5, 3.25]
    assert decode_multiarray(serialize_message(flat)).values.tolist() == [1.5, -2.5, 3.25]
    values = np.arange(6.0).reshape(3, 2)
    d = decode_multiarray(serialize_message(_message(values, ("node", "c"), offset=2)))
    np.testing.assert_array_equal(d.values, values)


def test_cached_decoder_follows_layout_changes():
    """The same payload length with another layout (3 x 2 after 2 x 3) must be re-parsed."""
    dec = MultiArrayDecoder()
    a = np.arange(6.0).reshape(2, 3)
    b = np.arange(6.0).reshape(3, 2) + 10.0
    for values in (a, a * 2, b, a):
        out = dec(serialize_message(_message(values, ("node", "col"))))
        np.testing.assert_array_equal(out, values)


def test_scalar_vector_and_clock_decoders_match_rclpy():
    from geometry_msgs.msg import Vector3Stamped
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64
    for value in (0.0, -1.25e-7, 3.5e6):
        assert decode_float64(serialize_message(Float64(data=value))) == value
    v = Vector3Stamped()
    v.header.stamp.sec, v.header.stamp.nanosec = 12, 345
    for frame in ("", "w", "world_frame"):
        v.header.frame_id = frame
        v.vector.x, v.vector.y, v.vector.z = 0.75, -0.125, 2.0
        assert decode_vector3_stamped(serialize_message(v)) == (0.75, -0.125, 2.0,
                                                                12_000_000_345)
    for t in CLOCKS:
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(t, 1_000_000_000)
        assert decode_clock(serialize_message(c)) == t


def test_bad_payloads_are_rejected():
    payload = serialize_message(_message(np.arange(12.0).reshape(4, 3), ("node", "uvw")))
    with pytest.raises(CdrError):
        decode_multiarray(payload[:-8])           # data cut short
    with pytest.raises(CdrError):
        decode_multiarray(payload[:10])           # inside the layout
    with pytest.raises(CdrError):
        decode_multiarray(b"\x01\x07\x00\x00" + payload[4:])   # not plain CDR
    bad = _message(np.arange(12.0).reshape(4, 3), ("node", "uvw"))
    bad.layout.dim[0].size = 5                    # 5 x 3 layout for 12 values
    with pytest.raises(CdrError, match="does not match"):
        decode_multiarray(serialize_message(bad))
    with pytest.raises(CdrError):
        decode_float64(b"\x00\x01\x00\x00\x00")
    with pytest.raises(CdrError):
        decode_clock(b"\x00\x01\x00\x00\x00\x00")
