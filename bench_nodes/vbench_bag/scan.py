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
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.records import (
    Attachment,
    Channel,
    Footer,
    Header,
    Message,
    MessageIndex,
    Metadata,
    Schema,
    Statistics,
)

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 1, 2, 3, 4, 5, 6
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_ATTACHMENT, OP_ATTACHMENT_INDEX = 7, 8, 9, 10
OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX, OP_SUMMARY_OFFSET, OP_DATA_END = 11, 12, 13, 14, 15
SUMMARY_OPS = {
    OP_SCHEMA,
    OP_CHANNEL,
    OP_CHUNK_INDEX,
    OP_ATTACHMENT_INDEX,
    OP_STATISTICS,
    OP_METADATA_INDEX,
    OP_SUMMARY_OFFSET,
}
MAX_RECORD = 256 * 1024 * 1024  # any non-chunk record longer than this is a damaged length
_MSG_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_PARSE_ERRORS = (struct.error, ValueError, UnicodeDecodeError, EOFError, KeyError, IndexError)


class CorruptRecordError(Exception):
    """A record that does not check (internal to the scan)."""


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


@dataclass(frozen=True)
class Correction:
    """Bytes at ``offset`` of the file found as ``found`` and believed to have been
    ``original``: a repair that the data section CRC can prove."""

    offset: int
    found: bytes
    original: bytes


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


def _read_at(fh: BinaryIO, pos: int, n: int) -> bytes:
    fh.seek(pos)
    return fh.read(n)


def crc_change(delta: bytes, trailing: int) -> int:
    """How a CRC-32 changes when ``delta`` is XORed into the data ``trailing`` bytes before
    its end (CRC-32 is affine: the change depends on the delta and its distance to the end
    only). Streams the trailing zeros: about a second per GiB."""
    block = bytes(min(trailing, 1 << 22))
    a, b = zlib.crc32(delta), zlib.crc32(bytes(len(delta)))
    left = trailing
    while left > 0:
        piece = block if left >= len(block) else block[:left]
        a, b = zlib.crc32(piece, a), zlib.crc32(piece, b)
        left -= len(piece)
    return a ^ b


def one_byte_apart(a: int, b: int) -> bool:
    """Whether two 32-bit values differ, and only within one of their four bytes."""
    d = a ^ b
    return d != 0 and any(d & ~(0xFF << (8 * i)) == 0 for i in range(4))


def bytes_apart(a: bytes, b: bytes) -> int:
    """How many bytes two equal-length strings differ in (more than either's length if the
    lengths differ)."""
    return sum(x != y for x, y in zip(a, b, strict=True)) if len(a) == len(b) else len(a) + 1


def _parse(cls: type, body: bytes) -> object:
    """Parse a record body with the mcap library, requiring it to use every byte."""
    stream = ReadDataStream(io.BytesIO(body))
    try:
        rec = cls.read(stream)  # type: ignore[attr-defined]
    except (*_PARSE_ERRORS, McapError) as exc:
        why = exc or type(exc).__name__
        raise CorruptRecordError(f"{cls.__name__} does not parse ({why})") from None
    if stream.count != len(body):
        raise CorruptRecordError(f"{cls.__name__} of {len(body)} bytes parses to {stream.count}")
    return rec


def chunk_records(body: bytes | memoryview) -> bytes:
    """The decompressed, CRC-checked records of a chunk record body (the record without its
    opcode and length; a CRC of 0 is "not computed"); raises CorruptRecordError."""
    data, stored, computed = decode_chunk(body)
    if stored != computed:
        raise CorruptRecordError("chunk fails its CRC")
    return data


def decode_chunk(body: bytes | memoryview) -> tuple[bytes, int, int]:
    """(records, stored CRC, computed CRC) of a chunk record body whose framing and
    decompression check; the computed CRC is 0 when the stored one is (not computed).
    Raises CorruptRecordError."""
    try:
        usize, crc, clen = struct.unpack_from("<QII", body, 16)
        comp = bytes(body[32 : 32 + clen]).decode()
        (rlen,) = struct.unpack_from("<Q", body, 32 + clen)
    except _PARSE_ERRORS:
        raise CorruptRecordError("chunk header does not parse") from None
    if 40 + clen + rlen != len(body):
        raise CorruptRecordError("chunk lengths do not add up")
    data: bytes | memoryview = body[40 + clen :]
    if usize > MAX_RECORD:
        raise CorruptRecordError("chunk claims an implausible size")
    if comp == "zstd":
        import zstandard

        try:
            data = zstandard.ZstdDecompressor().decompress(data, max_output_size=usize)
        except zstandard.ZstdError as exc:
            raise CorruptRecordError(f"chunk does not decompress ({exc})") from None
    elif comp == "lz4":
        import lz4.frame

        try:
            data = lz4.frame.decompress(data)
        except RuntimeError as exc:
            raise CorruptRecordError(f"chunk does not decompress ({exc})") from None
    elif comp:
        raise CorruptRecordError(f"chunk has unknown compression {comp!r}")
    data = bytes(data)
    if len(data) != usize:
        raise CorruptRecordError("chunk decompresses to the wrong size")
    return data, crc, zlib.crc32(data) if crc else 0


