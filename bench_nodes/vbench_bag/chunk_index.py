"""The MCAP writer's chunk indexes, kept as their record bytes: memory that does not grow by a
kilobyte a chunk.

mcap's :class:`~mcap.writer.Writer` keeps one :class:`~mcap.records.ChunkIndex` object per
chunk written, for the summary section it writes at ``finish``. A vbench bag closes a chunk at
least every ``writer.FLUSH_S`` (0.1 s), so that a crash loses little: 36 000 chunks an hour in
real time. As Python objects (a dataclass and its dict of message-index offsets, one entry per
channel) they take about 1 kB each: 14.4 MB for 14 400 chunks (``tracemalloc``), most of a
recorder's growth over a 1 h rehearsal. The same record as bytes is about 150 bytes.

:func:`pack` swaps the writer's list for a :class:`PackedChunkIndexes`, which serialises each
index as it is appended and writes the bytes back in order at ``finish``: the file is byte for
byte the one the stock writer writes (``tests/bag/test_chunk_index.py``). It relies on the
writer's private list (``Writer.__chunk_indices``, mcap 1.6.0, pinned in the locks); a writer
without that attribute is refused at once, so a changed mcap cannot silently keep the objects.
"""

from __future__ import annotations

from collections.abc import Iterator

from mcap.data_stream import RecordBuilder
from mcap.records import ChunkIndex
from mcap.writer import Writer

from vbench_bag.errors import RecordingError

_ATTR = "_Writer__chunk_indices"  # mcap 1.6.0's name for the list (name-mangled)


class _Raw:
    """Records already serialised: ``write`` hands their bytes to a record builder."""

    def __init__(self, data: bytes) -> None:
        self._data = data

    def write(self, stream: RecordBuilder) -> None:
        stream.write(self._data)


class PackedChunkIndexes:
    """A stand-in for the writer's list of chunk indexes: ``append`` keeps the record's bytes,
    and iteration yields them, all at once, for the summary section."""

    def __init__(self) -> None:
        self._buf = bytearray()
        self._count = 0

    def append(self, index: ChunkIndex) -> None:
        b = RecordBuilder()
        index.write(b)
        self._buf += b.end()
        self._count += 1

    def __len__(self) -> int:
        return self._count

    def __iter__(self) -> Iterator[_Raw]:
        if self._buf:
            yield _Raw(bytes(self._buf))

    @property
    def nbytes(self) -> int:
        """The bytes held (B)."""
        return len(self._buf)


def pack(w: Writer) -> PackedChunkIndexes:
    """Replace ``w``'s chunk-index list (empty: call before the first chunk) by a packed one."""
    held = getattr(w, _ATTR, None)
    if not isinstance(held, list):
        raise RecordingError(
            "mcap's Writer keeps no list of chunk indexes where vbench expects it "
            f"({_ATTR}): the mcap version differs from the pinned one"
        )
    if held:
        raise RecordingError("pack the writer's chunk indexes before its first chunk")
    packed = PackedChunkIndexes()
    setattr(w, _ATTR, packed)
    return packed
