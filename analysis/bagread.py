"""Read vbench bags back into numpy arrays (pure Python + numpy; no rclpy).

``load(path)`` accepts a bag folder or a bare ``.mcap`` and returns, per contract stream
topic, the sample stamps (ns) and the data fields as arrays. Messages are decoded from their
CDR bytes at the fixed layout of our contract types (a JointState or Imu with a std_msgs/Header),
not through a generic deserializer.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bench_nodes import contract
from bench_nodes.errors import VbenchError


class BagReadError(VbenchError):
    """A bag cannot be read: not found, not MCAP, truncated, wrong profile, missing channel."""


def _align(off: int, n: int) -> int:
    # CDR alignment is relative to the end of the 4-byte encapsulation header
    return off + (-(off - 4)) % n


def _string(buf: bytes, off: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", buf, off)
    return buf[off + 4 : off + 4 + n - 1].decode(), off + 4 + n


def _header(buf: bytes) -> tuple[int, int]:
    sec, nsec = struct.unpack_from("<iI", buf, 4)
    _, off = _string(buf, 12)
    return sec * 1_000_000_000 + nsec, off


def _doubles(buf: bytes, off: int) -> tuple[tuple[float, ...], int]:
    off = _align(off, 4)
    (n,) = struct.unpack_from("<I", buf, off)
    off += 4
    if n:
        off = _align(off, 8)
    return struct.unpack_from(f"<{n}d", buf, off), off + 8 * n


def decode_joint_state(
    buf: bytes,
) -> tuple[int, tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """(stamp ns, position, velocity, effort) of a sensor_msgs/JointState CDR message."""
    stamp, off = _header(buf)
    off = _align(off, 4)
    (n,) = struct.unpack_from("<I", buf, off)
    off += 4
    for _ in range(n):
        off = _align(off, 4)
        _, off = _string(buf, off)
    pos, off = _doubles(buf, off)
    vel, off = _doubles(buf, off)
    eff, off = _doubles(buf, off)
    return stamp, pos, vel, eff


def decode_imu(buf: bytes) -> tuple[int, tuple[float, float, float], float]:
    """(stamp ns, linear acceleration xyz, linear_acceleration_covariance[0]) of an Imu."""
    stamp, off = _header(buf)
    off = _align(off, 8)
    # orientation (4 d), orientation_covariance (9 d), angular_velocity (3 d), its cov (9 d)
    off += 8 * (4 + 9 + 3 + 9)
    acc = struct.unpack_from("<3d", buf, off)
    (cov0,) = struct.unpack_from("<d", buf, off + 24)
    return stamp, acc, cov0


@dataclass(frozen=True)
class Bag:
    """A loaded bag: per topic, stamps (ns) and fields; plus the run metadata."""

    path: Path
    run: dict[str, str]
    stamps: dict[str, np.ndarray]
    fields: dict[str, dict[str, np.ndarray]]

    def integrity(self) -> dict[str, Any]:
        """The recorder's integrity report (empty if absent)."""
        text = self.run.get("integrity", "")
        return json.loads(text) if text else {}


def mcap_path(path: Path) -> Path:
    """The MCAP file of a bag folder (or the file itself)."""
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if not files:
            raise BagReadError(f"'{path}' holds no .mcap file")
        return files[0]
    if not path.exists():
        raise BagReadError(f"'{path}' not found")
    return path


def load(path: str | Path) -> Bag:
    """Load a vbench bag (folder or .mcap).

    Raises:
        BagReadError: not found, not MCAP, truncated (suggesting ``vbench bag recover``), of
            another profile, or missing a contract stream channel.
    """
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    p = mcap_path(Path(path))
    try:
        with open(p, "rb") as fh:
            head = fh.read(8)
            if head != b"\x89MCAP0\r\n":
                raise BagReadError(f"'{p}' is not an MCAP file")
            fh.seek(0)
            reader = make_reader(fh)
            header = reader.get_header()
            if header.profile != "ros2":
                raise BagReadError(f"'{p}' has MCAP profile {header.profile!r}, not 'ros2'")
            summary = reader.get_summary()
            if summary is None:
                raise BagReadError(f"'{p}' is truncated (no summary); run 'vbench bag recover'")
            topics = {c.topic for c in summary.channels.values()}
            streams = [
                t
                for t in (
                    contract.ACTUATOR_SETPOINT,
                    contract.ACTUATOR_FEEDBACK,
                    contract.ACCELEROMETER,
                    contract.DISPLACEMENT,
                )
            ]
            missing = [t.name for t in streams if t.name not in topics]
            if missing:
                raise BagReadError(f"'{p}' has no channel {missing[0]}")
            run: dict[str, str] = {}
            for rec in reader.iter_metadata():
                if rec.name == "vbench.run":
                    run = dict(rec.metadata)
            raw: dict[str, list[Any]] = {t.name: [] for t in streams}
            fh.seek(0)
            reader = make_reader(fh)
            for _, ch, msg in reader.iter_messages(
                topics=[t.name for t in streams], log_time_order=False
            ):
                raw[ch.topic].append(msg.data)
    except BagReadError:
        raise
    except (McapError, struct.error, OSError, EOFError, ValueError) as exc:
        raise BagReadError(
            f"'{p}' is corrupted or truncated ({type(exc).__name__}); run 'vbench bag recover'"
        ) from None
    stamps: dict[str, np.ndarray] = {}
    fields: dict[str, dict[str, np.ndarray]] = {}
    try:
        for t in streams:
            if t is contract.ACCELEROMETER:
                dec = [decode_imu(b) for b in raw[t.name]]
                stamps[t.name] = np.array([d[0] for d in dec], dtype=np.int64)
                fields[t.name] = {
                    "accel": np.array([d[1] for d in dec]).reshape(-1, 3),
                    "cov0": np.array([d[2] for d in dec]),
                }
            else:
                dec = [decode_joint_state(b) for b in raw[t.name]]
                stamps[t.name] = np.array([d[0] for d in dec], dtype=np.int64)
                fields[t.name] = {
                    "position": _stack([d[1] for d in dec]),
                    "velocity": _stack([d[2] for d in dec]),
                    "effort": _stack([d[3] for d in dec]),
                }
    except (struct.error, UnicodeDecodeError, IndexError) as exc:
        raise BagReadError(f"'{p}': a message does not decode ({exc})") from None
    order = {k: np.argsort(v, kind="stable") for k, v in stamps.items()}
    stamps = {k: v[order[k]] for k, v in stamps.items()}
    fields = {k: {f: a[order[k]] for f, a in d.items()} for k, d in fields.items()}
    return Bag(p, run, stamps, fields)


def _stack(rows: list[tuple[float, ...]]) -> np.ndarray:
    width = max((len(r) for r in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out
