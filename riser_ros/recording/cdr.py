"""CDR payloads of the message types the package records, encoded and decoded without rclpy.

ROS 2 (Fast-CDR, XCDR1) payloads start with a 4-byte encapsulation header (``00 01`` little
endian, ``00 00`` big endian, then two option bytes); every primitive is aligned to its own
size counted from the end of that header, padding is zero and nothing follows the last field.
A ``std_msgs/msg/Float64MultiArray`` is

    uint32 n_dims; n_dims x (string label, uint32 size, uint32 stride); uint32 data_offset;
    uint32 n_data; (pad to 8) float64[n_data]

so the float64 data are a ``numpy.frombuffer`` view at a computed offset: about a microsecond
per message against ten for ``rclpy.serialization.deserialize_message``. The encoders write
little-endian payloads byte for byte equal to ``rclpy.serialization.serialize_message`` of the
same message (tested) for Float64MultiArray, Float64, Vector3Stamped, rosgraph_msgs/Clock and
visualization_msgs/Marker; the decoders read either byte order.
"""

from __future__ import annotations

import functools
import struct
from typing import NamedTuple

import numpy as np

__all__ = ["CdrError", "MultiArray", "MultiArrayDecoder", "decode_multiarray", "decode_float64",
           "decode_vector3_stamped", "decode_clock", "encode_multiarray", "encode_float64",
           "encode_vector3_stamped", "encode_clock", "MarkerEncoder"]

_HEADER = 4


class CdrError(ValueError):
    """A payload that is not a well-formed CDR message of the expected type."""


class MultiArray(NamedTuple):
    """A decoded Float64MultiArray: ``values`` shaped by the layout (a read-only view of the
    payload), the dimension labels, strides and sizes."""

    values: np.ndarray
    labels: tuple[str, ...]
    strides: tuple[int, ...] = ()
    sizes: tuple[int, ...] = ()


def _endian(data: bytes) -> str:
    if len(data) < _HEADER:
        raise CdrError(f"CDR payload of {len(data)} bytes is shorter than its header")
    kind = data[1]
    if data[0] != 0 or kind not in (0, 1):
        raise CdrError(f"unsupported CDR encapsulation {bytes(data[:2]).hex()} "
                       "(expected plain CDR, 0000 or 0001)")
    return "<" if kind == 1 else ">"


def _align(pos: int, size: int) -> int:
    """Position ``pos`` (absolute, in the payload) rounded up to a multiple of ``size``
    counted from the end of the encapsulation header."""
    rel = pos - _HEADER
    return _HEADER + (rel + size - 1) // size * size


def _parse_multiarray(data: bytes, reshape: bool = True
                      ) -> tuple[MultiArray, struct.Struct | None, tuple, int]:
    """Full parse; also returns a Struct covering the header (padding as ``x``), the header
    fields it unpacks and the byte offset of the float64 data, for :class:`MultiArrayDecoder`.
    ``reshape=False``: the values stay flat and unchecked against the sizes (no Struct)."""
    end = _endian(data)
    u32 = struct.Struct(end + "I")
    fmt = [end, "4x", "I"]
    try:
        (n_dims,) = u32.unpack_from(data, _HEADER)
        pos = _HEADER + 4
        labels: list[str] = []
        sizes: list[int] = []
        strides: list[int] = []
        for _ in range(n_dims):
            (n_chars,) = u32.unpack_from(data, pos)
            pos += 4
            if pos + n_chars > len(data):
                raise struct.error("label runs past the end of the payload")
            labels.append(bytes(data[pos:pos + max(n_chars - 1, 0)]).decode("utf-8"))
            new = _align(pos + n_chars, 4)
            fmt += ["I", f"{n_chars}s", f"{new - pos - n_chars}x"]
            pos = new
            size, stride = struct.unpack_from(end + "II", data, pos)
            fmt.append("II")
            sizes.append(size)
            strides.append(stride)
            pos += 8
        offset, n_data = struct.unpack_from(end + "II", data, pos)
        new = _align(pos + 8, 8)
        fmt += ["II", f"{new - pos - 8}x"]
        pos = new
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f"truncated or malformed Float64MultiArray payload: {exc}") from None
    if pos + 8 * n_data > len(data) or offset > n_data:
        raise CdrError(f"Float64MultiArray payload of {len(data)} bytes cannot hold "
                       f"{n_data} float64 values from byte {pos} (data_offset {offset})")
    values = np.frombuffer(data, dtype=end + "f8", count=n_data, offset=pos)[offset:]
    if not reshape:
        return MultiArray(values, tuple(labels), tuple(strides), tuple(sizes)), None, (), pos
    if sizes:
        shape = tuple(sizes)
        if int(np.prod(shape)) != values.size:
            raise CdrError(f"Float64MultiArray layout {'x'.join(map(str, shape))} does not "
                           f"match its {values.size} values")
        values = values.reshape(shape)
    header = struct.Struct("".join(fmt))
    return (MultiArray(values, tuple(labels), tuple(strides), tuple(sizes)), header,
            header.unpack_from(data), pos)


