"""Protobuf encoding of a block of guidance ticks at once: the log's per-tick messages.

A flight logs a ``rosefly.VehicleState`` per vehicle and tick, and a ``foxglove.LocationFix`` and a
``foxglove.FrameTransform`` for some of them (:mod:`.schema`). Building them one at a time as
protobuf objects took about 10 us per tick, most of a guidance tick's cost; here a block of ticks
is encoded with NumPy: every double field is a one- or two-byte tag and eight little-endian
bytes at a fixed place in a fixed-size record, so the records of a whole block are one array
filled column by column, and each message is a slice of its bytes (plus, for the foxglove
messages, the varint-encoded timestamp and the frame names).

The wire format is protobuf's (proto3): double fields are written even when they are 0, which
every protobuf decoder reads as the same value as an absent field; varints are minimal. The
foxglove schemas are the SDK's own (``LocationFix.get_schema()``), so Foxglove and Rerun read the
messages as before.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

__all__ = ["varint", "StateEncoder", "timestamp_bytes", "LocationEncoder", "TransformEncoder",
           "attitude_quaternions"]

_WIRE_64BIT = 1
_WIRE_LENGTH = 2


def varint(value: int) -> bytes:
    """Minimal protobuf varint of a non-negative integer."""
    if value < 0:
        raise ValueError(f"a varint holds an integer >= 0, got {value!r}")
    out = bytearray()
    while value >= 0x80:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def _tag(number: int, wire: int) -> bytes:
    return varint(number << 3 | wire)


def _length_delimited(number: int, payload: bytes) -> bytes:
    return _tag(number, _WIRE_LENGTH) + varint(len(payload)) + payload


class _DoubleRecords:
    """Fixed-size records of double fields: the tags are constant, the values fill in by columns.

    Parameters
    ----------
    numbers : sequence of int
        The field number of each value column, in column order.
    """

    def __init__(self, numbers: Sequence[int]) -> None:
        template = bytearray()
        offsets = []
        for number in numbers:
            template += _tag(number, _WIRE_64BIT)
            offsets.append(len(template))
            template += bytes(8)
        self.size = len(template)
        self._template = np.frombuffer(bytes(template), np.uint8)
        # destination byte of each value byte, columns in order
        self._where = (np.asarray(offsets)[:, None] + np.arange(8)[None, :]).ravel()
        self.columns = len(numbers)

    def encode(self, values: np.ndarray) -> list[bytes]:
        """One record per row of ``values`` (an ``(n, columns)`` float array), as bytes."""
        n = len(values)
        block = np.empty((n, self.size), np.uint8)
        block[:] = self._template
        block[:, self._where] = np.ascontiguousarray(values, dtype="<f8").view(np.uint8).reshape(n, -1)
        data = block.tobytes()
        size = self.size
        return [data[i:i + size] for i in range(0, n * size, size)]


class StateEncoder:
    """``rosefly.VehicleState`` messages: every field a double, numbered 1, 2, ... in order.

    Parameters
    ----------
    fields : int
        Number of fields.
    """

    def __init__(self, fields: int) -> None:
        self._records = _DoubleRecords(range(1, fields + 1))

    def encode(self, rows: np.ndarray) -> list[bytes]:
        """One message per row of the ``(n, fields)`` array ``rows``."""
        return self._records.encode(rows)


_NS_PER_S = 1_000_000_000


@functools.lru_cache(maxsize=4096)
def _field_varint(prefix: bytes, value: int) -> bytes:
    """A varint field (its tag ``prefix``), or nothing for 0 (proto3 leaves zeros out)."""
    return prefix + varint(value) if value else b""


def timestamp_bytes(ns: int) -> bytes:
    """A ``google.protobuf.Timestamp`` (seconds, nanos; zeros omitted) of a time in ns >= 0."""
    seconds, nanos = divmod(ns, _NS_PER_S)
    # ticks repeat their nanos every second and their seconds for a second: both pieces are cached
    return _field_varint(b"\x08", seconds) + _field_varint(b"\x10", nanos)


class LocationEncoder:
    """``foxglove.LocationFix`` messages of one vehicle: latitude 1, longitude 2, altitude 3 (doubles),
    timestamp 6 and frame_id 7.

    Parameters
    ----------
    frame_id : str
        The vehicle's name.
    """

    def __init__(self, frame_id: str) -> None:
        self._records = _DoubleRecords((1, 2, 3))
        self._frame = _length_delimited(7, frame_id.encode("utf-8"))

    def encode(self, stamps: Sequence[bytes], lat_lon_alt: np.ndarray) -> list[bytes]:
        """One message per row of the ``(n, 3)`` array (deg, deg, m), with its timestamp's bytes."""
        frame = self._frame
        return [fixed + b"\x32" + varint(len(stamp)) + stamp + frame
                for fixed, stamp in zip(self._records.encode(lat_lon_alt), stamps, strict=True)]


class TransformEncoder:
    """``foxglove.FrameTransform`` messages of one vehicle: timestamp 1, parent_frame_id 2,
    child_frame_id 3, translation 4 (``Vector3`` x, y, z) and rotation 5 (``Quaternion`` x, y, z, w).

    Parameters
    ----------
    parent, child : str
        Frame names.
    """

    def __init__(self, parent: str, child: str) -> None:
        self._names = _length_delimited(2, parent.encode("utf-8")) + _length_delimited(3, child.encode("utf-8"))
        self._translation = _DoubleRecords((1, 2, 3))
        self._rotation = _DoubleRecords((1, 2, 3, 4))
        self._translation_head = _tag(4, _WIRE_LENGTH) + varint(self._translation.size)
        self._rotation_head = _tag(5, _WIRE_LENGTH) + varint(self._rotation.size)

    def encode(self, stamps: Sequence[bytes], translations: np.ndarray, rotations: np.ndarray) -> list[bytes]:
        """One message per row: translation ``(n, 3)`` m, rotation ``(n, 4)`` quaternion (x, y, z, w)."""
        head = self._names + self._translation_head
        rotation_head = self._rotation_head
        return [b"\x0a" + varint(len(stamp)) + stamp + head + t + rotation_head + r
                for stamp, t, r in zip(stamps, self._translation.encode(translations),
                                       self._rotation.encode(rotations), strict=True)]


def attitude_quaternions(heading: np.ndarray, pitch: np.ndarray, bank: np.ndarray) -> np.ndarray:
    """Body-to-ENU rotations as unit quaternions ``(x, y, z, w)``, one row per attitude (rad).

    The array form of :func:`rosefly.sim.logs.writer.attitude_quaternion` (see there): intrinsic
    z-y-x, yaw ``pi/2 - heading``, then ``-pitch`` about the left wing, then ``+bank`` about the nose.
    """
    half_yaw, half_pitch, half_roll = 0.5 * (0.5 * math.pi - heading), -0.5 * pitch, 0.5 * bank
    cy, sy = np.cos(half_yaw), np.sin(half_yaw)
    cp, sp = np.cos(half_pitch), np.sin(half_pitch)
    cr, sr = np.cos(half_roll), np.sin(half_roll)
    return np.column_stack((sr * cp * cy - cr * sp * sy,
                            cr * sp * cy + sr * cp * sy,
                            cr * cp * sy - sr * sp * cy,
                            cr * cp * cy + sr * sp * sy))
