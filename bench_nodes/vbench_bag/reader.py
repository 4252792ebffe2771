"""Read vbench bags back into numpy arrays (pure Python + numpy; no rclpy).

``load(path)`` accepts a bag folder or a bare ``.mcap`` and returns, per contract stream
topic, the sample stamps (ns) and the data fields as arrays.

The fast path never handles a message on its own. Per chunk it reads the chunk record,
decompresses it, checks its CRC, reads the chunk's message indexes (offsets of each channel's
records), and gathers every record of a channel into one ``(n, L)`` byte matrix with numpy
fancy indexing. The stream types have a fixed CDR layout (a JointState or Imu with a constant
frame, joint names and array lengths), so the stamps and doubles are then column slices of that
matrix viewed as ``int32``/``uint32``/``float64``. The layout is taken from the first message
(:mod:`vbench_bag.cdr`) and every other message is checked to share its constant bytes; a
channel whose messages differ in shape falls back to decoding message by message. Tests
compare both paths with rosbags on every message.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Collection, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vbench_bag import cdr
from vbench_bag.errors import BagReadError, RecordingError
from vbench_bag.layout import bag_files
from vbench_bag.records import (
    MAGIC,
    OP_CHUNK,
    OP_MESSAGE,
    OP_MESSAGE_INDEX,
    CorruptRecordError,
    bytes_apart,
    chunk_records,
)
from vbench_bag.scan import whole_file_crcs
from vbench_core import contract

MSG_PREFIX = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel id, sequence, log, publish time
STREAMS = contract.STREAMS  # the four sample streams, setpoint first
BATCH_BYTES = 16 << 20
"""Decompressed chunk records decoded at a time (bytes): a bag's memory is its decoded
streams plus one such batch, however long the recording."""

ACCEL_Z = "accel_z"
"""A field that ``load(keep=...)`` may ask of the IMU instead of ``accel``: its z column alone
(m/s^2; the sprung mass's vertical acceleration), a third of the memory."""

Decoded = tuple[np.ndarray, dict[str, np.ndarray]]
"""One piece of a stream: its stamps (ns) and its fields, one row per message."""


class _CorruptError(Exception):
    """A chunk or index that does not parse (turned into a BagReadError by load)."""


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


def mcap_paths(path: Path) -> list[Path]:
    """The MCAP files of a bag folder, in order (rosbag2's split files ``_0``, ``_1`` ...), or
    the file itself: :func:`vbench_bag.layout.bag_files`."""

    if not path.exists():
        raise BagReadError(f"bag '{path}' not found")
    try:
        return bag_files(path) if path.is_dir() else [path]
    except RecordingError as exc:
        raise BagReadError(str(exc)) from None


def recovery_note(bag: Bag) -> str | None:
    """One warning line for a bag that ``vbench bag recover`` repaired (None otherwise)."""
    run = bag.run
    if run.get("outcome") != "recovered":
        return None
    lost = run.get("recovered_lost")
    if lost is None:  # a bag recovered before the count had a key of its own
        try:
            lost = str(sum(json.loads(run.get("recovery", "{}")).get("lost", {}).values()))
        except (ValueError, AttributeError, TypeError):
            lost = "an unknown number of"
    return (
        f"warning: '{bag.path}' was repaired by 'vbench bag recover': {lost} messages "
        f"lost ({run.get('outcome_reason', '')})"
    )


def require_constants(bag: Bag) -> None:
    """Refuse a bag whose run constants recovery could not prove (one line, naming them)."""
    unknown = bag.run.get("run_constants_unknown", "")
    if unknown:
        raise BagReadError(
            f"'{bag.path}': run constants unknown ({unknown}): its run record failed its CRC "
            "and no intact copy agrees; it cannot be compared"
        )


def load(path: str | Path, keep: Mapping[str, Collection[str]] | None = None) -> Bag:
    """Load a bag (folder or .mcap): a vbench recording, or any rosbag2 MCAP bag with the
    contract streams (uncompressed, zstd or lz4 chunks, CRCs computed or 0, one file or
    several, message indexes or none). The run info is the ``vbench.run`` record, else
    ``metadata.yaml``'s custom data.

    Args:
        path: the bag folder or file.
        keep: per topic, the fields to keep (the rest are dropped as each batch is decoded:
            a long recording's memory is what the caller uses; :data:`ACCEL_Z` may stand for
            the IMU's ``accel``); None keeps every field.

    Raises:
        BagReadError: not found, not MCAP, truncated (suggesting ``vbench bag recover``),
            corrupted (the data section or summary CRC, a chunk CRC, record or index that does
            not check: damage that ``vbench bag recover`` reports too), of another profile,
            or missing a contract stream channel.
    """
    paths = mcap_paths(Path(path))
    p = paths[0]
    files = [_open_file(f) for f in paths]  # every file checked before any is decoded
    counts = _message_counts(files)
    sinks = {
        t.name: _Stream(counts.get(t.name), None if keep is None else keep.get(t.name, ()))
        for t in STREAMS
    }
    try:
        for f in files:
            _decode_file(f, sinks)
    except cdr.CdrError as exc:
        raise BagReadError(f"'{p}': a message does not decode ({exc})") from None
    run = next((f.run for f in reversed(files) if f.run), None) or _custom_data(Path(path))
    stamps: dict[str, np.ndarray] = {}
    fields: dict[str, dict[str, np.ndarray]] = {}
    for t in STREAMS:
        st, fl = sinks.pop(t.name).result(t is contract.ACCELEROMETER)
        if st.size > 1 and np.any(st[1:] < st[:-1]):  # else in order: no sorted copy
            order = np.argsort(st, kind="stable")
            st, fl = st[order], {k: v[order] for k, v in fl.items()}
        stamps[t.name], fields[t.name] = st, fl
    return Bag(p, run, stamps, fields)


def _message_counts(files: list[_File]) -> dict[str, int]:
    """Per contract topic, its messages over the bag's files by their summaries' statistics:
    the size to decode into (a hint: empty where a file's summary has no statistics)."""
    total: dict[str, int] = {}
    for f in files:
        stats = f.summary.statistics
        if stats is None:
            return {}
        for topic, c in f.ids.items():
            total[topic] = total.get(topic, 0) + int(stats.channel_message_counts.get(c, 0))
    return total


class _Stream:
    """A stream's decoded pieces, copied as they come into arrays of the size its summaries
    give (so that the whole is never held twice, as a concatenation would); pieces that do
    not fit (a wrong count, a change of array width) are kept aside and joined at the end."""

    def __init__(self, capacity: int | None, keep: Collection[str] | None):
        self.capacity, self.keep = capacity or 0, keep
        self.stamps: np.ndarray | None = None
        self.fields: dict[str, np.ndarray] = {}
        self.filled = 0
        self.aside: list[Decoded] = []

    def add(self, piece: Decoded) -> None:
        """Take one decoded piece (in the stream's order), dropping the fields not kept."""
        st, fl = self._kept(piece)
        if not self.aside and self.stamps is None and st.size <= self.capacity:
            self.stamps = np.empty(self.capacity, dtype=st.dtype)
            self.fields = {
                k: np.empty((self.capacity, *v.shape[1:]), dtype=v.dtype) for k, v in fl.items()
            }
        end = self.filled + st.size
        fits = (
            not self.aside
            and self.stamps is not None
            and end <= self.capacity
            and fl.keys() == self.fields.keys()
            and all(v.shape[1:] == self.fields[k].shape[1:] for k, v in fl.items())
        )
        if fits:
            assert self.stamps is not None
            self.stamps[self.filled : end] = st
            for k, v in fl.items():
                self.fields[k][self.filled : end] = v
            self.filled = end
            return
        if not self.aside and self.filled:  # what was copied so far goes first
            self.aside.append(self._head())
        self.stamps, self.fields = None, {}
        self.aside.append((st, fl))

    def _kept(self, piece: Decoded) -> Decoded:
        st, fl = piece
        if self.keep is None:
            return st, fl
        if ACCEL_Z in self.keep and "accel" in fl:
            fl = {**fl, ACCEL_Z: fl["accel"][:, 2]}
        return st, {k: v for k, v in fl.items() if k in self.keep}

    def _head(self) -> Decoded:
        assert self.stamps is not None
        n = self.filled
        return self.stamps[:n], {k: v[:n] for k, v in self.fields.items()}

    def result(self, imu: bool) -> Decoded:
        """The stream's stamps (ns) and kept fields, one row per message."""
        if not self.aside:
            return self._head() if self.stamps is not None else self._kept(_empty(imu))
        pieces, self.aside = self.aside, []
        keys = [k for k in pieces[0][1] if all(k in d[1] for d in pieces)]
        return np.concatenate([d[0] for d in pieces]), {
            k: _concat([d[1][k] for d in pieces]) for k in keys
        }


def _concat(arrays: list[np.ndarray]) -> np.ndarray:
    """Rows of several files' field arrays (of possibly different widths: NaN-padded)."""
    if len(arrays) == 1:
        return arrays[0]
    if arrays[0].ndim == 1:
        return np.concatenate(arrays)
    width = max(a.shape[1] for a in arrays)
    return np.concatenate(
        [np.pad(a, ((0, 0), (0, width - a.shape[1])), constant_values=np.nan) for a in arrays]
    )


def _custom_data(path: Path) -> dict[str, str]:
    """``metadata.yaml``'s custom data (a rosbag2 bag's run info), or nothing."""
    import yaml

    meta = (path if path.is_dir() else path.parent) / "metadata.yaml"
    try:
        cd = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]["custom_data"]
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return {}
    return {str(k): str(v) for k, v in cd.items()} if isinstance(cd, dict) else {}