def decode_multiarray(data: bytes, reshape: bool = True) -> MultiArray:
    """Decode a ``std_msgs/msg/Float64MultiArray`` CDR payload.

    Returns the data reshaped by ``layout.dim`` sizes (1-D without dims) from
    ``layout.data_offset`` on, the labels, strides and sizes; CdrError if the payload is
    truncated or (``reshape``) the layout does not match the data length. ``reshape=False``
    keeps the values flat and leaves the layout check to the caller.
    """
    return _parse_multiarray(data, reshape)[0]


class MultiArrayDecoder:
    """Decodes a stream of Float64MultiArray payloads that usually share one layout.

    The first payload is parsed field by field; later payloads of the same length are checked
    with one precompiled ``struct`` unpack of every header field (labels, sizes, strides,
    offsets; padding skipped) and, when all fields match, viewed directly. Anything else goes
    through the full parse again. Returns the values array as :func:`decode_multiarray`.
    """

    def __init__(self) -> None:
        self._length = -1
        self._kind = -1
        self._header: struct.Struct | None = None
        self._fields: tuple = ()
        self._dtype = "<f8"
        self._start = 0
        self._offset = 0
        self._count = 0
        self._shape: tuple[int, ...] = ()

    def __call__(self, data: bytes) -> np.ndarray:
        header = self._header
        if header is not None and len(data) == self._length and data[1] == self._kind \
                and header.unpack_from(data) == self._fields:
            return np.frombuffer(data, dtype=self._dtype, count=self._count,
                                 offset=self._start)[self._offset:].reshape(self._shape)
        decoded, header, fields, start = _parse_multiarray(data)
        self._length, self._header, self._fields = len(data), header, fields
        self._kind = data[1]
        self._dtype = decoded.values.dtype
        self._start = start
        self._shape = decoded.values.shape
        self._offset = int(fields[-2])
        self._count = int(fields[-1])
        return decoded.values


def decode_float64(data: bytes) -> float:
    """The value of a ``std_msgs/msg/Float64`` CDR payload."""
    end = _endian(data)
    try:
        return float(struct.unpack_from(end + "d", data, _HEADER)[0])
    except struct.error:
        raise CdrError(f"Float64 payload of {len(data)} bytes is truncated") from None


def decode_vector3_stamped(data: bytes) -> tuple[float, float, float, int]:
    """(x, y, z, stamp [ns]) of a ``geometry_msgs/msg/Vector3Stamped`` CDR payload."""
    end = _endian(data)
    try:
        sec, nanosec, n_chars = struct.unpack_from(end + "iII", data, _HEADER)
        pos = _align(_HEADER + 12 + n_chars, 8)
        x, y, z = struct.unpack_from(end + "ddd", data, pos)
    except struct.error:
        raise CdrError(f"Vector3Stamped payload of {len(data)} bytes is truncated") from None
    return float(x), float(y), float(z), sec * 1_000_000_000 + nanosec


