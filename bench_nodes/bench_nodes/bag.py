"""rosbag2-style bags written from raw CDR bytes: a folder with ``metadata.yaml`` (version 9)
and ``<name>_0.mcap`` (profile ``ros2``), and their recovery after a crash. No rclpy.

The MCAP holds one ``ros2msg`` schema per type (the full concatenated definition from the
installed ``.msg`` files), one ``cdr`` channel per topic with ``offered_qos_profiles`` and
``topic_type_hash`` metadata, messages with log time = receive time and publish time = sample
time, a ``rosbag2`` metadata record (at open and again at close) and a ``vbench.run`` record
with the run's configs and outcome. zstd chunks are closed at least every ``flush_s`` seconds,
so that a crash loses no more than that.
"""

from __future__ import annotations

import io
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer

from bench_nodes import contract
from bench_nodes.errors import VbenchError
from bench_nodes.msgdefs import schema_text, type_hash

ROSBAG2_VERSION = 9
INFINITE = {"sec": 9223372036, "nsec": 854775807}
CHUNK_BYTES = 256 * 1024
FLUSH_S = 0.1


class RecordingError(VbenchError):
    """A bag cannot be written, read or recovered."""


def qos_profiles(q: contract.QosSpec) -> list[dict[str, Any]]:
    """The topic's offered QoS in rosbag2 version-9 form."""
    return [
        {
            "history": "keep_last",
            "depth": q.depth,
            "reliability": q.reliability,
            "durability": q.durability,
            "deadline": dict(INFINITE),
            "lifespan": dict(INFINITE),
            "liveliness": "automatic",
            "liveliness_lease_duration": dict(INFINITE),
            "avoid_ros_namespace_conventions": False,
        }
    ]


def mcap_name(folder: Path) -> Path:
    """The bag's MCAP file: ``<folder>/<folder name>_0.mcap``."""
    return folder / f"{folder.name}_0.mcap"


@dataclass
class TopicStats:
    """What arrived on one topic."""

    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None


