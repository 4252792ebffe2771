"""The CDR codecs against two independent codecs: rosbags' and rclpy's (typesupport)."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from vbench_bag import cdr
from vbench_core import contract

TS = get_typestore(Stores.ROS2_JAZZY)
JS = "sensor_msgs/msg/JointState"
IMU = "sensor_msgs/msg/Imu"


def _ros_joint_state(sec: int, nsec: int, frame: str, names, p, v, e) -> bytes:
    h = TS.types["std_msgs/msg/Header"](
        stamp=TS.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame
    )
    msg = TS.types[JS](
        header=h,
        name=list(names),
        position=np.array(p, float),
        velocity=np.array(v, float),
        effort=np.array(e, float),
    )
    return bytes(TS.serialize_cdr(msg, JS))


CASES = [
    ("actuator", ["actuator"], [0.0123], [-0.5], []),
    ("actuator", ["actuator"], [1.0], [2.0], [3.5e4]),
    ("suspension_base", ["suspension", "tyre"], [0.125, 0.05], [], [0.0, 1.0]),
    ("", [], [], [], []),
    ("odd_len", ["a", "bc", "def"], [1.0, 2.0, 3.0], [4.0], [5.0, 6.0]),
]


@pytest.mark.parametrize("frame,names,p,v,e", CASES)
def test_joint_state_bytes_equal_rosbags(frame, names, p, v, e) -> None:
    codec = cdr.JointStateCodec(frame, names, len(p), len(v), len(e))
    ours = codec.encode(1_765_000_000, 999_999_999, p, v, e)
    assert ours == _ros_joint_state(1_765_000_000, 999_999_999, frame, names, p, v, e)
    got = cdr.decode_joint_state(ours)
    assert got.stamp_ns == 1_765_000_000 * 10**9 + 999_999_999
    assert (got.frame_id, got.name) == (frame, tuple(names))
    assert got.position == tuple(p) and got.velocity == tuple(v) and got.effort == tuple(e)
    assert cdr.stamp_ns(ours) == got.stamp_ns


def test_imu_bytes_equal_rosbags_and_rclpy() -> None:
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu

    vals = [float(i) * 0.25 - 3.0 for i in range(cdr.IMU_DOUBLES)]
    ours = cdr.ImuCodec("sprung_mass").encode(12, 345, vals)
    t = TS.types
    ref = t[IMU](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=12, nanosec=345), frame_id="sprung_mass"
        ),
        orientation=t["geometry_msgs/msg/Quaternion"](*vals[0:4]),
        orientation_covariance=np.array(vals[4:13]),
        angular_velocity=t["geometry_msgs/msg/Vector3"](*vals[13:16]),
        angular_velocity_covariance=np.array(vals[16:25]),
        linear_acceleration=t["geometry_msgs/msg/Vector3"](*vals[25:28]),
        linear_acceleration_covariance=np.array(vals[28:37]),
    )
    assert ours == bytes(TS.serialize_cdr(ref, IMU))
    m = deserialize_message(ours, Imu)
    assert m.linear_acceleration.z == vals[cdr.IMU_LINEAR_ACCEL + 2]
    assert list(m.linear_acceleration_covariance) == vals[28:37]
    assert cdr.decode_imu(ours) == (12 * 10**9 + 345, "sprung_mass", tuple(vals))


def test_rclpy_reads_our_joint_state() -> None:
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    data = cdr.JointStateCodec(contract.DISPLACEMENT.frame_id, ["suspension", "tyre"], 2, 0, 2)
    m = deserialize_message(data.encode(3, 4, [0.1, 0.2], [], [1.0, 0.0]), JointState)
    assert list(m.name) == ["suspension", "tyre"] and list(m.position) == [0.1, 0.2]
    assert list(m.velocity) == [] and list(m.effort) == [1.0, 0.0]


def test_layout_mismatch_and_corrupt_bytes_are_refused() -> None:
    codec = cdr.JointStateCodec("a", ["x"], 1, 1, 0)
    with pytest.raises(cdr.CdrError):
        codec.encode(0, 0, [1.0], [], [])
    good = codec.encode(0, 0, [1.0], [2.0])
    for bad in (good[:-3], b"", b"\x01\x00\x00\x00" + good[4:], good[:9]):
        with pytest.raises(cdr.CdrError):
            cdr.decode_joint_state(bad)
    with pytest.raises(cdr.CdrError):
        cdr.decode_imu(cdr.ImuCodec("f").encode(0, 0, [0.0] * 37)[:-8])


def test_time_bytes_equal_rosbags() -> None:
    t = TS.types["builtin_interfaces/msg/Time"](sec=1_765_000_123, nanosec=4_000_000)
    ref = bytes(TS.serialize_cdr(t, "builtin_interfaces/msg/Time"))
    assert cdr.encode_time(1_765_000_123_004_000_000) == ref
    assert cdr.stamp_ns(ref) == 1_765_000_123_004_000_000


def test_header_stamp_never_raises() -> None:
    js = cdr.JointStateCodec("actuator", ["actuator"], 1, 0, 0).encode(12, 345, (0.5,))
    assert cdr.header_stamp_ns(js) == 12 * 10**9 + 345
    for bad in (
        b"",
        b"\x00\x01\x00\x00",
        js[:11],
        b"\x01\x00" + js[2:],  # big-endian CDR
        b"\x00\x01\x00\x00" + b"\x00" * 4 + (10**9).to_bytes(4, "little"),
    ):
        assert cdr.header_stamp_ns(bad) is None


LOG = "rcl_interfaces/msg/Log"
LOG_CASES = [  # (sec, nanosec, level, name, msg, file, function, line)
    (1_765_000_000, 999_999_999, 20, "console/a1b2", "start", "", "", 0),
    (12, 0, 50, "console/a1b2", "e-stop pressed", "", "", 0),
    (0, 1, 40, "vbench_supervisor", "trip: |a| 52.1 m/s² > 49 (5 g)", "sup.py", "grade", 314),
    (3, 4, 10, "", "", "", "", 0),
    (2**31 - 1, 5, 30, "n" * 7, "m" * 5, "f" * 6, "g" * 1, 2**32 - 1),  # every padding
]


def _rclpy_log(sec: int, nsec: int, level: int, *texts_line: object) -> bytes:
    """The bytes rclpy's typesupport serialises (its padding need not be zero)."""
    from rcl_interfaces.msg import Log
    from rclpy.serialization import serialize_message

    name, msg, file, function, line = texts_line
    m = Log(level=level, name=name, msg=msg, file=file, function=function, line=line)
    m.stamp.sec, m.stamp.nanosec = sec, nsec
    return bytes(serialize_message(m))