def decode_clock(data: bytes) -> int:
    """The time [ns] of a ``rosgraph_msgs/msg/Clock`` CDR payload."""
    end = _endian(data)
    try:
        sec, nanosec = struct.unpack_from(end + "iI", data, _HEADER)
    except struct.error:
        raise CdrError(f"Clock payload of {len(data)} bytes is truncated") from None
    return sec * 1_000_000_000 + nanosec


class _Out:
    """A little-endian CDR payload being built: fields appended with their alignment."""

    def __init__(self, pos: int = 0) -> None:
        self.parts: list[bytes] = []
        self.pos = pos            # bytes since the end of the encapsulation header

    def raw(self, data: bytes) -> None:
        self.parts.append(data)
        self.pos += len(data)

    def pack(self, fmt: str, align: int, *values) -> None:
        """Pad to ``align`` [bytes], then ``struct.pack("<" + fmt, *values)``."""
        pad = -self.pos % align
        if pad:
            self.raw(b"\0" * pad)
        self.raw(struct.pack("<" + fmt, *values))

    def string(self, text: str) -> None:
        raw = text.encode("utf-8") + b"\0"
        self.pack("I", 4, len(raw))
        self.raw(raw)

    def stamp(self, t_ns: int) -> None:
        """A builtin_interfaces/Time (int32 sec, uint32 nanosec) of ``t_ns`` [ns]."""
        self.pack("iI", 4, *divmod(int(t_ns), 1_000_000_000))

    def payload(self) -> bytes:
        return _ENCAPSULATION + b"".join(self.parts)


_ENCAPSULATION = b"\x00\x01\x00\x00"


def encode_multiarray(values: np.ndarray, labels: tuple[str, ...] = ()) -> bytes:
    """Little-endian CDR of a Float64MultiArray holding ``values`` (any shape, float64) with
    one ``layout.dim`` per axis (label, size, stride = product of the sizes from that axis
    on), ``data_offset`` 0 — the layout the node publishes. Without labels (and a 1-D array)
    the dims are still written, labelled "". The bytes before the data depend only on the
    shape and labels, so they are built once per layout and the data appended in bulk."""
    arr = np.ascontiguousarray(values, dtype="<f8")
    if labels and len(labels) != arr.ndim:
        raise ValueError(f"{len(labels)} labels for an array of {arr.ndim} dimensions")
    return _multiarray_header(arr.shape, tuple(labels)) + arr.tobytes()


@functools.lru_cache(maxsize=256)
def _multiarray_header(shape: tuple[int, ...], labels: tuple[str, ...]) -> bytes:
    """Encapsulation, layout and the data sequence's length and alignment of a
    Float64MultiArray of ``shape`` (see :func:`encode_multiarray`)."""
    out = _Out()
    out.pack("I", 4, len(shape))
    for axis, size in enumerate(shape):
        out.string(labels[axis] if labels else "")
        out.pack("II", 4, size, int(np.prod(shape[axis:])))
    out.pack("II", 4, 0, int(np.prod(shape)))
    out.pack("", 8)                       # Fast-CDR aligns even an empty float64 sequence
    return out.payload()


def encode_float64(value: float) -> bytes:
    """Little-endian CDR of a ``std_msgs/msg/Float64``."""
    return _ENCAPSULATION + struct.pack("<d", float(value))


def encode_vector3_stamped(x: float, y: float, z: float, stamp_ns: int,
                           frame_id: str = "") -> bytes:
    """Little-endian CDR of a ``geometry_msgs/msg/Vector3Stamped`` [m/s for a current]."""
    out = _Out()
    out.stamp(stamp_ns)
    out.string(frame_id)
    out.pack("ddd", 8, float(x), float(y), float(z))
    return out.payload()