@dataclass(frozen=True)
class _File:
    """One MCAP file of a bag, checked: its summary, ``vbench.run`` and channel ids by topic."""

    path: Path
    summary: Any
    run: dict[str, str]
    ids: dict[str, int]


@contextmanager
def _damage(p: Path) -> Iterator[None]:
    """Turn what a damaged file raises while it is read into one BagReadError line."""
    from mcap.exceptions import McapError

    try:
        yield
    except BagReadError:
        raise
    except (_CorruptError, McapError, struct.error, OSError, EOFError, ValueError, KeyError) as exc:
        raise BagReadError(
            f"'{p}' is corrupted or truncated ({exc or type(exc).__name__}); "
            "run 'vbench bag recover'"
        ) from None


def _open_file(p: Path) -> _File:
    """Check one MCAP file (magic, CRCs, profile, summary, contract channels, chunk index) and
    read its summary and ``vbench.run``."""
    from mcap.reader import make_reader

    with _damage(p), open(p, "rb") as fh:
        magic = fh.read(8)
        if magic != MAGIC and bytes_apart(magic, MAGIC) <= 2:
            raise BagReadError(f"'{p}' has a damaged MCAP magic; run 'vbench bag recover'")
        if magic != MAGIC:
            raise BagReadError(f"'{p}' is not an MCAP file")
        problem = whole_file_crcs(fh)  # what recover's scan would also find
        if problem is not None:
            raise BagReadError(
                f"'{p}' is truncated or corrupted ({problem}); run 'vbench bag recover'"
            )
        fh.seek(0)
        reader = make_reader(fh)
        header = reader.get_header()
        if header.profile != "ros2":
            raise BagReadError(f"'{p}' has MCAP profile {header.profile!r}, not 'ros2'")
        summary = reader.get_summary()
        if summary is None:
            raise BagReadError(f"'{p}' is truncated (no summary); run 'vbench bag recover'")
        ids = {c.topic: c.id for c in summary.channels.values()}
        missing = [t.name for t in STREAMS if t.name not in ids]
        if missing:
            raise BagReadError(f"'{p}' has no channel {missing[0]}")
        run: dict[str, str] = {}
        for rec in reader.iter_metadata():
            if rec.name == "vbench.run":
                run = dict(rec.metadata)
        if not summary.chunk_indexes and sum(
            summary.statistics.channel_message_counts.values() if summary.statistics else [1]
        ):
            raise BagReadError(f"'{p}' has no chunk index (an unchunked MCAP): not supported")
    return _File(p, summary, run, {t.name: ids[t.name] for t in STREAMS})


