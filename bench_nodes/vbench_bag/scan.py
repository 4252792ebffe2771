"""Check every record of an MCAP file, streaming, and say exactly what is intact (no rclpy).

:func:`scan` walks the file record by record from the start (it never trusts the summary for
the data, so a file without a footer is read too) and keeps only file offsets and small
records in memory: a 2 h bag is read in chunk-sized pieces. It checks

- the magic, every record's framing, and that the file ends with a footer and the magic;
- every chunk: its lengths, its decompression and its CRC; a chunk that fails is *bad* and its
  messages are counted as lost per channel from the message indexes that follow it (or from
  the summary's statistics when the summary checks), never guessed;
- that each chunk's message indexes list exactly the messages the chunk holds;
- the data section CRC (when the writer wrote one) and the summary CRC.

A CRC of 0 means "not computed" (MCAP's definition; rosbag2's default chunks carry none): such
a chunk is checked by its framing, its decompression and its message indexes only. A chunk
whose CRC field alone is damaged (stored and computed CRC differ in one byte, its records
parse and match its message indexes exactly) keeps its messages, and the fault is reported;
when the file has a data section CRC, the repair is proven by it (:meth:`Scan.data_crc_ok`
with the corrections applied). A one- or two-byte flip in the leading magic, or in the header's
profile when every schema is ``ros2msg``, is a damaged header, not a foreign file: it is
reported and the scan goes on past it.

Framing lost mid-file (a damaged length) is re-found at the next record that checks: a chunk
whose CRC matches, or a message index, metadata, data-end or footer record that parses to its
exact length. Every finding is one line in :attr:`Scan.problems`.
"""

from __future__ import annotations

import io
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.records import (
    Attachment,
    Channel,
    Footer,
    Header,
    MessageIndex,
    Metadata,
    Schema,
    Statistics,
)

from vbench_bag.records import (
    MAGIC,
    MAX_RECORD,
    OP_ATTACHMENT,
    OP_CHANNEL,
    OP_CHUNK,
    OP_DATA_END,
    OP_FOOTER,
    OP_HEADER,
    OP_MESSAGE,
    OP_MESSAGE_INDEX,
    OP_METADATA,
    OP_SCHEMA,
    OP_STATISTICS,
    SUMMARY_OPS,
    Correction,
    CorruptRecordError,
    bytes_apart,
    chunk_records,
    crc_change,
    decode_chunk,
    inner_records,
    one_byte_apart,
    parse,
    read_at,
)


@dataclass
class ChunkCheck:
    """One chunk record: where it is, whether it checks, and what it holds per channel."""

    offset: int
    ok: bool
    reason: str = ""
    counts: dict[int, int] = field(default_factory=dict)  # messages per channel (good chunks)
    index: dict[int, list[tuple[int, int]]] = field(default_factory=dict)  # (log time, offset)
    indexed: dict[int, int] = field(default_factory=dict)  # per channel, from its indexes
    crc_fault: tuple[int, int] | None = None  # (stored, computed) when only the CRC disagrees
    index_ok: bool = True  # every message index that followed matched the chunk exactly


