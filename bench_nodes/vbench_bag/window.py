"""A bag window for replay: a bag's raw CDR messages, in log-time order (no rclpy, no decoding).

:func:`load_window` reads the messages of a time window of a bag folder or ``.mcap`` into
memory, with each channel's ROS type and the QoS to republish it with
(:func:`qos_from_offered`, as rosbag2's player adapts the recorded ``offered_qos_profiles``;
else the contract's QoS, else :data:`DEFAULT_QOS`). The replay node (``bench_nodes.replay``)
publishes them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from vbench_bag.errors import RecordingError
from vbench_bag.layout import bag_files, mcap_file
from vbench_bag.records import MAGIC as MCAP_MAGIC
from vbench_core import contract

DEFAULT_QOS = contract.QosSpec("reliable", "volatile", 1000)
"""QoS of a channel that is neither described in the bag nor in the contract."""
MIN_PERIOD_NS = 1_000_000  # a looped one-message window repeats every 1 ms, not in a busy loop
NAMED_ONLY = (contract.ESTOP.name, contract.EVENTS.name)
"""Topics replayed only when named: a recorded e-stop would trip a live bench (it is latched),
and a recorded event log would read as a live operator's presses (also latched)."""


@dataclass(frozen=True)
class ReplayChannel:
    """One replayed topic: name, ROS type (``pkg/msg/Type``) and the QoS to publish with."""

    name: str
    msg_type: str
    qos: contract.QosSpec


@dataclass(frozen=True)
class Window:
    """The messages of one pass, in log-time order.

    ``offsets_ns[i]`` is message i's log time minus ``start_ns`` (ns, bag time), ``channel[i]``
    its index into ``channels``, ``data[i]`` its CDR bytes. ``period_ns`` is the length of one
    pass: to the window's end (or the bag's last message, if sooner), at least to the last
    offset and 1 ms.
    """

    channels: tuple[ReplayChannel, ...]
    offsets_ns: list[int]
    channel: list[int]
    data: list[bytes]
    start_ns: int
    period_ns: int


def _policy(value: Any, names: dict[int, str]) -> str:
    # rosbag2 writes the policy names; before version 9 (and some tools) it wrote the rmw enums
    return names.get(value, "") if isinstance(value, int) else str(value).lower()


def qos_from_offered(text: str) -> contract.QosSpec | None:
    """The QoS to republish with, from a channel's ``offered_qos_profiles`` YAML.

    As rosbag2's player adapts them: reliable only if every recorded publisher offered it,
    transient_local likewise, depth the largest offered (keep_all or depth 0: DEFAULT_QOS's).
    Returns None when the text holds no usable profile.
    """
    try:
        profiles = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    if not isinstance(profiles, list) or not profiles:
        return None
    rel, dur, depths = [], [], []
    for p in profiles:
        if not isinstance(p, dict):
            return None
        rel.append(_policy(p.get("reliability"), {1: "reliable", 2: "best_effort"}))
        dur.append(_policy(p.get("durability"), {1: "transient_local", 2: "volatile"}))
        keep_all = _policy(p.get("history"), {1: "keep_last", 2: "keep_all"}) == "keep_all"
        depth = p.get("depth", 0)
        depths.append(0 if keep_all or not isinstance(depth, int) else depth)
    return contract.QosSpec(
        "reliable" if all(r == "reliable" for r in rel) else "best_effort",
        "transient_local" if all(d == "transient_local" for d in dur) else "volatile",
        max(depths) or DEFAULT_QOS.depth,
    )


def default_topics(available: Sequence[str]) -> list[str]:
    """The topics replayed when none are named: every channel but :data:`NAMED_ONLY` (the
    e-stop and the event log)."""
    return [t for t in available if t not in NAMED_ONLY]


def _summary(f: Path, truncated: str) -> Any:
    """A file's summary, with statistics; RecordingError when it has none (truncated)."""
    from mcap.reader import make_reader

    try:
        with open(f, "rb") as fh:
            if fh.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise RecordingError(f"'{f}' is not an MCAP file")
            fh.seek(0)
            summary = make_reader(fh).get_summary()
    except RecordingError:
        raise
    except Exception as exc:  # any decode error (McapError, zstd, struct, EOF): a damaged file
        raise RecordingError(f"{truncated} ({type(exc).__name__})") from None
    if summary is None or summary.statistics is None:
        raise RecordingError(truncated)
    return summary


