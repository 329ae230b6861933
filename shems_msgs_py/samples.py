"""Typed samples of the contract topics and their codecs to and from CDR bytes.

Every Float64MultiArray of the contract starts with ``step`` (control step index k) and ``t``
(simulation time, s); ``layout.dim`` lists the fields in order, one dimension per field with its label
and element count (stride = size), so ``ros2 topic echo`` shows what each number is. The array is the
concatenation of the fields. Decoding checks labels, sizes and finiteness and raises
:class:`SampleError` naming the problem.
"""

from __future__ import annotations

import functools
import itertools
import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from . import cdr


class SampleError(ValueError):
    """A message that does not fit the contract (layout, length, NaN/inf, step)."""


_STEP_TIME = struct.Struct("<2d")  # the first two values of every contract array


class ArrayCodec:
    """Codec of one Float64MultiArray layout: ``fields`` is a sequence of ``(label, size)``."""

    def __init__(self, fields: tuple[tuple[str, int], ...]) -> None:
        self.fields = fields
        self.dims = [(label, size, size) for label, size in fields]
        self.size = sum(size for _, size in fields)
        self._prefix = cdr.float64_array_prefix(self.dims, self.size)
        self._length = len(self._prefix) + 8 * self.size
        self._values = struct.Struct(f"<{self.size}d")
        ends = list(itertools.accumulate(size for _, size in fields))
        self._slices = [slice(end - size, end) for end, (_, size) in zip(ends, fields)]

    def encode(self, values: np.ndarray) -> bytes:
        """CDR bytes of ``values`` (shape (size,))."""
        if values.shape != (self.size,):
            raise SampleError(f"expected {self.size} values, got shape {values.shape}")
        return cdr.encode_float64_array(self._prefix, values)

    def encode_rows(self, values: np.ndarray) -> np.ndarray:
        """The bytes of :meth:`encode` for every row of ``values`` (K, size), as rows (K, length) uint8."""
        if values.ndim != 2 or values.shape[1] != self.size:
            raise SampleError(f"expected rows of {self.size} values, got shape {values.shape}")
        rows = np.empty((values.shape[0], self._length), dtype=np.uint8)
        rows[:, : len(self._prefix)] = np.frombuffer(self._prefix, dtype=np.uint8)
        data = np.ascontiguousarray(values, dtype="<f8")
        rows[:, len(self._prefix) :] = data.view(np.uint8).reshape(values.shape[0], 8 * self.size)
        return rows

    def decode(self, buf: bytes) -> np.ndarray:
        """Validated values of a message."""
        values: Sequence[float]
        if len(buf) == self._length and buf[: len(self._prefix)] == self._prefix:  # the bytes this codec writes
            values = self._values.unpack_from(buf, len(self._prefix))
        else:
            values = self._parse(buf)
        if not all(map(math.isfinite, values)):
            data = np.array(values)
            bad = [label for (label, _), part in zip(self.fields, self.split(data)) if not np.isfinite(part).all()]
            raise SampleError(f"non-finite value in {', '.join(bad)}")
        step = values[0]
        if step < 0 or step != math.floor(step):
            raise SampleError(f"step must be a non-negative integer, got {step}")
        return np.array(values)

    def step_time(self, buf: bytes) -> tuple[float, float]:
        """``step`` and ``t`` (s) of a message of this layout, as they are (unchecked, as are the other values).

        Raises:
            SampleError: the bytes are not a message of this layout (labels, sizes, length).
        """
        if len(buf) == self._length and buf[: len(self._prefix)] == self._prefix:
            step, t = _STEP_TIME.unpack_from(buf, len(self._prefix))
            return step, t
        values = self._parse(buf)
        return values[0], values[1]

    def _parse(self, buf: bytes) -> list[float]:
        """The values of a message in any valid CDR encoding, checked against the layout."""
        try:
            dims, data = cdr.decode_float64_array(buf)
        except cdr.CdrError as exc:
            raise SampleError(f"malformed message: {exc}") from None
        if data.size != self.size:
            raise SampleError(f"wrong length: {data.size} values, expected {self.size}")
        if [(d[0], d[1]) for d in dims] != [tuple(f) for f in self.fields]:
            got = ", ".join(f"{d[0]}[{d[1]}]" for d in dims) or "none"
            raise SampleError(f"unexpected layout: {got}")
        return data.tolist()

    def split(self, data: np.ndarray) -> list[np.ndarray]:
        """The values cut into the fields of the layout."""
        return [data[part] for part in self._slices]


@functools.cache
def _array_fields(cls: type) -> tuple[str, ...]:
    """Names of the array fields of a sample class, after step and t."""
    return tuple(f.name for f in fields(cls))[2:]


@dataclass(frozen=True)
class _Sample:
    step: int  #: control step index k
    t: float  #: simulation time, s

    codec: ClassVar[ArrayCodec]

    def values(self) -> np.ndarray:
        """All fields concatenated in layout order: step, t, then the arrays."""
        names = _array_fields(type(self))  # type: ignore[arg-type]  # mypy: a class object is not Hashable (it is)
        return np.concatenate(([self.step, self.t], *(getattr(self, name) for name in names)))

    def encode(self) -> bytes:
        """CDR bytes of this sample as a std_msgs/Float64MultiArray."""
        return self.codec.encode(self.values())

    @classmethod
    def decode(cls, buf: bytes):
        """The sample in a CDR message; raises :class:`SampleError`."""
        data = cls.codec.decode(buf)
        return cls(int(data[0]), float(data[1]), *cls.codec.split(data)[2:])


@dataclass(frozen=True)
class MountState(_Sample):
    """State of the four mounts at step k.

    z_rel: relative displacement engine side minus body side, deviation from static equilibrium, m.
    zdot_rel: relative velocity, m/s. zdot_engine: absolute vertical velocity of the engine-side
    mount points, m/s (for skyhook laws).
    """

    z_rel: np.ndarray
    zdot_rel: np.ndarray
    zdot_engine: np.ndarray

    codec: ClassVar[ArrayCodec] = ArrayCodec(
        (("step", 1), ("t", 1), ("z_rel:1,2,3,4", 4), ("zdot_rel:1,2,3,4", 4), ("zdot_engine:1,2,3,4", 4))
    )


@dataclass(frozen=True)
class BodyAccel(_Sample):
    """Accelerations at step k: body (z_b'' m/s^2, phi'' rad/s^2 pitch, theta'' rad/s^2 roll) and engine
    (z_e'', phi_e'', theta_e'')."""

    body: np.ndarray
    engine: np.ndarray

    codec: ClassVar[ArrayCodec] = ArrayCodec(
        (("step", 1), ("t", 1), ("body:z_b,phi,theta", 3), ("engine:z_e,phi_e,theta_e", 3))
    )


@dataclass(frozen=True)
class ExcitationSample(_Sample):
    """Inputs at step k: road heights at FL, FR, RL, RR (m); engine F_ez (N), M_ex roll, M_ey pitch (N m)."""

    road: np.ndarray
    engine: np.ndarray

    codec: ClassVar[ArrayCodec] = ArrayCodec(
        (("step", 1), ("t", 1), ("road:fl,fr,rl,rr", 4), ("engine:F_ez,M_ex,M_ey", 3))
    )


@dataclass(frozen=True)
class DampingCommand(_Sample):
    """Semi-active damping c_semi of mounts 1..4 (N s/m), answering the mount state of ``step``."""

    c_semi: np.ndarray

    codec: ClassVar[ArrayCodec] = ArrayCodec((("step", 1), ("t", 1), ("c_semi:1,2,3,4", 4)))
