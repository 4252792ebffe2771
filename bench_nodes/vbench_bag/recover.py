"""``vbench bag recover``: repair a bag after a crash or damage, and say honestly what was lost.

The files are found as rosbag2 finds them (``metadata.yaml``'s ``relative_file_paths``; without
a readable ``metadata.yaml``, the folder's ``*.mcap`` files) and each is checked record by
record (:mod:`vbench_bag.scan`). An intact file is left alone. Otherwise every message
of every chunk that checks is copied, streaming, into a new finished MCAP beside it; chunks
that fail are dropped and their messages counted per topic. Every schema, channel, metadata
record and attachment is kept (the recorder's own ``vbench.run`` record as
``vbench.run.recorded``); a new ``vbench.run`` record gives outcome ``recovered`` with what was
lost, never ``completed`` or clean.

What was lost is counted against what the bag says it had: the summary's statistics when they
check, and ``metadata.yaml``'s per-topic counts, whichever is larger; not only what the
damaged chunks held.

**Run constants are never taken from a record that fails its CRC.** When the data section CRC
fails, the run's constants (everything of the run record but its outcome) are taken from the
copies that can be proven: a repair of the ``vbench.run`` or ``vbench.run.start`` record from
the other copy that makes the data section CRC match proves both; else a constant on which
every copy (the two records and ``metadata.yaml``'s custom data) agrees, with at least two
copies, is kept; any other is *unknown*: it is left out of the new record, listed in its
``run_constants_unknown`` key, and ``vbench compare`` refuses the bag naming it. Records that
could not be proven are kept with the suffix ``.unverified``, which no reader trusts.

A folder whose MCAP is intact but whose ``metadata.yaml`` is missing or does not parse (a crash
between closing the MCAP and writing the YAML) gets ``metadata.yaml`` rebuilt from the MCAP:
counts, times, topics, QoS and custom data.

Nothing the user had is lost. The files are swapped so that a crash at any moment leaves a
readable bag:

1. write ``<file>.recovering`` and fsync it (a failure removes it: the folder is as it was);
2. hard-link the original as ``<file>.damaged`` (both names now hold the original);
3. ``os.replace`` the new file over ``<file>`` (atomic);
4. hard-link an existing ``metadata.yaml`` as ``metadata.yaml.damaged``, then write the new one
   atomically and fsync the folder.

A crash after step 2 leaves the original under both names; the next recover sees that the two
are one file and carries on; a crash after step 3 but before ``metadata.yaml`` is written is
mended by the next recover from the new file's ``rosbag2`` record. No rclpy.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.data_stream import ReadDataStream
from mcap.records import Message

from vbench_bag.layout import META, locate
from vbench_bag.provenance import UNVERIFIED, custom_data_of, run_constants
from vbench_bag.records import CorruptRecordError, chunk_messages
from vbench_bag.scan import Scan, scan
from vbench_bag.writer import (
    ROSBAG2_RECORD,
    RUN_RECORD,
    RecordingError,
    TopicInfo,
    TopicStats,
    channel_metadata,
    fsync_dir,
    new_writer,
    rosbag2_info,
    write_metadata_yaml,
)

RECORDED_RUN_RECORD = "vbench.run.recorded"


@dataclass
class FileCheck:
    """One MCAP file of the bag: its scan, topics and what it keeps."""

    path: Path
    found: Scan
    topics: dict[int, TopicInfo]
    kept: dict[str, int]
    lost: dict[str, int]
    problems: list[str] = field(default_factory=list)


def recover(bag: Path) -> dict[str, Any]:
    """Check and, if needed, repair a bag; returns the verdict (see the module docstring).

    Returns:
        ``bag``, ``file`` (the first MCAP), ``files``, ``intact`` (nothing to do),
        ``outcome``, ``messages`` (kept per topic), ``lost`` (per topic), ``lost_unknown``
        (regions whose messages nobody counted), ``truncated``, ``problems``,
        ``damaged_copy``, ``metadata_rebuilt``, ``run_constants`` (``proven``,
        ``unverifiable``, ``agreed`` or ``unknown: ...``).

    Raises:
        RecordingError: not found, not an MCAP, already recovered, a channel without its
            schema, or the repaired file cannot be written.
    """
    where = locate(bag)
    checks = [_check_file(p) for p in where.files]
    kept: dict[str, int] = {}
    lost: dict[str, int] = {}
    for c in checks:
        for t, n in c.kept.items():
            kept[t] = kept.get(t, 0) + n
        for t, n in c.lost.items():
            lost[t] = lost.get(t, 0) + n
    problems = [p for c in checks for p in c.problems]
    for topic, n in where.claimed().items():  # what the bag says it had (truncation, defect 4)
        if n - kept.get(topic, 0) > lost.get(topic, 0):
            lost[topic] = n - kept.get(topic, 0)
            problems.append(f"metadata.yaml lists {n} messages on {topic}: {lost[topic]} missing")
    intact = all(c.found.ok for c in checks) and not lost
    verdict: dict[str, Any] = {
        "bag": str(where.folder),
        "file": str(where.files[0]),
        "files": [str(p) for p in where.files],
        "intact": intact and where.meta_state == "ok",
        "truncated": any(c.found.truncated for c in checks),
        "messages": kept,
        "lost": lost,
        "lost_unknown": [u for c in checks for u in c.found.unknown_loss],
        "problems": problems,
        "metadata_rebuilt": False,
        "damaged_copy": "",
    }
    run, constants, unverified = run_constants(checks[-1].found, where)
    verdict["run_constants"] = constants
    if intact:
        verdict["outcome"] = run.get("outcome", "")
        if where.meta_state != "ok":  # the MCAP is whole: only metadata.yaml is rebuilt
            custom = custom_data_of(checks[-1].found, run)
            _write_yaml(where.folder, [(c.path, c.topics, _stats_of(c)) for c in checks], custom)
            verdict.update(metadata_rebuilt=True)
            verdict["problems"].append(f"{META} was {where.meta_state}: rebuilt from the MCAP")
        return verdict
    info = _recovered_run(run, verdict, constants)
    written = []
    for c in checks:  # the damaged files, and the last one: it carries the new run record
        last = c is checks[-1]
        if c.found.ok and not c.lost and not last:
            written.append((c.path, c.topics, _stats_of(c)))
            continue
        stats = {t.name: TopicStats() for t in c.topics.values()}
        _repair(c, stats, info if last else None, unverified if last else set())
        written.append((c.path, c.topics, stats))
        verdict["damaged_copy"] = verdict["damaged_copy"] or str(_damaged(c.path))
    _write_yaml(where.folder, written, info)
    verdict.update(outcome=info["outcome"], metadata_rebuilt=True)
    return verdict


def _damaged(path: Path) -> Path:
    return path.with_name(path.name + ".damaged")


def _check_file(path: Path) -> FileCheck:
    """Scan one MCAP of the bag (after mending a recover that died mid-swap)."""
    damaged = _damaged(path)
    if damaged.exists():
        if os.path.samefile(damaged, path):
            damaged.unlink()  # a recover that died between the link and the swap
        else:
            if not (path.parent / META).exists():  # it died after the swap
                _restore_metadata_yaml(path)
            raise RecordingError(f"'{damaged}' exists: this bag was already recovered")
    path.with_name(path.name + ".recovering").unlink(missing_ok=True)  # our own leftover
    try:
        found = scan(path)
    except CorruptRecordError as exc:
        raise RecordingError(str(exc)) from None
    except OSError as exc:
        raise RecordingError(f"cannot read '{path}': {exc}") from None
    if not found.channels:
        raise RecordingError(f"'{path}' holds no readable channel: not a ROS 2 recording")
    for c in found.channels.values():
        if c.schema_id not in found.schemas:
            raise RecordingError(
                f"'{path}': channel {c.topic} (id {c.id}) has no schema (id {c.schema_id})"
            )
    topics = {c.id: _topic(found, c.id) for c in found.channels.values()}
    kept_ch = found.kept()
    lost = {
        topics[ch].name if ch in topics else f"channel {ch}": n
        for ch, n in sorted(found.lost().items())
    }
    problems = list(found.problems)
    for ch in sorted(ch for ch in kept_ch if ch not in topics):
        problems.append(f"{kept_ch[ch]} messages on channel id {ch}, which has no channel record")
        lost[f"channel {ch}"] = lost.get(f"channel {ch}", 0) + kept_ch[ch]
    kept = {t.name: 0 for t in topics.values()}
    for ch, n in kept_ch.items():
        if ch in topics:
            kept[topics[ch].name] += n
    return FileCheck(path, found, topics, kept, lost, problems)


def _stats_of(c: FileCheck) -> dict[str, TopicStats]:
    """Per topic, the count and first and last log time of an intact file (chunk indexes)."""
    stats = {t.name: TopicStats() for t in c.topics.values()}
    for chunk in c.found.chunks:
        for ch, rows in chunk.index.items():
            if ch in c.topics and rows:
                s = stats[c.topics[ch].name]
                times = [t for t, _ in rows]
                lo, hi = min(times), max(times)
                s.count += len(rows)
                s.first_ns = lo if s.first_ns is None else min(s.first_ns, lo)
                s.last_ns = hi if s.last_ns is None else max(s.last_ns, hi)
    return stats


def _topic(found: Scan, channel_id: int) -> TopicInfo:
    c = found.channels[channel_id]
    try:
        qos = yaml.safe_load(c.metadata.get("offered_qos_profiles", "")) or []
    except yaml.YAMLError:
        qos = []
    return TopicInfo(
        c.topic,
        found.schemas[c.schema_id].name,
        tuple(q for q in qos if isinstance(q, dict)) if isinstance(qos, list) else (),
        c.metadata.get("topic_type_hash", ""),
        c.message_encoding,
    )


def _recovered_run(run: dict[str, str], verdict: dict[str, Any], constants: str) -> dict[str, str]:
    """The new ``vbench.run`` record: outcome ``recovered`` and what was lost."""
    info = dict(run)
    recorded = (
        run.get("outcome", "running")
        if not constants.startswith(("unknown", "agreed"))
        else "unknown (its record fails the data CRC)"
    )
    reasons = []
    if verdict["truncated"]:
        reasons.append("the recorder ended without closing the bag")
    if verdict["lost"]:
        reasons.append("lost " + ", ".join(f"{n} on {t}" for t, n in verdict["lost"].items()))
    if verdict["lost_unknown"]:
        reasons.append("uncounted: " + "; ".join(verdict["lost_unknown"]))
    other = [p for p in verdict["problems"] if "no footer" not in p]
    if other:
        reasons.append("; ".join(other))
    info.update(
        outcome="recovered",
        outcome_reason="; ".join(reasons),
        recorded_outcome=recorded,
        recovered_messages=str(sum(verdict["messages"].values())),
        recovered_lost=str(sum(verdict["lost"].values())),
        run_constants=constants,
        recovery=json.dumps(
            {k: verdict[k] for k in ("messages", "lost", "lost_unknown", "truncated", "problems")}
        ),
    )
    if "integrity" in run:  # the recorder's report, no longer the whole truth
        try:
            integ = json.loads(run["integrity"])
        except json.JSONDecodeError:
            integ = {"recorded_integrity": run["integrity"]}
        if isinstance(integ, dict):
            integ.update(
                clean=False,
                outcome="recovered",
                problems=list(integ.get("problems", [])) + reasons,
                counts=verdict["messages"],
                lost=verdict["lost"],
            )
            info["integrity"] = json.dumps(integ)
    return info


def _repair(
    c: FileCheck, stats: dict[str, TopicStats], info: dict[str, str] | None, unverified: set[str]
) -> None:
    """Write the repaired file and swap it in (steps 1-3 of the module docstring)."""
    path = c.path
    tmp = path.with_name(path.name + ".recovering")
    try:
        with open(tmp, "xb") as fh:
            _write(c, fh, stats, info, unverified)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    os.link(path, _damaged(path))
    os.replace(tmp, path)


def _write(
    c: FileCheck,
    fh: Any,
    stats: dict[str, TopicStats],
    info: dict[str, str] | None,
    unverified: set[str],
) -> None:
    """Pass 2: copy what checks into a new MCAP."""
    w = new_writer(fh, "vbench recover")
    cid = _channels(w, c)
    _copy_records(w, c.found, info, unverified)
    _copy_messages(w, c, cid, stats)
    if info is not None:
        w.add_metadata(RUN_RECORD, info)
        summary = rosbag2_info(c.path.name, c.topics.values(), stats, info)
        w.add_metadata(
            ROSBAG2_RECORD, {"serialized_metadata": yaml.safe_dump(summary, sort_keys=False)}
        )
    w.finish()


def _channels(w: Any, c: FileCheck) -> dict[int, int]:
    """Register every schema and channel of the file; old channel id -> new."""
    sid: dict[int, int] = {}
    cid: dict[int, int] = {}
    for ch_id, t in c.topics.items():
        ch = c.found.channels[ch_id]
        if ch.schema_id not in sid:
            s = c.found.schemas[ch.schema_id]
            sid[ch.schema_id] = w.register_schema(s.name, s.encoding, s.data)
        meta = dict(ch.metadata) or channel_metadata(t)
        cid[ch_id] = w.register_channel(ch.topic, ch.message_encoding, sid[ch.schema_id], meta)
    return cid


def _copy_records(w: Any, found: Scan, info: dict[str, str] | None, unverified: set[str]) -> None:
    """Every metadata record and attachment (the recorder's run record renamed when a new one
    follows; unproven records with the ``.unverified`` suffix)."""
    for rec in found.metadata:
        if rec.name == ROSBAG2_RECORD and info is not None:
            continue  # rewritten with the recovered counts
        name = RECORDED_RUN_RECORD if rec.name == RUN_RECORD and info is not None else rec.name
        if rec.name in unverified:
            name = rec.name + UNVERIFIED
        w.add_metadata(name, dict(rec.metadata))
    for a in found.attachments:
        w.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)


def _copy_messages(w: Any, c: FileCheck, cid: dict[int, int], stats: dict[str, TopicStats]) -> None:
    """Every message of the chunks that check, and the loose ones, in file order."""

    def add(m: Message) -> None:
        if m.channel_id in cid:
            w.add_message(cid[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
            stats[c.topics[m.channel_id].name].add(m.log_time)

    with open(c.found.path, "rb") as src:
        for chunk in c.found.chunks:
            if chunk.ok:
                src.seek(chunk.offset + 1)
                n = int.from_bytes(src.read(8), "little")
                for m in chunk_messages(src.read(n), check_crc=chunk.crc_fault is None):
                    add(m)
        for off in c.found.loose:
            src.seek(off + 1)
            n = int.from_bytes(src.read(8), "little")
            add(Message.read(ReadDataStream(io.BytesIO(src.read(n))), n))


def _write_yaml(
    folder: Path,
    files: list[tuple[Path, dict[int, TopicInfo], dict[str, TopicStats]]],
    custom: dict[str, str],
) -> None:
    """Step 4: keep the old ``metadata.yaml`` as ``metadata.yaml.damaged`` (a hard link) and
    write the new one for every file of the bag."""
    per_file = [rosbag2_info(p.name, t.values(), s, custom) for p, t, s in files]
    info = dict(per_file[0])
    topics: dict[str, dict[str, Any]] = {}
    for fi in per_file:
        for entry in fi["topics_with_message_count"]:
            name = entry["topic_metadata"]["name"]
            if name in topics:
                topics[name]["message_count"] += entry["message_count"]
            else:
                topics[name] = dict(entry)
    starts = [
        fi["starting_time"]["nanoseconds_since_epoch"] for fi in per_file if fi["message_count"]
    ]
    ends = [
        fi["starting_time"]["nanoseconds_since_epoch"] + fi["duration"]["nanoseconds"]
        for fi in per_file
        if fi["message_count"]
    ]
    start = min(starts) if starts else 0
    info.update(
        message_count=sum(fi["message_count"] for fi in per_file),
        topics_with_message_count=list(topics.values()),
        relative_file_paths=[p.name for p, _, _ in files],
        files=[f for fi in per_file for f in fi["files"]],
        starting_time={"nanoseconds_since_epoch": start},
        duration={"nanoseconds": (max(ends) - start) if ends else 0},
    )
    meta, backup = folder / META, folder / (META + ".damaged")
    if backup.exists() and meta.exists() and os.path.samefile(backup, meta):
        backup.unlink()  # a recover that died between the link and the write
    if meta.exists() and not backup.exists():
        os.link(meta, backup)
    write_metadata_yaml(folder, info)
    fsync_dir(folder)


def _restore_metadata_yaml(path: Path) -> None:
    """Write ``metadata.yaml`` from the recovered file's own ``rosbag2`` record."""
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        recs = [m for m in make_reader(fh).iter_metadata() if m.name == ROSBAG2_RECORD]
    if recs:
        info = yaml.safe_load(recs[-1].metadata["serialized_metadata"])
        write_metadata_yaml(path.parent, info)
