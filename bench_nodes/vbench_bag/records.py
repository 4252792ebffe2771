"""MCAP records as :mod:`vbench_bag.scan` checks them: opcodes, parsing a record to its exact
length, decoding a chunk (a CRC of 0 is "not computed"), and CRC-32 arithmetic for repairs that
the data section CRC can prove. No rclpy.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.records import Message

OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 1, 2, 3, 4, 5, 6
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_ATTACHMENT, OP_ATTACHMENT_INDEX = 7, 8, 9, 10
OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX, OP_SUMMARY_OFFSET, OP_DATA_END = 11, 12, 13, 14, 15
MAGIC = b"\x89MCAP0\r\n"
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


@dataclass(frozen=True)
class Correction:
    """Bytes at ``offset`` of the file found as ``found`` and believed to have been
    ``original``: a repair that the data section CRC can prove."""

    offset: int
    found: bytes
    original: bytes


def read_at(fh: BinaryIO, pos: int, n: int) -> bytes:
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


def parse(cls: type, body: bytes) -> object:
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
