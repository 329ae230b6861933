"""CDR (XCDR1, little endian) encoding of the three standard message types of the contract.

These bytes are what rclpy publishes for ``std_msgs/Float64MultiArray``, ``std_msgs/String`` and
``rosgraph_msgs/Clock``: the nodes publish and subscribe them raw, the log stores them unchanged.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import numpy as np

_HEADER = b"\x00\x01\x00\x00"  # CDR_LE encapsulation
_U32 = struct.Struct("<I")


class CdrError(ValueError):
    """Bytes that are not a valid message of the expected type."""


def _pad(length: int, align: int) -> bytes:
    return b"\x00" * (-length % align)


def _string(text: str, offset: int) -> bytes:
    raw = text.encode("utf-8") + b"\x00"
    return _pad(offset, 4) + _U32.pack(len(raw)) + raw


def encode_layout(dims: Sequence[tuple[str, int, int]], data_offset: int = 0) -> bytes:
    """The header and ``MultiArrayLayout`` part of a Float64MultiArray (reusable prefix)."""
    body = bytearray(_U32.pack(len(dims)))
    for label, size, stride in dims:
        body += _string(label, len(body))
        body += _pad(len(body), 4) + struct.pack("<II", size, stride)
    body += _pad(len(body), 4) + _U32.pack(data_offset)
    return _HEADER + bytes(body)


def float64_array_prefix(dims: Sequence[tuple[str, int, int]], count: int) -> bytes:
    """Everything of a Float64MultiArray before its ``count`` float64 values (layout, length, padding)."""
    layout = encode_layout(dims)
    offset = len(layout) - 4
    head = _pad(offset, 4) + _U32.pack(count)
    return layout + head + _pad(offset + len(head), 8)


def encode_float64_array(prefix: bytes, data: np.ndarray) -> bytes:
    """A Float64MultiArray from its :func:`float64_array_prefix` and the float64 values."""
    return prefix + np.ascontiguousarray(data, dtype="<f8").tobytes()


def decode_float64_array(buf: bytes) -> tuple[list[tuple[str, int, int]], np.ndarray]:
    """``(dims, data)`` of a Float64MultiArray; raises :class:`CdrError` on malformed bytes."""
    view = memoryview(buf)
    if len(view) < 8 or bytes(view[:2]) != b"\x00\x01":
        raise CdrError("not a little-endian CDR message")
    pos = 4

    def u32() -> int:
        nonlocal pos
        pos += -(pos - 4) % 4
        if pos + 4 > len(view):
            raise CdrError("message ends inside a field")
        (value,) = _U32.unpack_from(view, pos)
        pos += 4
        return value

    n_dims = u32()
    if n_dims > 64:
        raise CdrError(f"implausible dimension count {n_dims}")
    dims = []
    for _ in range(n_dims):
        length = u32()
        if length == 0 or pos + length > len(view):
            raise CdrError("bad string length in layout")
        label = bytes(view[pos : pos + length - 1]).decode("utf-8", errors="replace")
        pos += length
        dims.append((label, u32(), u32()))
    u32()  # data_offset
    count = u32()
    pos += -(pos - 4) % 8
    if pos + 8 * count > len(view):
        raise CdrError(f"data has {count} elements but the message is too short")
    data = np.frombuffer(view, dtype="<f8", count=count, offset=pos).astype(float)
    return dims, data


def encode_string(text: str) -> bytes:
    """A std_msgs/String."""
    return _HEADER + _string(text, 0)


def decode_string(buf: bytes) -> str:
    """Text of a std_msgs/String; raises :class:`CdrError` on malformed bytes."""
    if len(buf) < 8 or buf[:2] != b"\x00\x01":
        raise CdrError("not a little-endian CDR message")
    (length,) = _U32.unpack_from(buf, 4)
    if length == 0 or 8 + length > len(buf):
        raise CdrError("bad string length")
    return buf[8 : 8 + length - 1].decode("utf-8")


def encode_clock(nanoseconds: int) -> bytes:
    """A rosgraph_msgs/Clock at ``nanoseconds`` of simulation time."""
    return _HEADER + struct.pack("<iI", *divmod(nanoseconds, 1_000_000_000))


#: builtin_interfaces/Time after the encapsulation header: sec int32, nanosec uint32, little endian
_CLOCK_ROW = np.dtype([("header", "u1", (4,)), ("sec", "<i4"), ("nanosec", "<u4")])


def encode_clocks(nanoseconds: np.ndarray) -> np.ndarray:
    """:func:`encode_clock` of every time (K,) >= 0, ns: the messages' bytes as rows (K, 12) uint8."""
    rows = np.empty(len(nanoseconds), dtype=_CLOCK_ROW)
    rows["header"] = np.frombuffer(_HEADER, dtype=np.uint8)
    rows["sec"], rows["nanosec"] = np.divmod(np.asarray(nanoseconds, dtype=np.int64), 1_000_000_000)
    return rows.view(np.uint8).reshape(len(rows), _CLOCK_ROW.itemsize)


def decode_clock(buf: bytes) -> int:
    """Nanoseconds of a rosgraph_msgs/Clock."""
    if len(buf) < 12:
        raise CdrError("clock message too short")
    sec, nsec = struct.unpack_from("<iI", buf, 4)
    return sec * 1_000_000_000 + nsec