def encode_clock(t_ns: int) -> bytes:
    """Little-endian CDR of a ``rosgraph_msgs/msg/Clock`` at ``t_ns`` [ns]."""
    return _ENCAPSULATION + struct.pack("<iI", *divmod(int(t_ns), 1_000_000_000))


class MarkerEncoder:
    """CDR of a ``visualization_msgs/msg/Marker`` whose only changing fields are the stamp,
    the frame id and the points.

    ns, id, type, action, position (x, y, z) [m], orientation (x, y, z, w), scale (x, y, z)
    [m], color (r, g, b, a) [-] (float32), lifetime [ns], frame_locked and text are fixed at
    construction; every other field keeps its default (empty strings and sequences, an empty
    texture and mesh file, mesh_use_embedded_materials false). :meth:`encode` takes the points
    (k, 3) [m]."""

    def __init__(self, *, ns: str = "", id: int = 0, type: int = 0, action: int = 0,
                 position: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0),
                 scale: tuple[float, float, float] = (0.0, 0.0, 0.0),
                 color: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
                 lifetime_ns: int = 0, frame_locked: bool = False, text: str = "") -> None:
        self._fixed = (ns, int(id), int(type), int(action), tuple(map(float, position)),
                       tuple(map(float, orientation)), tuple(map(float, scale)),
                       tuple(map(float, color)), int(lifetime_ns), bool(frame_locked))
        self._text = text
        self._cache: tuple[tuple[str, int], tuple[bytes, bytes]] | None = None

    def _middle(self, pos: int) -> bytes:
        """ns ... frame_locked, starting at ``pos`` (after the header) [bytes]."""
        ns, id_, type_, action, position, orientation, scale, color, life, locked = self._fixed
        out = _Out(pos)
        out.string(ns)
        out.pack("iii", 4, id_, type_, action)
        out.pack("3d4d3d", 8, *position, *orientation, *scale)
        out.pack("4f", 4, *color)
        out.pack("iI?", 4, *divmod(life, 1_000_000_000), locked)
        return b"".join(out.parts)

    def encode(self, stamp_ns: int, frame_id: str, points: np.ndarray) -> bytes:
        """The marker at ``stamp_ns`` [ns] in ``frame_id`` with ``points`` (k, 3) [m]. Only the
        stamp and the points change from one call to the next, so the bytes around them are
        built once per (frame id, number of points) and the points appended in bulk."""
        pts = np.ascontiguousarray(points, dtype="<f8").reshape(-1, 3)
        key = (frame_id, pts.shape[0])
        if self._cache is None or self._cache[0] != key:
            self._cache = (key, self._layout(frame_id, pts.shape[0]))
        middle, tail = self._cache[1]
        return b"".join((_ENCAPSULATION, struct.pack("<iI", *divmod(int(stamp_ns), 1_000_000_000)),
                         middle, pts.tobytes(), tail))

    def _layout(self, frame_id: str, k: int) -> tuple[bytes, bytes]:
        """The bytes between the stamp and the k points, and those after the points."""
        out = _Out()
        out.stamp(0)
        out.string(frame_id)
        out.raw(self._middle(out.pos))
        out.pack("I", 4, k)
        if k:                                 # a sequence of structs: aligned by its first
            out.pack("", 8)
        head = b"".join(out.parts)[8:]        # after the stamp
        out = _Out(out.pos + 24 * k)
        out.pack("I", 4, 0)                       # colors
        out.string("")                            # texture_resource
        out.stamp(0)                              # texture.header
        out.string("")
        out.string("")                            # texture.format
        out.pack("I", 4, 0)                       # texture.data
        out.pack("I", 4, 0)                       # uv_coordinates
        out.string(self._text)
        out.string("")                            # mesh_resource
        out.string("")                            # mesh_file.filename
        out.pack("I", 4, 0)                       # mesh_file.data
        out.pack("?", 1, False)                   # mesh_use_embedded_materials
        return head, b"".join(out.parts)