@dataclass
class Scan:
    """What :func:`scan` found. ``ok`` is True only when nothing at all is wrong."""

    path: Path
    profile: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    chunks: list[ChunkCheck] = field(default_factory=list)
    loose: list[int] = field(default_factory=list)  # offsets of messages outside chunks
    loose_counts: dict[int, int] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    truncated: bool = False
    unknown_loss: list[str] = field(default_factory=list)  # regions whose messages are uncounted
    statistics: Statistics | None = None
    summary_ok: bool = False
    metadata_at: list[int] = field(default_factory=list)  # file offset of each metadata record
    corrections: list[Correction] = field(default_factory=list)  # repairs the scan made
    data_crc_written: int = 0  # the data end record's CRC; 0: not computed (or no data end)
    data_crc_found: int = 0  # CRC of the data section as found
    data_end: int | None = None  # offset of the data end record

    def data_crc_ok(self, extra: tuple[Correction, ...] = ()) -> bool | None:
        """Whether the data section CRC matches once :attr:`corrections` and ``extra`` are
        applied: True proves every record of the data section as corrected (to CRC-32
        strength); None when the writer computed no data CRC (nothing can be proven)."""
        if not self.data_crc_written or self.data_end is None:
            return None
        crc = self.data_crc_found
        for c in (*self.corrections, *extra):
            crc ^= crc_change(
                bytes(a ^ b for a, b in zip(c.found, c.original, strict=True)),
                self.data_end - c.offset - len(c.found),
            )
        return crc == self.data_crc_written

    @property
    def ok(self) -> bool:
        """True when the file is complete and every check passed."""
        return not self.problems and not self.truncated

    def kept(self) -> dict[int, int]:
        """Messages per channel in the chunks that check."""
        out = dict(self.loose_counts)
        for c in self.chunks:
            for ch, n in (c.counts if c.ok else {}).items():
                out[ch] = out.get(ch, 0) + n
        return out

    def lost(self) -> dict[int, int]:
        """Messages lost per channel: from the summary's statistics when it checks, else from
        the message indexes of the bad chunks (see :attr:`unknown_loss` for what neither
        counts)."""
        kept = self.kept()
        if self.statistics is not None and self.summary_ok:
            counts = self.statistics.channel_message_counts
            return {ch: n - kept.get(ch, 0) for ch, n in counts.items() if n > kept.get(ch, 0)}
        out: dict[int, int] = {}
        for c in self.chunks:
            if not c.ok:
                for ch, n in c.indexed.items():
                    out[ch] = out.get(ch, 0) + n
        return out


def _check_chunk(scan: Scan, pos: int, body: bytes) -> ChunkCheck:
    try:
        data, stored, computed = decode_chunk(body)
        check = ChunkCheck(pos, True)
        if stored != computed:
            check = ChunkCheck(pos, False, "chunk fails its CRC", crc_fault=(stored, computed))
        for op, off, rec in inner_records(data):
            if op == OP_SCHEMA:
                s = parse(Schema, rec)
                scan.schemas.setdefault(s.id, s)  # type: ignore[attr-defined]
            elif op == OP_CHANNEL:
                c = parse(Channel, rec)
                scan.channels.setdefault(c.id, c)  # type: ignore[attr-defined]
            elif op == OP_MESSAGE:
                if len(rec) < 22:
                    raise CorruptRecordError("a message record is too short")
                ch, _, log = struct.unpack_from("<HIQ", rec, 0)
                check.counts[ch] = check.counts.get(ch, 0) + 1
                check.index.setdefault(ch, []).append((log, off))
            else:
                raise CorruptRecordError(f"a chunk holds a record of opcode {op}")
        return check
    except CorruptRecordError as exc:
        return ChunkCheck(pos, False, str(exc))


def _settle(scan: Scan, chunk: ChunkCheck | None) -> None:
    """Decide a chunk whose CRC alone disagrees, once its message indexes have been read:
    kept when the stored and computed CRC differ in one byte (the CRC field was hit) and its
    records match the indexes exactly; the CRC field is then a correction."""
    if chunk is None or chunk.crc_fault is None:
        return
    stored, computed = chunk.crc_fault
    n = sum(chunk.counts.values())
    matched = chunk.index_ok and chunk.indexed == chunk.counts
    if matched and one_byte_apart(stored, computed):
        chunk.ok = True
        scan.corrections.append(
            Correction(chunk.offset + 33, struct.pack("<I", stored), struct.pack("<I", computed))
        )
        scan.problems.append(
            f"chunk at byte {chunk.offset}: its CRC field is damaged (stored {stored:#010x}, "
            f"computed {computed:#010x}, one byte apart) while its {n} messages match their "
            "message index: kept"
        )
    else:
        scan.problems.append(f"chunk at byte {chunk.offset}: chunk fails its CRC")


