"""CDR (XCDR1, little endian) codecs for the contract's stream types, without rclpy.

The nodes publish pre-encoded bytes (``Publisher.publish(bytes)``) and take raw bytes from
their subscriptions: building, converting and deserialising Python message objects costs
more than the rest of a sample's work. The layouts follow the OMG CDR rules that Fast DDS
applies to ROS 2 messages: a 4-byte encapsulation header (``00 01 00 00``, CDR_LE), then the
payload with every primitive aligned to its size relative to the payload start; strings are
a uint32 length (including the NUL), the bytes and a NUL; sequences are a uint32 count and the
elements. Fixed arrays (``float64[9]``) have no count.

Only the types on the contract's streams are covered: ``sensor_msgs/JointState``,
``sensor_msgs/Imu`` and ``builtin_interfaces/Time``, and the event log's
``rcl_interfaces/Log``. Tests compare both directions with the independent ``rosbags`` codec
and with rclpy's own (de)serialiser.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

from vbench_core.errors import VbenchError

ENCAPSULATION = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
IMU_DOUBLES = 37  # orientation 4 + cov 9, angular velocity 3 + cov 9, linear accel 3 + cov 9
IMU_LINEAR_ACCEL = 4 + 9 + 3 + 9  # index of linear_acceleration.x among the 37 doubles


class CdrError(VbenchError):
    """Bytes that do not decode as the expected type."""


def _pad(pos: int, align: int) -> int:
    return (-pos) % align


def _string(s: str, pos: int) -> bytes:
    """The CDR bytes of a string that starts at payload offset ``pos`` (padding included)."""
    raw = s.encode() + b"\x00"
    return b"\x00" * _pad(pos, 4) + _U32.pack(len(raw)) + raw


class _Layout:
    """Builds a fixed layout: constant byte runs between variable primitive fields."""

    def __init__(self) -> None:
        self.fmt = ["<"]
        self.consts: list[bytes] = []
        self.pos = 0  # payload offset
        self._run = b""

    def const(self, b: bytes) -> None:
        self._run += b
        self.pos += len(b)

    def align(self, n: int) -> None:
        self.const(b"\x00" * _pad(self.pos, n))

    def var(self, fmt: str, nbytes: int, align: int) -> None:
        """Reserve a variable field of ``nbytes`` (struct code ``fmt``) aligned to ``align``."""
        if nbytes == 0:
            return
        self.align(align)
        self._flush()
        self.fmt.append(fmt)
        self.pos += nbytes

    def _flush(self) -> None:
        self.fmt.append(f"{len(self._run)}s")
        self.consts.append(self._run)
        self._run = b""

    def finish(self) -> struct.Struct:
        self._flush()
        return struct.Struct("".join(self.fmt))


class JointStateCodec:
    """Encodes ``sensor_msgs/JointState`` with a fixed frame, joint names and array lengths.

    ``encode(sec, nanosec, position, velocity, effort)`` returns the serialized message.
    """

    def __init__(self, frame_id: str, names: Sequence[str], n_pos: int, n_vel: int, n_eff: int):
        lay = _Layout()
        lay.const(ENCAPSULATION)
        lay.pos = 0  # alignment counts from the payload start
        lay.var("iI", 8, 4)  # the stamp
        lay.const(_string(frame_id, lay.pos))
        lay.align(4)
        lay.const(_U32.pack(len(names)))
        for n in names:
            lay.const(_string(n, lay.pos))
        self.counts = (n_pos, n_vel, n_eff)
        for count in self.counts:
            lay.align(4)
            lay.const(_U32.pack(count))
            lay.var(f"{count}d", 8 * count, 8)
        self._s = lay.finish()
        self._c = lay.consts
        self.size = self._s.size

    def encode(
        self,
        sec: int,
        nanosec: int,
        position: Sequence[float] = (),
        velocity: Sequence[float] = (),
        effort: Sequence[float] = (),
    ) -> bytes:
        """Serialized bytes (encapsulation header included)."""
        if (len(position), len(velocity), len(effort)) != self.counts:
            raise CdrError(
                f"JointState arrays {(len(position), len(velocity), len(effort))} "
                f"do not match the layout {self.counts}"
            )
        c = self._c
        args: list[object] = [c[0], sec, nanosec, c[1]]
        i = 2
        for vals in (position, velocity, effort):
            if vals:
                args.extend(vals)
                args.append(c[i])
                i += 1
        return self._s.pack(*args)


class ImuCodec:
    """Encodes ``sensor_msgs/Imu`` with a fixed frame: ``encode(sec, nanosec, doubles37)``,
    the 37 doubles in field order (orientation, its covariance, angular velocity, its
    covariance, linear acceleration, its covariance)."""

    def __init__(self, frame_id: str):
        lay = _Layout()
        lay.const(ENCAPSULATION)
        lay.pos = 0
        lay.var("iI", 8, 4)
        lay.const(_string(frame_id, lay.pos))
        lay.var(f"{IMU_DOUBLES}d", 8 * IMU_DOUBLES, 8)
        self._s = lay.finish()
        self._c = lay.consts
        self.size = self._s.size

    def encode(self, sec: int, nanosec: int, doubles: Sequence[float]) -> bytes:
        """Serialized bytes (encapsulation header included)."""
        if len(doubles) != IMU_DOUBLES:
            raise CdrError(f"Imu needs {IMU_DOUBLES} doubles, got {len(doubles)}")
        return self._s.pack(self._c[0], sec, nanosec, self._c[1], *doubles, self._c[2])


@dataclass(frozen=True)
class JointStateView:
    """A decoded JointState (stamp in ns)."""

    stamp_ns: int
    frame_id: str
    name: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


def _header(data: bytes) -> tuple[int, str, int]:
    """Stamp (ns), frame id and the payload offset after the header."""
    if len(data) < 16 or data[:2] != ENCAPSULATION[:2]:
        raise CdrError("not a little-endian CDR message")
    sec, nsec = _STAMP.unpack_from(data, 4)
    frame, pos = _read_string(data, 8)
    return sec * 1_000_000_000 + nsec, frame, pos


def _read_string(data: bytes, pos: int) -> tuple[str, int]:
    """A string at payload offset ``pos`` (before padding); returns it and the next offset."""
    pos += _pad(pos, 4)
    (n,) = _U32.unpack_from(data, 4 + pos)
    end = 4 + pos + 4 + n
    if n < 1 or end > len(data) or data[end - 1] != 0:
        raise CdrError("bad CDR string")
    return data[4 + pos + 4 : end - 1].decode(), pos + 4 + n


def _read_doubles(data: bytes, pos: int) -> tuple[tuple[float, ...], int]:
    pos += _pad(pos, 4)
    (n,) = _U32.unpack_from(data, 4 + pos)
    pos += 4
    if n == 0:
        return (), pos
    pos += _pad(pos, 8)
    if 4 + pos + 8 * n > len(data):
        raise CdrError("CDR sequence runs past the end")
    return struct.unpack_from(f"<{n}d", data, 4 + pos), pos + 8 * n


def decode_joint_state(data: bytes) -> JointStateView:
    """Decode a serialized ``sensor_msgs/JointState``."""
    try:
        stamp, frame, pos = _header(data)
        pos += _pad(pos, 4)
        (n,) = _U32.unpack_from(data, 4 + pos)
        pos += 4
        if n > len(data):
            raise CdrError("bad CDR name count")
        names = []
        for _ in range(n):
            s, pos = _read_string(data, pos)
            names.append(s)
        p, pos = _read_doubles(data, pos)
        v, pos = _read_doubles(data, pos)
        e, pos = _read_doubles(data, pos)
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f"truncated or corrupt JointState ({exc})") from None
    return JointStateView(stamp, frame, tuple(names), p, v, e)


def joint_state_fields(data: bytes) -> tuple[tuple[int, int], ...]:
    """Byte offsets (in ``data``) and counts of the position, velocity and effort doubles of a
    serialized JointState: the layout every message of a fixed-shape stream shares."""
    try:
        _, _, pos = _header(data)
        pos += _pad(pos, 4)
        (n,) = _U32.unpack_from(data, 4 + pos)
        pos += 4
        for _ in range(min(n, len(data))):
            _, pos = _read_string(data, pos)
        out = []
        for _ in range(3):
            pos += _pad(pos, 4)
            (count,) = _U32.unpack_from(data, 4 + pos)
            pos += 4
            if count:
                pos += _pad(pos, 8)
            out.append((4 + pos, count))
            pos += 8 * count
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f"truncated or corrupt JointState ({exc})") from None
    if 4 + pos > len(data):
        raise CdrError("JointState sequence runs past the end")
    return tuple(out)


def imu_doubles_offset(data: bytes) -> int:
    """Byte offset (in ``data``) of the 37 doubles of a serialized Imu."""
    _, _, pos = _header(data)
    pos += _pad(pos, 8)
    if 4 + pos + 8 * IMU_DOUBLES > len(data):
        raise CdrError("truncated Imu")
    return 4 + pos


def decode_imu(data: bytes) -> tuple[int, str, tuple[float, ...]]:
    """Decode a serialized ``sensor_msgs/Imu``: stamp (ns), frame id and the 37 doubles."""
    try:
        stamp, frame, pos = _header(data)
        pos += _pad(pos, 8)
        if 4 + pos + 8 * IMU_DOUBLES > len(data):
            raise CdrError("truncated Imu")
        return stamp, frame, struct.unpack_from(f"<{IMU_DOUBLES}d", data, 4 + pos)
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f"truncated or corrupt Imu ({exc})") from None


_TIME = struct.Struct("<4siI")


def encode_time(stamp_ns: int) -> bytes:
    """Serialized ``builtin_interfaces/Time`` for a stamp in ns."""
    return _TIME.pack(ENCAPSULATION, *divmod(stamp_ns, 1_000_000_000))


def stamp_ns(data: bytes) -> int:
    """The header stamp (ns) of any serialized message that starts with a std_msgs/Header."""
    sec, nsec = _STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nsec


def header_stamp_ns(data: bytes) -> int | None:
    """:func:`stamp_ns`, or None for bytes that cannot hold a little-endian CDR header (too
    short, another encapsulation, nanoseconds out of range); never raises. Only for types that
    begin with a std_msgs/Header (:func:`vbench_bag.msgdefs.starts_with_header`)."""
    if len(data) < 12 or data[:2] != ENCAPSULATION[:2]:
        return None
    sec, nsec = _STAMP.unpack_from(data, 4)
    if nsec >= 1_000_000_000:
        return None
    return sec * 1_000_000_000 + nsec


_LOG_HEAD = struct.Struct("<4siIB")  # encapsulation, stamp sec, nanosec, level


@dataclass(frozen=True)
class LogView:
    """A decoded ``rcl_interfaces/Log`` (stamp in ns; ``level`` 10-50, see its constants)."""

    stamp_ns: int
    level: int
    name: str
    msg: str
    file: str
    function: str
    line: int


def encode_log(
    stamp_ns: int,
    level: int,
    name: str,
    msg: str,
    file: str = "",
    function: str = "",
    line: int = 0,
) -> bytes:
    """Serialized ``rcl_interfaces/Log``: stamp (ns), level (uint8), the logger's name, the
    message, the source file and function, and the line (uint32)."""
    out = _LOG_HEAD.pack(ENCAPSULATION, *divmod(stamp_ns, 1_000_000_000), level)
    for s in (name, msg, file, function):
        out += _string(s, len(out) - 4)
    return out + b"\x00" * _pad(len(out) - 4, 4) + _U32.pack(line)


def decode_log(data: bytes) -> LogView:
    """Decode a serialized ``rcl_interfaces/Log``.

    Raises:
        CdrError: not little-endian CDR, truncated, or a string that does not decode.
    """
    if len(data) < _LOG_HEAD.size or data[:2] != ENCAPSULATION[:2]:
        raise CdrError("not a little-endian CDR message")
    try:
        _, sec, nsec, level = _LOG_HEAD.unpack_from(data)
        pos = _LOG_HEAD.size - 4
        texts = []
        for _ in range(4):  # name, msg, file, function
            s, pos = _read_string(data, pos)
            texts.append(s)
        pos += _pad(pos, 4)
        (line,) = _U32.unpack_from(data, 4 + pos)
    except (struct.error, UnicodeDecodeError) as exc:
        raise CdrError(f"truncated or corrupt Log ({exc})") from None
    return LogView(sec * 1_000_000_000 + nsec, level, *texts, line)
