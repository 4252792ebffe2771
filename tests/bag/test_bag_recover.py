"""`vbench bag recover` on a reference bag cut mid-file (a recorder killed mid-chunk), read back
with rosbags: the recovered bag holds exactly the messages of the chunks that were complete."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import REPO
from vbench_cli.main import main

SRC = REPO / "bags" / "reference" / "hp_original"


def _rosbags(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Per topic, (log time ns, raw bytes) in file order, read with rosbags."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[int, bytes]]] = {}
    with AnyReader([bag]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, bytes(raw)))
    return out


@pytest.mark.parametrize("cut", [0.37, 0.81])
def test_recovery_of_a_truncated_reference_bag_equals_its_complete_chunks(
    tmp_path: Path, cut: float, capsys: pytest.CaptureFixture[str]
) -> None:
    from mcap.reader import make_reader

    src_mcap = SRC / "hp_original_0.mcap"
    with open(src_mcap, "rb") as fh:
        chunks = sorted(
            make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset
        )
    raw = src_mcap.read_bytes()
    n_bytes = int(len(raw) * cut)
    complete = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= n_bytes]
    torn = next(c for c in chunks if c.chunk_start_offset + c.chunk_length > n_bytes)
    assert len(complete) >= 2
    bag = tmp_path / "hp_original"
    bag.mkdir()
    (bag / "hp_original_0.mcap").write_bytes(raw[:n_bytes])  # no metadata.yaml: it died

    assert main(["bag", "recover", str(bag), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["truncated"] and res["outcome"] in ("recovered", "completed")
    assert (bag / "hp_original_0.mcap.damaged").read_bytes() == raw[:n_bytes]  # kept as it was

    orig, got = _rosbags(SRC), _rosbags(bag)
    last_ok = max(c.message_end_time for c in complete)
    for topic, msgs in orig.items():
        rec = got.get(topic, [])
        # a prefix of the original, byte for byte and with the recorded log times
        assert rec == msgs[: len(rec)], topic
        # every message of the complete chunks, none of the torn one's
        must = sum(1 for t, _ in msgs if t < torn.message_start_time)
        may = sum(1 for t, _ in msgs if t <= last_ok)
        assert must <= len(rec) <= may, (topic, must, len(rec), may)
        assert res["messages"].get(topic, 0) == len(rec)
    assert sum(len(v) for v in got.values()) > 0

    # a second recovery is refused: the damaged original is never overwritten
    assert main(["bag", "recover", str(bag)]) == 2
    assert "already recovered" in capsys.readouterr().err
