"""The writer's packed chunk indexes: the same file, byte for byte, as mcap's stock writer."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from vbench_bag import chunk_index
from vbench_bag.errors import RecordingError
from vbench_bag.writer import BagWriter
from vbench_core import contract


def _write(packed: bool, chunks: int) -> bytes:
    """An MCAP of three channels, ``chunks`` chunks of 7 messages each (closed by flush)."""
    fh = io.BytesIO()
    w = Writer(fh, chunk_size=1 << 20, compression=CompressionType.ZSTD, enable_data_crcs=True)
    if packed:
        chunk_index.pack(w)
    w.start(profile="ros2", library="test")
    sid = w.register_schema("s", "ros2msg", b"float64 x")
    ids = [w.register_channel(f"/t{i}", "cdr", sid, {"k": str(i)}) for i in range(3)]
    t = 1_700_000_000_000_000_000
    for c in range(chunks):
        for m in range(7):
            cid = ids[(c + m) % 3] if m < 5 else ids[0]
            w.add_message(cid, t + 1000 * (7 * c + m), bytes([c % 256, m]) * 8, t + m, 0)
        w.flush()
    w.finish()
    return fh.getvalue()


@pytest.mark.parametrize("chunks", [0, 1, 250])
def test_packed_indexes_write_the_stock_writers_file_byte_for_byte(chunks: int) -> None:
    ours, stock = _write(True, chunks), _write(False, chunks)
    assert ours == stock
    summary = make_reader(io.BytesIO(ours)).get_summary()
    assert summary is not None and len(summary.chunk_indexes) == chunks
    assert summary.statistics is not None and summary.statistics.chunk_count == chunks


def test_a_chunk_index_is_kept_in_a_few_hundred_bytes() -> None:
    fh = io.BytesIO()
    w = Writer(fh, chunk_size=1 << 20, compression=CompressionType.ZSTD)
    packed = chunk_index.pack(w)
    w.start(profile="ros2", library="test")
    sid = w.register_schema("s", "ros2msg", b"float64 x")
    ids = [w.register_channel(f"/t{i}", "cdr", sid, {}) for i in range(8)]
    for c in range(100):
        for cid in ids:
            w.add_message(cid, c * 10 + cid, b"\0" * 16, 0, 0)
        w.flush()
    # 8 channels: 9 + 4 x 8 + 4 + 8 x 10 + 8 + 4 + 4 + 2 x 8 = 157 bytes each
    assert len(packed) == 100 and packed.nbytes == 100 * 157
    w.finish()


def test_a_writer_without_the_expected_list_is_refused() -> None:
    class Other:
        pass

    with pytest.raises(RecordingError, match="pinned"):
        chunk_index.pack(Other())  # type: ignore[arg-type]
    w = Writer(io.BytesIO())
    chunk_index.pack(w)
    with pytest.raises(RecordingError, match="pinned"):  # packed already: not a list
        chunk_index.pack(w)


def test_a_bag_writers_summary_indexes_every_chunk(tmp_path: Path) -> None:
    clock = iter(float(i) for i in range(10_000))  # each write 1 s later: a chunk per message
    bw = BagWriter(tmp_path / "b", [contract.ACTUATOR_SETPOINT], {}, clock=lambda: next(clock))
    for k in range(40):
        bw.write(contract.ACTUATOR_SETPOINT.name, b"\0\1\0\0" + bytes(8), 1000 + k, 1000 + k)
    bw.close({"outcome": "completed"})
    with open(tmp_path / "b" / "b_0.mcap", "rb") as fh:
        r = make_reader(fh)
        summary = r.get_summary()
        assert summary is not None and summary.statistics is not None
        assert len(summary.chunk_indexes) == summary.statistics.chunk_count >= 20
        logs = [m.log_time for _, _, m in r.iter_messages(topics=[contract.ACTUATOR_SETPOINT.name])]
    assert logs == [1000 + k for k in range(40)]