def _resync(fh: BinaryIO, start: int, size: int) -> int | None:
    """The offset of the next record after ``start`` that checks, or None."""
    block = 1 << 20
    pos = start
    while pos < size:
        buf = read_at(fh, pos, block + 16)
        for i in range(min(block, len(buf))):
            op = buf[i]
            if op not in (OP_CHUNK, OP_MESSAGE_INDEX, OP_METADATA, OP_DATA_END, OP_FOOTER):
                continue
            at = pos + i
            if i + 9 <= len(buf):
                (n,) = struct.unpack_from("<Q", buf, i + 1)
            else:
                hdr = read_at(fh, at, 9)
                if len(hdr) < 9:
                    return None
                (n,) = struct.unpack_from("<Q", hdr, 1)
            if at + 9 + n > size or (op != OP_CHUNK and n > MAX_RECORD):
                continue
            body = read_at(fh, at + 9, n)
            try:
                if op == OP_CHUNK:
                    chunk_records(body)
                elif op == OP_MESSAGE_INDEX:
                    parse(MessageIndex, body)
                elif op == OP_METADATA:
                    parse(Metadata, body)
                elif (op == OP_DATA_END and n != 4) or (op == OP_FOOTER and n != 20):
                    continue
            except CorruptRecordError:
                continue
            return at
        pos += block
    return None


def scan(path: Path) -> Scan:
    """Check ``path`` record by record; see the module docstring.

    Raises:
        CorruptRecordError: the file does not start with the MCAP magic and a header.
    """
    out = Scan(path)
    with open(path, "rb") as fh:
        walk = _Walk(out, fh)
        walk.run()
    _mend_profile(out)
    if out.data_crc_ok() is False:
        where = (
            ""
            if any(not c.ok for c in out.chunks) or out.problems
            else " while every chunk and index checks: a metadata record, attachment, "
            "schema or channel outside the chunks is damaged (none proven)"
        )
        out.problems.append(f"the data section fails its CRC{where}")
    if walk.summary_checked and not out.summary_ok:
        out.problems.append("the summary section fails its CRC")
    return out