@dataclass
class BagWriter:
    """Write a rosbag2 bag from raw CDR messages; never overwrites an existing bag."""

    folder: Path
    topics: tuple[contract.Topic, ...]
    run_info: dict[str, str]
    stats: dict[str, TopicStats] = field(default_factory=dict)
    _ids: dict[str, int] = field(default_factory=dict)
    _last_flush: float = 0.0

    def __post_init__(self) -> None:
        if self.folder.exists():
            raise RecordingError(f"bag '{self.folder}' exists; refusing to overwrite it")
        try:
            self.folder.mkdir(parents=True)
            self._fh = open(mcap_name(self.folder), "xb")  # noqa: SIM115 (lives with the writer)
        except OSError as exc:
            raise RecordingError(f"cannot create bag '{self.folder}': {exc}") from None
        self._w = Writer(self._fh, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
        self._w.start(profile="ros2", library="vbench")
        schema_ids: dict[str, int] = {}
        for t in self.topics:
            if t.msg_type not in schema_ids:
                schema_ids[t.msg_type] = self._w.register_schema(
                    t.msg_type, "ros2msg", schema_text(t.msg_type).encode()
                )
            meta = {
                "offered_qos_profiles": yaml.safe_dump(qos_profiles(t.qos), sort_keys=False),
                "topic_type_hash": type_hash(t.msg_type),
            }
            self._ids[t.name] = self._w.register_channel(
                t.name, "cdr", schema_ids[t.msg_type], meta
            )
            self.stats[t.name] = TopicStats()
        self._w.add_metadata("rosbag2", {"serialized_metadata": self._rosbag2_yaml({})})
        self._w.add_metadata("vbench.run", dict(self.run_info, outcome="running"))
        self.flush()

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        """Append one raw CDR message."""
        st = self.stats[topic]
        self._w.add_message(self._ids[topic], log_time_ns, data, publish_time_ns, st.count)
        st.count += 1
        if st.first_ns is None:
            st.first_ns = log_time_ns
        st.last_ns = log_time_ns
        now = time.monotonic()
        if now - self._last_flush > FLUSH_S:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and hand everything to the OS."""
        self._w.flush()
        self._last_flush = time.monotonic()

    def close(self, final_info: dict[str, str]) -> None:
        """Write the final records, finish the MCAP and write ``metadata.yaml``."""
        info = dict(self.run_info, **final_info)
        self._w.add_metadata("vbench.run", info)
        self._w.add_metadata("rosbag2", {"serialized_metadata": self._rosbag2_yaml(info)})
        self._w.finish()
        self._fh.close()
        write_metadata_yaml(self.folder, self._rosbag2_dict(info))

    def _rosbag2_dict(self, custom: dict[str, str]) -> dict[str, Any]:
        return rosbag2_info(self.folder, self.topics, self.stats, custom)

    def _rosbag2_yaml(self, custom: dict[str, str]) -> str:
        return yaml.safe_dump(self._rosbag2_dict(custom), sort_keys=False)


def rosbag2_info(
    folder: Path,
    topics: Iterable[contract.Topic],
    stats: dict[str, TopicStats],
    custom: dict[str, str],
) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping (version 9)."""
    firsts = [s.first_ns for s in stats.values() if s.first_ns is not None]
    lasts = [s.last_ns for s in stats.values() if s.last_ns is not None]
    start = min(firsts) if firsts else 0
    duration = (max(lasts) - start) if lasts else 0
    count = sum(s.count for s in stats.values())
    name = mcap_name(folder).name
    return {
        "version": ROSBAG2_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msg_type,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": qos_profiles(t.qos),
                    "type_description_hash": type_hash(t.msg_type),
                },
                "message_count": stats[t.name].count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [name],
        "files": [
            {
                "path": name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": {k: str(v) for k, v in custom.items()},
        "ros_distro": "jazzy",
    }


def write_metadata_yaml(folder: Path, info: dict[str, Any]) -> None:
    """Write ``metadata.yaml`` atomically."""
    tmp = folder / "metadata.yaml.part"
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
    os.replace(tmp, folder / "metadata.yaml")


def stamp_ns(cdr: bytes) -> int | None:
    """The ``header.stamp`` of a CDR message whose first field is a std_msgs/Header."""
    if len(cdr) < 12 or cdr[1] != 1:  # little-endian CDR encapsulation
        return None
    sec = int.from_bytes(cdr[4:8], "little", signed=True)
    nsec = int.from_bytes(cdr[8:12], "little")
    return sec * 1_000_000_000 + nsec


def mcap_file(path: Path) -> Path:
    """The MCAP file of a bag folder (its first ``*.mcap``), or the file itself."""
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if not files:
            raise RecordingError(f"'{path}' holds no .mcap file")
        return files[0]
    if not path.exists():
        raise RecordingError(f"bag '{path}' not found")
    return path


def recover(folder: Path) -> dict[str, Any]:
    """Repair a bag whose recorder died (no footer, a torn last chunk).

    Every complete message is copied into a new, finished MCAP; the damaged file is kept beside
    it as ``*.mcap.damaged`` (a recording is never overwritten); ``metadata.yaml`` is rebuilt.
    Returns a summary (messages per topic, and whether the file was already valid).
    """
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    path = mcap_name(folder) if folder.is_dir() else folder
    if not path.exists():
        raise RecordingError(f"no MCAP file '{path}' to recover")
    folder = path.parent
    damaged = path.with_name(path.name + ".damaged")
    if damaged.exists():
        raise RecordingError(f"'{damaged}' exists: this bag was already recovered")
    raw = path.read_bytes()
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    run_info: dict[str, str] = {}
    truncated = False
    try:
        for rec in StreamReader(io.BytesIO(raw), skip_magic=False).records:
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Message):
                messages.append(rec)
            elif isinstance(rec, Metadata) and rec.name == "vbench.run":
                run_info = dict(rec.metadata)
    except Exception:  # a torn tail (any decode error) ends the scan; what came before is kept
        truncated = True
    if not channels:
        raise RecordingError(f"'{path}' holds no readable channel: not a vbench recording")
    topics = {t.name: t for t in contract.TOPICS}
    known = [topics[c.topic] for c in channels.values() if c.topic in topics]
    out = path.with_name(path.name + ".recovered")
    stats = {t.name: TopicStats() for t in known}
    with open(out, "xb") as fh:
        w = Writer(fh, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="vbench recover")
        sid = {s.id: w.register_schema(s.name, s.encoding, s.data) for s in schemas.values()}
        cid = {
            c.id: w.register_channel(
                c.topic, c.message_encoding, sid.get(c.schema_id, 0), dict(c.metadata)
            )
            for c in channels.values()
        }
        for m in messages:
            w.add_message(cid[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
            st = stats.get(channels[m.channel_id].topic)
            if st is not None:
                st.count += 1
                st.first_ns = m.log_time if st.first_ns is None else min(st.first_ns, m.log_time)
                st.last_ns = m.log_time if st.last_ns is None else max(st.last_ns, m.log_time)
        info = dict(run_info)
        if info.get("outcome", "running") == "running":
            info["outcome"] = "recovered"
            info["outcome_reason"] = "the recorder ended without closing the bag"
        info["recovered_messages"] = str(len(messages))
        w.add_metadata("vbench.run", info)
        w.add_metadata(
            "rosbag2",
            {
                "serialized_metadata": yaml.safe_dump(
                    rosbag2_info(folder, known, stats, info), sort_keys=False
                )
            },
        )
        w.finish()
    os.replace(path, damaged)
    os.replace(out, path)
    write_metadata_yaml(folder, rosbag2_info(folder, known, stats, info))
    return {
        "bag": str(folder),
        "messages": {k: v.count for k, v in stats.items()},
        "truncated": truncated,
        "damaged_copy": str(damaged),
        "outcome": info.get("outcome", ""),
    }
