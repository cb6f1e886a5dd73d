"""The block encoder of the log's per-tick messages against protobuf's own encoders and decoders."""

from __future__ import annotations

import math

import numpy as np
import pytest
from foxglove.messages import FrameTransform, LocationFix, Quaternion, Timestamp, Vector3
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.internal.encoder import _VarintBytes

from rosefly.sim.logs.encoding import (LocationEncoder, StateEncoder, TransformEncoder, attitude_quaternions,
                                       timestamp_bytes, varint)
from rosefly.sim.logs.schema import STATE_FIELDS, message_types
from rosefly.sim.logs.writer import attitude_quaternion


def _classes(schema) -> dict[str, type]:
    """Message classes of a foxglove schema (its FileDescriptorSet), by full name."""
    pool = descriptor_pool.DescriptorPool()
    for file_proto in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.Add(file_proto)
    return {name: message_factory.GetMessageClass(pool.FindMessageTypeByName(name))
            for name in ("foxglove.LocationFix", "foxglove.FrameTransform") if _has(pool, name)}


def _has(pool, name: str) -> bool:
    try:
        pool.FindMessageTypeByName(name)
        return True
    except KeyError:
        return False


def _bits(a) -> np.ndarray:
    return np.asarray(a, dtype=float).view(np.uint64)


def test_varints_are_protobufs() -> None:
    for value in (0, 1, 127, 128, 300, 16383, 16384, 2**31 - 1, 2**32, 10**18, 2**63 - 1):
        assert varint(value) == _VarintBytes(value)
    with pytest.raises(ValueError):
        varint(-1)


def _values(rng: np.random.Generator, n: int, columns: int) -> np.ndarray:
    values = rng.normal(0.0, 1e3, (n, columns))
    values[0, :] = 0.0  # zeros: written, and read as zeros
    values[1, 1:4] = (-0.0, math.nan, math.inf)
    values[2, 1:3] = (-math.inf, 5e-324)
    return values


def test_state_messages_decode_to_the_bits_written() -> None:
    state_class = message_types(STATE_FIELDS).state
    rows = _values(np.random.default_rng(1), 40, len(STATE_FIELDS))
    encoded = StateEncoder(len(STATE_FIELDS)).encode(rows)
    assert len(encoded) == len(rows)
    decoded = np.array([[getattr(state_class.FromString(m), f) for f in STATE_FIELDS] for m in encoded])
    np.testing.assert_array_equal(_bits(decoded), _bits(rows))
    # a finite row encodes as protobuf's own serialiser does, but for the zeros it leaves out
    row = rows[5]
    assert state_class.FromString(encoded[5]) == state_class(**dict(zip(STATE_FIELDS, row.tolist())))


@pytest.mark.parametrize("ns", [0, 1, 999_999_999, 1_000_000_000, 200_000_000, 427_000_000_000, 2**40 + 12345])
def test_timestamps_are_those_of_the_sdk(ns: int) -> None:
    classes = _classes(LocationFix.get_schema())
    sdk = LocationFix(timestamp=Timestamp(sec=ns // 10**9, nsec=ns % 10**9), frame_id="v").encode()
    ours = LocationEncoder("v").encode([timestamp_bytes(ns)], np.zeros((1, 3)))[0]
    fix, theirs = classes["foxglove.LocationFix"].FromString(ours), classes["foxglove.LocationFix"].FromString(sdk)
    assert (fix.timestamp.seconds, fix.timestamp.nanos) == divmod(ns, 10**9)
    assert fix == theirs


def test_location_fixes_decode_as_the_sdks_own() -> None:
    classes = _classes(LocationFix.get_schema())
    rng = np.random.default_rng(2)
    lat_lon_alt = np.column_stack([rng.uniform(-90, 90, 30), rng.uniform(-180, 180, 30), rng.uniform(0, 5e3, 30)])
    lat_lon_alt[0] = 0.0
    times = [round(t * 1e9) for t in np.arange(30) * 0.2]
    ours = LocationEncoder("uav_1.a-b").encode([timestamp_bytes(t) for t in times], lat_lon_alt)
    for t, (lat, lon, alt), message in zip(times, lat_lon_alt, ours):
        sdk = LocationFix(timestamp=Timestamp(sec=t // 10**9, nsec=t % 10**9), frame_id="uav_1.a-b", latitude=lat,
                          longitude=lon, altitude=alt).encode()
        cls = classes["foxglove.LocationFix"]
        assert cls.FromString(message) == cls.FromString(sdk)


def test_frame_transforms_decode_as_the_sdks_own() -> None:
    classes = _classes(FrameTransform.get_schema())
    rng = np.random.default_rng(3)
    n = 30
    heading, pitch, bank = rng.uniform(-math.pi, math.pi, n), rng.uniform(-0.5, 0.5, n), rng.uniform(-1.0, 1.0, n)
    translations = rng.normal(0.0, 1e4, (n, 3))
    translations[0] = 0.0
    rotations = attitude_quaternions(heading, pitch, bank)
    times = [round(t * 1e9) for t in np.arange(n) * 0.2 + 3.0]
    ours = TransformEncoder("enu", "uav2").encode([timestamp_bytes(t) for t in times], translations, rotations)
    cls = classes["foxglove.FrameTransform"]
    for i, message in enumerate(ours):
        # the quaternion of the array form against the scalar one: 1e-15 observed (libm against NumPy's sin/cos)
        scalar = attitude_quaternion(heading[i], pitch[i], bank[i])
        np.testing.assert_allclose(rotations[i], scalar, rtol=0.0, atol=4e-16)
        t = times[i]
        x, y, z = translations[i]
        qx, qy, qz, qw = rotations[i]
        sdk = FrameTransform(timestamp=Timestamp(sec=t // 10**9, nsec=t % 10**9), parent_frame_id="enu",
                             child_frame_id="uav2", translation=Vector3(x=x, y=y, z=z),
                             rotation=Quaternion(x=qx, y=qy, z=qz, w=qw)).encode()
        assert cls.FromString(message) == cls.FromString(sdk)