class _Walk:
    """One pass over a file's records, in file order (the state of :func:`scan`)."""

    def __init__(self, out: Scan, fh: BinaryIO) -> None:
        self.out, self.fh = out, fh
        fh.seek(0, io.SEEK_END)
        self.size = fh.tell()
        self.pos = 8
        self.last_chunk: ChunkCheck | None = None
        self.data_crc = 0
        self.summary_start: int | None = None
        self.footer: Footer | None = None
        self.summary_stats: Statistics | None = None
        self.summary_checked = False
        self.done = False

    def run(self) -> None:
        """Walk every record, then settle what the end of the file says."""
        out = self.out
        magic = read_at(self.fh, 0, 8)
        if magic != MAGIC:
            if bytes_apart(magic, MAGIC) > 2:
                raise CorruptRecordError(f"'{out.path}' is not an MCAP file")
            out.problems.append(f"the leading magic is damaged ({magic!r}): repaired")
            out.corrections.append(Correction(0, magic, MAGIC))
        self.data_crc = zlib.crc32(magic)  # as found: corrections are applied after
        while self.pos < self.size and not self.done:
            self._step()
        _settle(out, self.last_chunk)
        if self.footer is None:
            out.truncated = True
            out.problems.append("the file has no footer: the recorder did not close it")
            if not out.unknown_loss:  # cut at a record boundary: what followed is unknown
                out.unknown_loss.append(f"whatever was to follow byte {self.size}")
        out.data_crc_found = self.data_crc
        if self.footer is not None and self.summary_start is not None:
            out.summary_ok = _summary_checks(self.fh, self.footer, self.summary_start, self.pos)
            out.statistics = self.summary_stats
            self.summary_checked = True

    def _step(self) -> None:
        """Read and check the record at ``pos``; on damage, resynchronise past it."""
        pos, out = self.pos, self.out
        head = read_at(self.fh, pos, 9)
        if len(head) < 9:
            out.truncated = True
            self.done = True
            return
        op, n = struct.unpack("<BQ", head)
        fits = pos + 9 + n <= self.size and (op == OP_CHUNK or n <= MAX_RECORD)
        body = read_at(self.fh, pos + 9, n) if fits else b""
        try:
            if not fits:
                raise CorruptRecordError(f"record at byte {pos} runs past the end of the file")
            self._record(op, n, body)
        except CorruptRecordError as exc:
            self._resync(exc)
            return
        if self.done:  # the footer: the data section's CRC ended before it
            self.pos += 9 + n
            return
        if out.data_end is None:
            self.data_crc = zlib.crc32(head + body, self.data_crc)
        self.pos += 9 + n

    def _record(self, op: int, n: int, body: bytes) -> None:
        """Check one record and note what it holds (raises CorruptRecordError)."""
        out, pos = self.out, self.pos
        in_data = out.data_end is None
        if op == OP_HEADER and pos == 8:
            out.profile = parse(Header, body).profile  # type: ignore[attr-defined]
        elif op == OP_CHUNK:
            self._chunk(body)
        elif op == OP_MESSAGE_INDEX:
            self._message_index(body)
        elif op in (OP_SCHEMA, OP_CHANNEL):
            _definition(out, op, body)
        elif op == OP_MESSAGE and in_data:
            self._loose_message(body)
        elif op == OP_METADATA and in_data:
            out.metadata.append(parse(Metadata, body))  # type: ignore[arg-type]
            out.metadata_at.append(pos)
        elif op == OP_ATTACHMENT and in_data:
            out.attachments.append(_attachment(pos, body))
        elif op == OP_DATA_END and n == 4:
            _settle(out, self.last_chunk)
            self.last_chunk = None
            out.data_end = pos
            (out.data_crc_written,) = struct.unpack("<I", body)
            self.summary_start = pos + 9 + n
        elif op == OP_STATISTICS:
            self.summary_stats = parse(Statistics, body)  # type: ignore[assignment]
        elif op == OP_FOOTER and n == 20:
            self._footer(n, body)
        elif op not in SUMMARY_OPS:  # indexes and summary offsets are rebuilt, not read
            raise CorruptRecordError(f"unknown record opcode {op} at byte {pos}")

    def _chunk(self, body: bytes) -> None:
        _settle(self.out, self.last_chunk)
        self.last_chunk = _check_chunk(self.out, self.pos, body)
        self.out.chunks.append(self.last_chunk)
        if not self.last_chunk.ok and self.last_chunk.crc_fault is None:
            self.out.problems.append(f"chunk at byte {self.pos}: {self.last_chunk.reason}")

    def _message_index(self, body: bytes) -> None:
        mi = parse(MessageIndex, body)
        chunk = self.last_chunk
        if chunk is None:
            raise CorruptRecordError("a message index precedes every chunk")
        ch, recs = mi.channel_id, mi.records  # type: ignore[attr-defined]
        chunk.indexed[ch] = chunk.indexed.get(ch, 0) + len(recs)
        if sorted(recs) != sorted(chunk.index.get(ch, [])):
            chunk.index_ok = False
            if chunk.ok:
                self.out.problems.append(
                    f"message index at byte {self.pos} does not match its chunk (rebuilt)"
                )

    def _loose_message(self, body: bytes) -> None:
        if len(body) < 22:
            raise CorruptRecordError(f"message record at byte {self.pos} is too short")
        (ch,) = struct.unpack_from("<H", body)
        self.out.loose.append(self.pos)
        self.out.loose_counts[ch] = self.out.loose_counts.get(ch, 0) + 1

    def _footer(self, n: int, body: bytes) -> None:
        self.footer = parse(Footer, body)  # type: ignore[assignment]
        end = self.pos + 9 + n
        if read_at(self.fh, end, 9) != MAGIC or end + 8 != self.size:
            raise CorruptRecordError("the footer is not followed by the closing magic")
        self.done = True

    def _resync(self, exc: CorruptRecordError) -> None:
        """Find the next record that checks after a damaged one; count the gap as unknown."""
        out, pos = self.out, self.pos
        _settle(out, self.last_chunk)
        nxt = _resync(self.fh, pos + 1, self.size)
        if nxt is None:  # nothing that checks follows: the file ends here
            out.truncated = True
            out.unknown_loss.append(f"the record at byte {pos} and after ({exc})")
            self.done = True
            return
        out.problems.append(str(exc))
        out.unknown_loss.append(f"bytes {pos}-{nxt} (damaged framing)")
        self.last_chunk = ChunkCheck(pos, False, "damaged framing")  # owns the next indexes
        out.chunks.append(self.last_chunk)
        if out.data_end is None:
            self.data_crc = zlib.crc32(read_at(self.fh, pos, nxt - pos), self.data_crc)
        self.pos = nxt