@pytest.mark.parametrize("case", LOG_CASES)
def test_log_decodes_as_rosbags_reads_rclpys_bytes(case: tuple) -> None:
    """Bytes that rclpy serialises, decoded by ours and by rosbags' independent deserialiser:
    every field equal; ours encode to rosbags' own bytes, which rclpy reads back."""
    from rcl_interfaces.msg import Log
    from rclpy.serialization import deserialize_message

    sec, nsec, level, name, msg, file, function, line = case
    data = _rclpy_log(*case)
    ref = TS.deserialize_cdr(data, LOG)
    got = cdr.decode_log(data)
    assert got.stamp_ns == ref.stamp.sec * 10**9 + ref.stamp.nanosec == sec * 10**9 + nsec
    assert (got.level, got.name, got.msg) == (ref.level, ref.name, ref.msg) == (level, name, msg)
    assert (got.file, got.function, got.line) == (ref.file, ref.function, ref.line)
    assert (got.file, got.function, got.line) == (file, function, line)
    ours = cdr.encode_log(sec * 10**9 + nsec, level, name, msg, file, function, line)
    assert ours == bytes(TS.serialize_cdr(ref, LOG))
    back = deserialize_message(ours, Log)
    assert (back.stamp.sec, back.stamp.nanosec, back.level, back.msg, back.line) == (
        sec,
        nsec,
        level,
        msg,
        line,
    )


def test_corrupt_log_bytes_are_refused() -> None:
    good = cdr.encode_log(5 * 10**9, 40, "console/x", "trip")
    for bad in (b"", good[:12], good[:-1], b"\x01\x00" + good[2:], good[:20] + b"\xff" * 4):
        with pytest.raises(cdr.CdrError):
            cdr.decode_log(bad)