def inner_records(data: bytes) -> Iterator[tuple[int, int, bytes]]:
    """(opcode, offset, body) of each record inside decompressed chunk data."""
    pos = 0
    while pos < len(data):
        if pos + 9 > len(data):
            raise CorruptRecordError("a record inside a chunk is cut off")
        op, n = struct.unpack_from("<BQ", data, pos)
        if pos + 9 + n > len(data):
            raise CorruptRecordError("a record inside a chunk runs past it")
        yield op, pos, data[pos + 9 : pos + 9 + n]
        pos += 9 + n


def chunk_messages(body: bytes, check_crc: bool = True) -> Iterator[Message]:
    """The messages of a chunk record body that checks (``check_crc`` False: a chunk whose
    CRC field alone the scan found damaged)."""
    records = chunk_records(body) if check_crc else decode_chunk(body)[0]
    for op, _, rec in inner_records(records):
        if op == OP_MESSAGE:
            ch, seq, log, pub = _MSG_HEAD.unpack_from(rec)
            yield Message(
                channel_id=ch, sequence=seq, log_time=log, publish_time=pub, data=rec[22:]
            )


def _check_chunk(scan: Scan, pos: int, body: bytes) -> ChunkCheck:
    try:
        data, stored, computed = decode_chunk(body)
        check = ChunkCheck(pos, True)
        if stored != computed:
            check = ChunkCheck(pos, False, "chunk fails its CRC", crc_fault=(stored, computed))
        for op, off, rec in inner_records(data):
            if op == OP_SCHEMA:
                s = _parse(Schema, rec)
                scan.schemas.setdefault(s.id, s)  # type: ignore[attr-defined]
            elif op == OP_CHANNEL:
                c = _parse(Channel, rec)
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
        buf = _read_at(fh, pos, block + 16)
        for i in range(min(block, len(buf))):
            op = buf[i]
            if op not in (OP_CHUNK, OP_MESSAGE_INDEX, OP_METADATA, OP_DATA_END, OP_FOOTER):
                continue
            at = pos + i
            if i + 9 <= len(buf):
                (n,) = struct.unpack_from("<Q", buf, i + 1)
            else:
                hdr = _read_at(fh, at, 9)
                if len(hdr) < 9:
                    return None
                (n,) = struct.unpack_from("<Q", hdr, 1)
            if at + 9 + n > size or (op != OP_CHUNK and n > MAX_RECORD):
                continue
            body = _read_at(fh, at + 9, n)
            try:
                if op == OP_CHUNK:
                    chunk_records(body)
                elif op == OP_MESSAGE_INDEX:
                    _parse(MessageIndex, body)
                elif op == OP_METADATA:
                    _parse(Metadata, body)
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
        fh.seek(0, io.SEEK_END)
        size = fh.tell()
        magic = _read_at(fh, 0, 8)
        if magic != MAGIC:
            if bytes_apart(magic, MAGIC) > 2:
                raise CorruptRecordError(f"'{path}' is not an MCAP file")
            out.problems.append(f"the leading magic is damaged ({magic!r}): repaired")
            out.corrections.append(Correction(0, magic, MAGIC))
        pos = 8
        last_chunk: ChunkCheck | None = None
        data_crc = zlib.crc32(magic)  # as found: corrections are applied after
        data_end: int | None = None  # offset of the data end record
        written_data_crc: int | None = None
        summary_start: int | None = None
        footer: Footer | None = None
        summary_stats: Statistics | None = None
        while pos < size:
            head = _read_at(fh, pos, 9)
            if len(head) < 9:
                out.truncated = True
                break
            op, n = struct.unpack("<BQ", head)
            fits = pos + 9 + n <= size and (op == OP_CHUNK or n <= MAX_RECORD)
            body = _read_at(fh, pos + 9, n) if fits else b""
            try:
                if not fits:
                    raise CorruptRecordError(f"record at byte {pos} runs past the end of the file")
                if op == OP_HEADER and pos == 8:
                    out.profile = _parse(Header, body).profile  # type: ignore[attr-defined]
                elif op == OP_CHUNK:
                    _settle(out, last_chunk)
                    last_chunk = _check_chunk(out, pos, body)
                    out.chunks.append(last_chunk)
                    if not last_chunk.ok and last_chunk.crc_fault is None:
                        out.problems.append(f"chunk at byte {pos}: {last_chunk.reason}")
                elif op == OP_MESSAGE_INDEX:
                    mi = _parse(MessageIndex, body)
                    if last_chunk is None:
                        raise CorruptRecordError("a message index precedes every chunk")
                    ch, recs = mi.channel_id, mi.records  # type: ignore[attr-defined]
                    last_chunk.indexed[ch] = last_chunk.indexed.get(ch, 0) + len(recs)
                    if sorted(recs) != sorted(last_chunk.index.get(ch, [])):
                        last_chunk.index_ok = False
                        if last_chunk.ok:
                            out.problems.append(
                                f"message index at byte {pos} does not match its chunk (rebuilt)"
                            )
                elif op == OP_SCHEMA:
                    s = _parse(Schema, body)
                    out.schemas.setdefault(s.id, s)  # type: ignore[attr-defined]
                elif op == OP_CHANNEL:
                    c = _parse(Channel, body)
                    out.channels.setdefault(c.id, c)  # type: ignore[attr-defined]
                elif op == OP_MESSAGE and data_end is None:
                    if len(body) < 22:
                        raise CorruptRecordError(f"message record at byte {pos} is too short")
                    (ch,) = struct.unpack_from("<H", body)
                    out.loose.append(pos)
                    out.loose_counts[ch] = out.loose_counts.get(ch, 0) + 1
                elif op == OP_METADATA and data_end is None:
                    out.metadata.append(_parse(Metadata, body))  # type: ignore[arg-type]
                    out.metadata_at.append(pos)
                elif op == OP_ATTACHMENT and data_end is None:
                    att = _parse(Attachment, body)
                    (crc,) = struct.unpack_from("<I", body, len(body) - 4)
                    if crc and zlib.crc32(body[:-4]) != crc:
                        raise CorruptRecordError(f"attachment at byte {pos} fails its CRC")
                    out.attachments.append(att)  # type: ignore[arg-type]
                elif op == OP_DATA_END and n == 4:
                    _settle(out, last_chunk)
                    last_chunk = None
                    data_end = pos
                    (written_data_crc,) = struct.unpack("<I", body)
                    summary_start = pos + 9 + n
                elif op == OP_STATISTICS:
                    summary_stats = _parse(Statistics, body)  # type: ignore[assignment]
                elif op == OP_FOOTER and n == 20:
                    footer = _parse(Footer, body)  # type: ignore[assignment]
                    if _read_at(fh, pos + 9 + n, 9) != MAGIC or pos + 9 + n + 8 != size:
                        raise CorruptRecordError("the footer is not followed by the closing magic")
                    pos += 9 + n
                    break
                elif op in SUMMARY_OPS:
                    pass  # chunk, attachment and metadata indexes, summary offsets: rebuilt
                else:
                    raise CorruptRecordError(f"unknown record opcode {op} at byte {pos}")
            except CorruptRecordError as exc:
                _settle(out, last_chunk)
                nxt = _resync(fh, pos + 1, size)
                if nxt is None:  # nothing that checks follows: the file ends here
                    out.truncated = True
                    out.unknown_loss.append(f"the record at byte {pos} and after ({exc})")
                    break
                out.problems.append(str(exc))
                out.unknown_loss.append(f"bytes {pos}-{nxt} (damaged framing)")
                last_chunk = ChunkCheck(pos, False, "damaged framing")  # owns the next indexes
                out.chunks.append(last_chunk)
                if data_end is None:
                    data_crc = zlib.crc32(_read_at(fh, pos, nxt - pos), data_crc)
                pos = nxt
                continue
            if data_end is None:
                data_crc = zlib.crc32(head + body, data_crc)
            pos += 9 + n
        _settle(out, last_chunk)
        if footer is None:
            out.truncated = True
            out.problems.append("the file has no footer: the recorder did not close it")
            if not out.unknown_loss:  # cut at a record boundary: what followed is unknown
                out.unknown_loss.append(f"whatever was to follow byte {size}")
        out.data_crc_written, out.data_crc_found = written_data_crc or 0, data_crc
        out.data_end = data_end
        _mend_profile(out)
        if out.data_crc_ok() is False:
            where = (
                ""
                if any(not c.ok for c in out.chunks) or out.problems
                else " while every chunk and index checks: a metadata record, attachment, "
                "schema or channel outside the chunks is damaged (none proven)"
            )
            out.problems.append(f"the data section fails its CRC{where}")
        if footer is not None and summary_start is not None:
            out.summary_ok = _summary_checks(fh, footer, summary_start, pos)
            if not out.summary_ok:
                out.problems.append("the summary section fails its CRC")
            out.statistics = summary_stats
    return out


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
    data = _read_at(fh, start, footer_end - 4 - start)
    return zlib.crc32(data) == footer.summary_crc


def whole_file_crcs(fh: BinaryIO) -> str | None:
    """Check a finished file's data section CRC and summary CRC from its footer, streaming:
    the cheap check that finds damage anywhere outside the chunks (a metadata record, a
    message index, the summary). Returns what fails, or None. CRCs the writer left at 0 are
    not checked."""
    fh.seek(0, io.SEEK_END)
    size = fh.tell()
    tail = _read_at(fh, size - 37, 37) if size >= 8 + 37 else b""
    if len(tail) != 37 or tail[29:] != MAGIC or tail[0] != OP_FOOTER:
        return "the file does not end with a footer and the MCAP magic"
    length, summary_start, _, summary_crc = struct.unpack_from("<QQQI", tail, 1)
    footer_at = size - 37
    if length != 20 or summary_start > footer_at:
        return "the footer does not parse"
    data_end = (summary_start or footer_at) - 13
    head = _read_at(fh, data_end, 13) if data_end >= 8 else b""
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