def _definition(out: Scan, op: int, body: bytes) -> None:
    """Keep a schema or channel record (the first of each id)."""
    if op == OP_SCHEMA:
        s = parse(Schema, body)
        out.schemas.setdefault(s.id, s)  # type: ignore[attr-defined]
    else:
        c = parse(Channel, body)
        out.channels.setdefault(c.id, c)  # type: ignore[attr-defined]


def _attachment(pos: int, body: bytes) -> Attachment:
    """An attachment record that checks its own CRC (0: not computed)."""
    att = parse(Attachment, body)
    (crc,) = struct.unpack_from("<I", body, len(body) - 4)
    if crc and zlib.crc32(body[:-4]) != crc:
        raise CorruptRecordError(f"attachment at byte {pos} fails its CRC")
    return att  # type: ignore[return-value]


def _mend_profile(out: Scan) -> None:
    """A header whose profile is damaged (or that does not parse) while every schema is
    ``ros2msg`` and every channel ``cdr``: the profile is ``ros2``, and the fault is reported.
    Raises CorruptRecordError when the header is gone and nothing says what the file is."""
    ros2 = bool(out.schemas) and all(x.encoding == "ros2msg" for x in out.schemas.values())
    ros2 = ros2 and all(c.message_encoding == "cdr" for c in out.channels.values())
    if out.profile == "ros2" or (out.profile and not ros2):
        return
    if out.profile and bytes_apart(out.profile.encode(), b"ros2") == 1:
        at = 8 + 9 + 4  # the profile string of the header record, after its length
        out.corrections.append(Correction(at, out.profile.encode(), b"ros2"))
        out.problems.append(
            f"the header's profile is damaged ({out.profile!r}): 'ros2', as every schema is ros2msg"
        )
        out.profile = "ros2"
        return
    if not out.profile and ros2:
        out.problems.append(
            "the header record is damaged: profile taken as 'ros2', as every schema is ros2msg"
        )
        out.profile = "ros2"
        return
    raise CorruptRecordError(f"'{out.path}' has no MCAP header")


def _summary_checks(fh: BinaryIO, footer: Footer, summary_start: int, footer_end: int) -> bool:
    """Whether the footer's summary CRC matches (True when the writer wrote none)."""
    if footer.summary_crc == 0:
        return True
    start = footer.summary_start or summary_start
    if not 8 <= start <= footer_end - 4:  # a damaged footer points outside the file
        return False
    # CRC of the summary section and the footer up to (not including) the CRC field itself
    data = read_at(fh, start, footer_end - 4 - start)
    return zlib.crc32(data) == footer.summary_crc


def whole_file_crcs(fh: BinaryIO) -> str | None:
    """Check a finished file's data section CRC and summary CRC from its footer, streaming:
    the cheap check that finds damage anywhere outside the chunks (a metadata record, a
    message index, the summary). Returns what fails, or None. CRCs the writer left at 0 are
    not checked."""
    fh.seek(0, io.SEEK_END)
    size = fh.tell()
    tail = read_at(fh, size - 37, 37) if size >= 8 + 37 else b""
    if len(tail) != 37 or tail[29:] != MAGIC or tail[0] != OP_FOOTER:
        return "the file does not end with a footer and the MCAP magic"
    length, summary_start, _, summary_crc = struct.unpack_from("<QQQI", tail, 1)
    footer_at = size - 37
    if length != 20 or summary_start > footer_at:
        return "the footer does not parse"
    data_end = (summary_start or footer_at) - 13
    head = read_at(fh, data_end, 13) if data_end >= 8 else b""
    if len(head) != 13 or head[0] != OP_DATA_END or head[1:9] != struct.pack("<Q", 4):
        return "no data end record where the footer says the data section ends"
    (data_crc,) = struct.unpack_from("<I", head, 9)
    if data_crc and _crc_range(fh, 0, data_end) != data_crc:
        return "the data section fails its CRC"
    start = summary_start or footer_at
    if summary_crc and _crc_range(fh, start, footer_at + 25) != summary_crc:
        return "the summary section fails its CRC"
    return None


def _crc_range(fh: BinaryIO, start: int, end: int, block: int = 8 << 20) -> int:
    crc = 0
    fh.seek(start)
    pos = start
    while pos < end:
        buf = fh.read(min(block, end - pos))
        if not buf:
            break
        crc = zlib.crc32(buf, crc)
        pos += len(buf)
    return crc