def _decode_file(f: _File, sinks: dict[str, _Stream]) -> None:
    """One checked file's contract streams, decoded in pieces of :data:`BATCH_BYTES` into
    ``sinks`` (per topic)."""
    with _damage(f.path), open(f.path, "rb") as fh:
        _gather(
            fh,
            f.summary,
            {f.ids[t.name]: t is contract.ACCELEROMETER for t in STREAMS},
            {f.ids[t.name]: sinks[t.name] for t in STREAMS},
        )


def _gather(fh: Any, summary: Any, wanted: dict[int, bool], out: dict[int, _Stream]) -> None:
    """Per wanted channel (id: whether it is the IMU), its messages decoded into ``out``:
    chunks are decompressed into a buffer of up to :data:`BATCH_BYTES`, each channel is
    gathered from it in one numpy operation (:func:`_channel_data`) and decoded, and the buffer
    is dropped, so memory holds the decoded streams and one batch, not the whole file."""
    pieces: list[bytes] = []
    offsets: dict[int, list[np.ndarray]] = {c: [] for c in wanted}
    ends: dict[int, list[np.ndarray]] = {c: [] for c in wanted}  # each message's chunk end
    begins: dict[int, list[np.ndarray]] = {c: [] for c in wanted}
    base = 0

    def decode_batch() -> None:
        everything = b"".join(pieces)
        buf = np.frombuffer(everything, dtype=np.uint8)
        for c, o in offsets.items():
            if not o:
                continue
            parts = _channel_data(
                buf,
                everything,
                np.concatenate(o),
                np.concatenate(begins[c]),
                np.concatenate(ends[c]),
                c,
            )
            if parts:
                out[c].add(_decode(parts, wanted[c]))
            o.clear()
            begins[c].clear()
            ends[c].clear()
        pieces.clear()

    for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        indexed = bool(ci.message_index_offsets)  # a writer may leave message indexes out
        chans = [c for c in ci.message_index_offsets if c in wanted] if indexed else None
        if chans == []:
            continue
        fh.seek(ci.chunk_start_offset)
        rec = fh.read(ci.chunk_length + ci.message_index_length)
        if len(rec) != ci.chunk_length + ci.message_index_length or rec[0] != OP_CHUNK:
            raise _CorruptError(f"chunk at {ci.chunk_start_offset}")
        records = _chunk_records(rec, ci)
        walked = None if indexed else _walk_offsets(records, set(wanted))
        for c in chans if chans is not None else sorted(walked or {}):
            offs = (
                walked[c]
                if walked is not None
                else _index_offsets(rec, ci.message_index_offsets[c] - ci.chunk_start_offset, c)
            )
            offsets[c].append(offs + base)
            ends[c].append(np.full(offs.size, base + len(records), dtype=np.int64))
            begins[c].append(np.full(offs.size, base, dtype=np.int64))
        pieces.append(records)
        base += len(records)
        if base >= BATCH_BYTES:
            decode_batch()
            base = 0
    decode_batch()