def _channels(summaries: list[Any], topics: Sequence[str] | None, p: Path) -> list[ReplayChannel]:
    """The channels to replay (``topics``, else :func:`default_topics`), in that order, from
    the files' summaries (``p``: the first file, for the errors)."""
    by_topic: dict[str, Any] = {}
    schemas: dict[str, Any] = {}
    for s in summaries:
        for c in s.channels.values():
            by_topic.setdefault(c.topic, c)
            schemas.setdefault(c.topic, s.schemas.get(c.schema_id))
    chosen = default_topics(list(by_topic)) if topics is None else list(dict.fromkeys(topics))
    unknown = [t for t in chosen if t not in by_topic]
    if unknown:
        raise RecordingError(
            f"topic '{unknown[0]}' is not in '{p}' (it has {', '.join(sorted(by_topic))})"
        )
    if not chosen:
        raise RecordingError(
            f"'{p}' has no topic to replay (the e-stop and the event log only on request)"
        )
    contract_qos = {t.name: t.qos for t in contract.TOPICS}
    contract_qos[contract.LEGACY_STATUS] = contract.STATUS_QOS  # an older bag's
    channels: list[ReplayChannel] = []
    for name in chosen:
        ch, schema = by_topic[name], schemas[name]
        if ch.message_encoding != "cdr" or schema is None or schema.name.count("/") != 2:
            raise RecordingError(f"channel '{name}' of '{p}' is not a ROS 2 CDR channel")
        qos = qos_from_offered(ch.metadata.get("offered_qos_profiles", ""))
        channels.append(
            ReplayChannel(name, schema.name, qos or contract_qos.get(name, DEFAULT_QOS))
        )
    return channels


def load_window(
    path: Path, topics: Sequence[str] | None, start_s: float = 0.0, duration_s: float = 0.0
) -> Window:
    """Read the messages to replay from a bag folder or ``.mcap`` (raw bytes, no decoding).

    Args:
        path: bag folder or MCAP file.
        topics: topics to replay; None for :func:`default_topics`.
        start_s: window start after the bag's first message (s, bag time).
        duration_s: window length (s, bag time); 0 for the rest of the bag.

    Returns:
        The window, sorted by log time (stable, so equal log times keep the file order).

    Raises:
        RecordingError: not found, not MCAP, truncated (suggests ``vbench bag recover``), an
            unknown topic, a channel without a ROS 2 type, or an empty window.
    """
    from mcap.reader import make_reader

    if not start_s >= 0.0:
        raise RecordingError(f"start_s must be >= 0, got {start_s!r}")
    if not duration_s >= 0.0:
        raise RecordingError(f"duration_s must be > 0 (or 0 for the rest), got {duration_s!r}")
    files = bag_files(path) if path.is_dir() else [mcap_file(path)]
    p = files[0]
    truncated = f"'{p}' is truncated or corrupted; run 'vbench bag recover {path}'"
    summaries = [_summary(f, truncated) for f in files]
    channels = _channels(summaries, topics, p)
    chosen = [c.name for c in channels]
    index = {c.name: i for i, c in enumerate(channels)}
    first_ns = min(s.statistics.message_start_time for s in summaries)
    bag_end_ns = max(s.statistics.message_end_time for s in summaries)
    start_ns = first_ns + round(start_s * 1e9)
    end_ns = start_ns + round(duration_s * 1e9) if duration_s > 0 else None
    rows: list[tuple[int, int, bytes]] = []
    for f in files:
        try:
            with open(f, "rb") as fh:
                for _, ch, msg in make_reader(fh).iter_messages(
                    topics=chosen,
                    log_time_order=False,
                    starting_at=start_ns,
                    ending_before=end_ns,
                ):
                    rows.append((msg.log_time - start_ns, index[ch.topic], msg.data))
        except Exception as exc:  # any decode error (McapError, zstd, struct, EOF)
            raise RecordingError(f"{truncated} ({type(exc).__name__})") from None
    if not rows:
        span_s = (bag_end_ns - first_ns) * 1e-9
        raise RecordingError(
            f"no message of {', '.join(chosen)} from {start_s:g} s"
            + (f" for {duration_s:g} s" if duration_s > 0 else "")
            + f" (the bag spans {span_s:.3f} s)"
        )
    rows.sort(key=lambda r: r[0])
    return Window(
        channels=tuple(channels),
        offsets_ns=[r[0] for r in rows],
        channel=[r[1] for r in rows],
        data=[r[2] for r in rows],
        start_ns=start_ns,
        period_ns=max(min(end_ns or bag_end_ns, bag_end_ns) - start_ns, rows[-1][0], MIN_PERIOD_NS),
    )
