"""rosbag2-style bags written from raw CDR bytes: a folder with ``metadata.yaml`` (version 9)
and ``<name>_0.mcap`` (profile ``ros2``), as rosbag2 Jazzy's MCAP storage writes them. No rclpy.

The MCAP holds one ``ros2msg`` schema per type (:func:`vbench_bag.msgdefs.schema_text`, byte
for byte rosbag2's), one ``cdr`` channel per topic, keyed by topic name whatever the
publishers, as rosbag2's MCAP storage does (``rerun mcap check`` checks by topic name too, which
is why each node has a status topic of its own), with ``offered_qos_profiles`` and
``topic_type_hash`` metadata; ``metadata.yaml`` lists each topic with the same profiles
(rosbags matches the two). Messages have log time = the middleware's receive time, publish
time = its source (send) time and sequence 0 (rosbag2 Jazzy fills in no sequence).

Records: a ``rosbag2`` record (key ``serialized_metadata``, the ``metadata.yaml`` mapping) at
open and again at close, as rosbag2 Jazzy's ``SequentialWriter`` writes one on ``open`` and
on ``close`` (readers take the last; Rerun 0.41 warns about the repeated key on rosbag2's own
bags as on ours); a ``vbench.run.start`` record at open and a ``vbench.run`` record at close
with the run's configs and outcome.

Crash safety: zstd chunks, each closed once its oldest message has waited ``FLUSH_S`` (by the
next write, or by :meth:`BagWriter.flush_if_due` from a timer when no message comes), so that a
SIGKILL loses the open chunk only; at close the MCAP and ``metadata.yaml`` are fsynced, and the
folder after ``metadata.yaml`` is renamed into place. mcap's writer keeps schema and channel
records in the open chunk and writes no chunk without a message, so a bag's channels reach the
file with its first chunk. The data section carries a CRC, so that damage outside the chunks is
found too (:mod:`vbench_bag.scan`).
"""

from __future__ import annotations

import errno
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer

from vbench_bag import chunk_index
from vbench_bag.errors import RecordingError
from vbench_bag.layout import mcap_name
from vbench_bag.msgdefs import schema_text, type_hash
from vbench_core import contract

ROSBAG2_VERSION = 9
INFINITE = {"sec": 9223372036, "nsec": 854775807}
CHUNK_BYTES = 256 * 1024
FLUSH_S = 0.1  # the longest a message waits in the open chunk (s), while messages or ticks come
ROSBAG2_RECORD = "rosbag2"  # rosbag2's own record, key "serialized_metadata": at open and close
RUN_RECORD = "vbench.run"  # written at close: the run's configs, outcome and integrity
RUN_START_RECORD = "vbench.run.start"  # written at open: the same configs, outcome "running"


def ros_distro() -> str:
    """The ROS distribution, as rosbag2 records it: ``$ROS_DISTRO``; without a sourced ROS
    environment, the distribution of the installed ``ros-<distro>-rclpy`` wheel."""
    env = os.environ.get("ROS_DISTRO", "")
    if env:
        return env
    from importlib import metadata

    for dist in metadata.distributions():
        name = (dist.metadata["Name"] or "").lower().replace("_", "-")
        if name.startswith("ros-") and name.endswith("-rclpy") and len(name) > 10:
            return name[4:-6]  # ros-jazzy-rclpy (the wheels also install a plain ros-rclpy)
    return ""


def qos_profiles(q: contract.QosSpec) -> list[dict[str, Any]]:
    """A contract QoS in rosbag2 version-9 form (one profile), for topics whose publishers
    are not known (tests, offline writers)."""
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


@dataclass(frozen=True)
class TopicInfo:
    """A topic as rosbag2 lists it: name, type, offered QoS profiles and type hash."""

    name: str
    msg_type: str
    offered_qos: tuple[dict[str, Any], ...]
    type_hash: str
    serialization_format: str = "cdr"

    @staticmethod
    def of(topic: contract.Topic, offered: Iterable[dict[str, Any]] | None = None) -> TopicInfo:
        """A contract topic with the given offered profiles (default: its contract QoS)."""
        qos = tuple(offered) if offered is not None else tuple(qos_profiles(topic.qos))
        return TopicInfo(topic.name, topic.msg_type, qos, type_hash(topic.msg_type))


@dataclass
class TopicStats:
    """What arrived on one topic."""

    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None

    def add(self, log_time_ns: int) -> None:
        """Count one message received at ``log_time_ns``."""
        self.count += 1
        if self.first_ns is None or log_time_ns < self.first_ns:
            self.first_ns = log_time_ns
        if self.last_ns is None or log_time_ns > self.last_ns:
            self.last_ns = log_time_ns