def _chunk_records(rec: bytes, ci: Any) -> bytes:
    """The decompressed, CRC-checked records of a chunk record
    (:func:`vbench_bag.records.chunk_records`)."""
    try:
        return chunk_records(memoryview(rec)[9 : ci.chunk_length])
    except CorruptRecordError as exc:
        raise _CorruptError(f"chunk at {ci.chunk_start_offset}: {exc}") from None


def _walk_offsets(records: bytes, wanted: set[int]) -> dict[int, np.ndarray]:
    """Per wanted channel, the offsets of its message records in a chunk's records, found by
    walking them (a chunk written without message indexes)."""
    out: dict[int, list[int]] = {}
    pos, end = 0, len(records)
    while pos + 9 <= end:
        op, n = struct.unpack_from("<BQ", records, pos)
        if op == OP_MESSAGE and pos + 11 <= end:
            (ch,) = struct.unpack_from("<H", records, pos + 9)
            if ch in wanted:
                out.setdefault(ch, []).append(pos)
        pos += 9 + n
    if pos != end:
        raise _CorruptError("a record inside a chunk runs past it")
    return {c: np.array(v, dtype=np.int64) for c, v in out.items()}


def _index_offsets(rec: bytes, at: int, channel: int) -> np.ndarray:
    """The record offsets (in the chunk's records) listed by a message index record."""
    if at < 0 or at + 15 > len(rec) or rec[at] != OP_MESSAGE_INDEX:
        raise _CorruptError("a message index is not where the chunk index says")
    ch, n = struct.unpack_from("<HI", rec, at + 9)
    if ch != channel or at + 15 + n > len(rec) or n % 16:
        raise _CorruptError("a message index does not parse")
    pairs = np.frombuffer(rec, dtype="<u8", count=n // 8, offset=at + 15).reshape(-1, 2)
    return pairs[:, 1].astype(np.int64)


def _channel_data(
    buf: np.ndarray,
    records: bytes,
    offs: np.ndarray,
    begins: np.ndarray,
    ends: np.ndarray,
    channel: int,
) -> list[Rows | bytes]:
    """A channel's message records, checked against their index."""
    if offs.size == 0:
        return []
    if np.any(offs < begins) or np.any(offs + MSG_PREFIX > ends):
        raise _CorruptError("a message offset lies outside its chunk")
    head = Rows(buf, offs, 11).span(0, 11)  # opcode, length (8), channel id (2)
    length = head[:, 1:9].copy().view("<u8").ravel().astype(np.int64)
    chan = head[:, 9:11].copy().view("<u2").ravel()
    if np.any(head[:, 0] != OP_MESSAGE) or np.any(chan != channel) or np.any(length < 22):
        raise _CorruptError("a message record does not match its index")
    size = length - 22
    start = offs + MSG_PREFIX
    if np.any(start + size > ends):
        raise _CorruptError("a message runs past its chunk")
    if np.all(size == size[0]):
        return [Rows(buf, start, int(size[0]))]
    return [records[a : a + b] for a, b in zip(start.tolist(), size.tolist(), strict=True)]


@dataclass(frozen=True)
class Rows:
    """Messages of one length ``size`` starting at byte offsets ``start`` of ``buf``."""

    buf: np.ndarray
    start: np.ndarray
    size: int

    def span(self, off: int, nbytes: int) -> np.ndarray:
        """Bytes [off, off + nbytes) of every message, as an (n, nbytes) array: one fancy
        index over a view of the buffer as overlapping ``nbytes``-wide items, so each message
        is a single memcpy."""
        items = np.ndarray(
            (self.buf.size - nbytes + 1,), dtype=f"V{nbytes}", buffer=self.buf, strides=(1,)
        )
        return items[self.start + off].view(np.uint8).reshape(-1, nbytes)

    @staticmethod
    def of(mat: np.ndarray) -> Rows:
        """Rows over a C-contiguous (n, L) byte matrix."""
        n, size = mat.shape
        return Rows(np.ascontiguousarray(mat).ravel(), np.arange(n, dtype=np.int64) * size, size)


def _decode(parts: list[Rows | bytes], imu: bool) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Stamps and fields of one stream from its gathered data."""
    rows = [r for r in parts if isinstance(r, Rows)]
    if len(rows) == len(parts) and len({r.size for r in rows}) <= 1:
        if not rows:
            return _empty(imu)
        r = (
            rows[0]
            if len(rows) == 1
            else Rows(rows[0].buf, np.concatenate([x.start for x in rows]), rows[0].size)
        )
        if all(x.buf is r.buf for x in rows):
            fast = _decode_rows(r, imu)
            if fast is not None:
                return fast
    msgs = [bytes(x.buf[a : a + x.size]) for x in rows for a in x.start.tolist()]
    msgs += [m for m in parts if isinstance(m, bytes)]
    return _decode_each(msgs, imu)


def _empty(imu: bool) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    st = np.zeros(0, dtype=np.int64)
    if imu:
        return st, {"accel": np.zeros((0, 3)), "cov0": np.zeros(0)}
    return st, {k: np.zeros((0, 0)) for k in ("position", "velocity", "effort")}


def _values(mat: np.ndarray, off: int, dtype: str, n: int) -> np.ndarray:
    """``n`` values of ``dtype`` at byte ``off`` of every row of a byte matrix."""
    size = np.dtype(dtype).itemsize
    if n == 0:
        return np.zeros((mat.shape[0], 0), dtype=dtype)
    return np.ascontiguousarray(mat[:, off : off + n * size]).view(dtype).reshape(-1, n)


def _decode_rows(r: Rows, imu: bool) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
    """Column-wise decode of messages that share one layout; None if they do not: every byte
    outside the stamp and the doubles (frame, names, counts) must equal the first message's."""
    mat = r.span(0, r.size)
    first = mat[0]
    var = np.zeros(r.size, dtype=bool)
    var[4:12] = True  # the stamp
    spans = (
        [(cdr.imu_doubles_offset(first.tobytes()), cdr.IMU_DOUBLES)]
        if imu
        else list(cdr.joint_state_fields(first.tobytes()))
    )
    for off, n in spans:
        var[off : off + 8 * n] = True
    const = np.concatenate(([0], (~var).astype(np.int8), [0]))
    starts, stops = np.flatnonzero(np.diff(const) == 1), np.flatnonzero(np.diff(const) == -1)
    for a, b in zip(starts.tolist(), stops.tolist(), strict=True):  # the constant runs
        if np.any(mat[:, a:b] != first[a:b]):
            return None  # frames, names or lengths differ: decode one by one
    stamps = _values(mat, 4, "<i4", 1).ravel().astype(np.int64) * 1_000_000_000
    stamps += _values(mat, 8, "<u4", 1).ravel()
    if imu:
        a0 = spans[0][0] + 8 * cdr.IMU_LINEAR_ACCEL  # linear_acceleration xyz, cov[0]: adjacent
        d = _values(mat, a0, "<f8", 4)
        return stamps, {"accel": d[:, :3].copy(), "cov0": d[:, 3].copy()}
    keys = ("position", "velocity", "effort")
    return stamps, {k: _values(mat, off, "<f8", n) for k, (off, n) in zip(keys, spans, strict=True)}


def _decode_each(rows: list[bytes], imu: bool) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Message-by-message decode (streams whose messages differ in shape)."""
    if imu:
        dec = [cdr.decode_imu(b) for b in rows]
        a0 = cdr.IMU_LINEAR_ACCEL
        return np.array([d[0] for d in dec], dtype=np.int64), {
            "accel": np.array([d[2][a0 : a0 + 3] for d in dec]).reshape(-1, 3),
            "cov0": np.array([d[2][a0 + 3] for d in dec]),
        }
    js = [cdr.decode_joint_state(b) for b in rows]
    return np.array([m.stamp_ns for m in js], dtype=np.int64), {
        "position": _stack([m.position for m in js]),
        "velocity": _stack([m.velocity for m in js]),
        "effort": _stack([m.effort for m in js]),
    }


def _stack(rows: list[tuple[float, ...]]) -> np.ndarray:
    width = max((len(r) for r in rows), default=0)
    out = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out