class BagWriter:
    """Write a rosbag2 bag from raw CDR messages; never overwrites an existing bag.

    ``topics`` get their schema and channel at open (a contract topic with its contract QoS:
    see :meth:`TopicInfo.of`), as rosbag2 creates a topic's channel when it subscribes; the
    open-time ``rosbag2`` record lists them. :meth:`add_topic` registers one later.

    Not thread-safe: a caller that writes from one thread and calls :meth:`flush_if_due` from
    another holds one lock around every call. ``clock`` (s, monotonic) times the chunks.
    """

    def __init__(
        self,
        folder: Path,
        topics: Iterable[contract.Topic | TopicInfo] = (),
        run_info: dict[str, str] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.folder = folder
        self.run_info = dict(run_info or {})
        self.topics: dict[str, TopicInfo] = {}
        self.stats: dict[str, TopicStats] = {}
        self.closed = False
        self._ids: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._clock = clock
        self._open_since: float | None = None  # when the open chunk's oldest message came (s)
        if self.folder.exists():
            raise RecordingError(f"bag '{self.folder}' exists; refusing to overwrite it")
        try:
            self.folder.mkdir(parents=True)
            self._fh = open(mcap_name(self.folder), "xb")  # noqa: SIM115 (lives with the writer)
        except OSError as exc:
            raise RecordingError(f"cannot create bag '{self.folder}': {exc}") from None
        self._w = new_writer(self._fh, "vbench")
        for t in topics:
            self.add_topic(TopicInfo.of(t) if isinstance(t, contract.Topic) else t)
        start = dict(self.run_info, outcome="running")
        self._w.add_metadata(RUN_START_RECORD, start)
        self._w.add_metadata(ROSBAG2_RECORD, {"serialized_metadata": self._rosbag2_yaml(start)})
        self._w.flush()

    def add_topic(self, topic: TopicInfo) -> None:
        """Register a topic's schema and channel (once; later calls are ignored)."""
        if topic.name in self._ids:
            return
        if topic.msg_type not in self._schemas:
            self._schemas[topic.msg_type] = self._w.register_schema(
                topic.msg_type, "ros2msg", schema_text(topic.msg_type).encode()
            )
        self._ids[topic.name] = self._w.register_channel(
            topic.name,
            topic.serialization_format,
            self._schemas[topic.msg_type],
            channel_metadata(topic),
        )
        self.topics[topic.name] = topic
        self.stats[topic.name] = TopicStats()

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        """Append one raw CDR message on a registered topic; close the open chunk once its
        oldest message has waited ``FLUSH_S`` (s)."""
        self._w.add_message(self._ids[topic], log_time_ns, data, publish_time_ns, 0)
        self.stats[topic].add(log_time_ns)
        now = self._clock()
        if self._open_since is None:
            self._open_since = now
        elif now - self._open_since >= FLUSH_S:
            self.flush()

    def flush_if_due(self) -> bool:
        """Close the open chunk if its oldest message has waited ``FLUSH_S`` (s) or more: for
        a timer, so that the last messages before a silence reach the file too. Returns
        whether it flushed (never after :meth:`close`, never an empty chunk)."""
        if self.closed or self._open_since is None:
            return False
        if self._clock() - self._open_since < FLUSH_S:
            return False
        self.flush()
        return True

    def flush(self) -> None:
        """Close the open chunk and hand everything to the OS (no fsync: a SIGKILL loses
        nothing the OS holds)."""
        self._w.flush()
        self._open_since = None

    def close(self, final_info: dict[str, str]) -> None:
        """Write the final records, finish the MCAP and fsync it, then write ``metadata.yaml``
        (fsynced, renamed into place, the folder fsynced)."""
        info = dict(self.run_info, **final_info)
        self._w.add_metadata(RUN_RECORD, info)
        self._w.add_metadata(ROSBAG2_RECORD, {"serialized_metadata": self._rosbag2_yaml(info)})
        self._w.finish()
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()
        self.closed = True
        write_metadata_yaml(self.folder, self._rosbag2_dict(info))
        fsync_dir(self.folder.parent)  # the bag folder's own entry, made at open

    def _rosbag2_dict(self, custom: dict[str, str]) -> dict[str, Any]:
        return rosbag2_info(mcap_name(self.folder).name, self.topics.values(), self.stats, custom)

    def _rosbag2_yaml(self, custom: dict[str, str]) -> str:
        return yaml.safe_dump(self._rosbag2_dict(custom), sort_keys=False)


def new_writer(fh: Any, library: str) -> Writer:
    """An MCAP writer as vbench bags use it: profile ``ros2``, zstd chunks, chunk and data
    section CRCs, and its chunk indexes kept as bytes (:mod:`vbench_bag.chunk_index`)."""
    w = Writer(fh, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD, enable_data_crcs=True)
    chunk_index.pack(w)
    w.start(profile="ros2", library=library)
    return w


def channel_metadata(topic: TopicInfo) -> dict[str, str]:
    """A channel's metadata as rosbag2's MCAP storage writes it."""
    return {
        "offered_qos_profiles": yaml.safe_dump(list(topic.offered_qos), sort_keys=False),
        "topic_type_hash": topic.type_hash,
    }


def rosbag2_info(
    file_name: str,
    topics: Iterable[TopicInfo],
    stats: dict[str, TopicStats],
    custom: dict[str, str],
) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping (version 9) of a one-file bag."""
    firsts = [s.first_ns for s in stats.values() if s.first_ns is not None]
    lasts = [s.last_ns for s in stats.values() if s.last_ns is not None]
    start = min(firsts) if firsts else 0
    duration = (max(lasts) - start) if lasts else 0
    count = sum(s.count for s in stats.values())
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
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": list(t.offered_qos),
                    "type_description_hash": t.type_hash,
                },
                "message_count": stats[t.name].count if t.name in stats else 0,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [
            {
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": {k: str(v) for k, v in custom.items()},
        "ros_distro": ros_distro(),
    }


def write_metadata_yaml(folder: Path, info: dict[str, Any]) -> None:
    """Write ``metadata.yaml`` atomically and durably: a ``.part`` file, fsynced, renamed over
    it, then the folder fsynced (the rename itself)."""
    tmp = folder / "metadata.yaml.part"
    with open(tmp, "w") as fh:
        fh.write(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, folder / "metadata.yaml")
    fsync_dir(folder)


def fsync_dir(folder: Path) -> None:
    """fsync a directory, so that the names created or renamed in it survive a power loss;
    a filesystem that cannot sync a directory (EINVAL) is left as it is."""
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno != errno.EINVAL:
            raise
    finally:
        os.close(fd)
