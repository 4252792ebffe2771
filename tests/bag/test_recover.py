"""``vbench bag recover`` never certifies damage: byte flips and truncations at many places, a
crash inside the swap, a bag in a folder of another name, and the loader's refusal agreeing
with recover's verdict on every case.

Most cases use a small bag written here by :class:`vbench_bag.writer.BagWriter` with 4 KiB
chunks (so that a few hundred messages span many chunks); the bar's case runs the CLI on a
committed reference bag. Expected values come from the bag as written, read back by the
independent ``mcap`` reader, never from the code under test.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from tests.conftest import REPO, vbench_exe
from vbench_bag import cdr
from vbench_bag import recover as recmod
from vbench_bag import writer as bagmod
from vbench_bag.layout import mcap_file
from vbench_bag.reader import STREAMS, BagReadError, load
from vbench_bag.recover import recover
from vbench_bag.writer import BagWriter, RecordingError, TopicInfo
from vbench_core import contract

REF = REPO / "bags" / "reference"
N = 300  # messages per stream
T0 = 1_800_000_000 * 10**9


def _write_bag(folder: Path, monkeypatch: pytest.MonkeyPatch, close: bool = True) -> BagWriter:
    monkeypatch.setattr(bagmod, "CHUNK_BYTES", 4096)
    monkeypatch.setattr(bagmod, "FLUSH_S", 1e9)
    w = BagWriter(folder, run_info={"suspension": "test"})
    for t in (*STREAMS, contract.STATUS_ROAD):
        w.add_topic(TopicInfo.of(t))
    js1 = cdr.JointStateCodec("actuator", ["actuator"], 1, 1, 0)
    js2 = cdr.JointStateCodec("bench", ["suspension", "tyre"], 2, 0, 2)
    imu = cdr.ImuCodec("sprung_mass")
    for k in range(N):
        stamp = T0 + k * 1_000_000
        sec, ns = divmod(stamp, 10**9)
        w.write(STREAMS[0].name, js1.encode(sec, ns, (0.001 * k,), (0.1,)), stamp + 5, stamp)
        w.write(STREAMS[1].name, js1.encode(sec, ns, (0.002 * k,), (0.2,)), stamp + 6, stamp)
        w.write(
            STREAMS[2].name, imu.encode(sec, ns, [float(k)] * cdr.IMU_DOUBLES), stamp + 7, stamp
        )
        w.write(STREAMS[3].name, js2.encode(sec, ns, (0.1, 0.05), (), (0.0, 0.0)), stamp + 8, stamp)
        if k % 100 == 0:
            w.write(contract.STATUS_ROAD.name, _status(), stamp + 9, stamp)
    if close:
        w.close({"outcome": "completed", "integrity": json.dumps({"clean": True})})
    else:
        w.flush()
    return w


def _status() -> bytes:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import serialize_message

    return bytes(serialize_message(DiagnosticArray()))


def _messages(path: Path) -> dict[str, dict[int, bytes]]:
    """Per topic: log time -> data, by the independent mcap reader (non-seeking, so that a
    recovered or original file is read without trusting our summary)."""
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    out: dict[str, dict[int, bytes]] = {}
    chans: dict[int, str] = {}
    with open(path, "rb") as fh:
        for rec in StreamReader(fh, validate_crcs=True).records:
            if isinstance(rec, Channel):
                chans[rec.id] = rec.topic
            elif isinstance(rec, Message):
                out.setdefault(chans[rec.channel_id], {})[rec.log_time] = rec.data
    return out


def _loads(bag: Path) -> bool:
    try:
        load(bag)
    except BagReadError as exc:
        assert "\n" not in str(exc)
        return False
    return True


def _check_case(bag: Path, original: dict[str, dict[int, bytes]]) -> dict:
    """Recover ``bag``; assert an honest verdict and that every kept message is the
    original's, and that the loader agrees. Returns the verdict (or {"refused": msg})."""
    loader_ok = _loads(bag)
    try:
        res = recover(bag)
    except RecordingError as exc:
        assert "\n" not in str(exc)
        assert not loader_ok
        return {"refused": str(exc)}
    assert res["intact"] == loader_ok, res  # the loader refuses exactly what recover repairs
    if res["intact"]:
        return res
    assert res["outcome"] == "recovered"
    after = _messages(bag / "bag_0.mcap")
    for topic, msgs in after.items():
        for t, data in msgs.items():
            assert original[topic][t] == data  # never a damaged payload
    for topic, msgs in original.items():
        kept = len(after.get(topic, {}))
        assert res["messages"].get(topic, 0) == kept
        if not res["lost_unknown"]:  # then every message is either kept or counted as lost
            assert kept + res["lost"].get(topic, 0) == len(msgs), (topic, res)
        elif kept < len(msgs):
            assert res["lost"].get(topic, 0) <= len(msgs) - kept
    b = load(bag)  # the recovered bag loads, and says what happened
    assert b.run["outcome"] == "recovered"
    integ = b.integrity()
    assert integ.get("clean", False) is False or not integ
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as rd:  # and rosbags, another reader, takes it whole
        assert sum(1 for _ in rd.messages()) == sum(res["messages"].values())
    return res


@pytest.fixture
def small(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[Path, dict]:
    src = tmp_path / "src" / "bag"
    _write_bag(src, monkeypatch)
    return src, _messages(src / "bag_0.mcap")


def test_clean_bag_is_intact_and_left_alone(small: tuple[Path, dict]) -> None:
    src, _ = small
    before = (src / "bag_0.mcap").read_bytes()
    res = recover(src)
    assert res["intact"] and res["outcome"] == "completed" and not res["problems"]
    assert res["messages"][STREAMS[0].name] == N
    assert (src / "bag_0.mcap").read_bytes() == before
    assert sorted(p.name for p in src.iterdir()) == ["bag_0.mcap", "metadata.yaml"]


def test_byte_flips_at_many_places(small: tuple[Path, dict], tmp_path: Path) -> None:
    src, original = small
    data = (src / "bag_0.mcap").read_bytes()
    # and the footer's summary_start (byte 4 of it: it then points past the end of the file)
    footer_start = len(data) - 37 + 9 + 4
    positions = sorted(
        {*range(8, len(data), len(data) // 37), len(data) - 30, len(data) - 3, footer_start}
    )
    with open(src / "bag_0.mcap", "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    # a chunk's compressed records start after opcode, length and 8+8+8+4+4+len("zstd")+8 bytes
    payload = [
        (c.chunk_start_offset + 9 + 44, c.chunk_start_offset + c.chunk_length) for c in chunks
    ]
    outcomes = {"recovered": 0, "refused": 0, "in_chunk": 0}
    for i, pos in enumerate(positions):
        case = tmp_path / f"flip{i}" / "bag"
        shutil.copytree(src, case)
        bad = bytearray(data)
        bad[pos] ^= 0x20
        (case / "bag_0.mcap").write_bytes(bytes(bad))
        res = _check_case(case, original)
        if "refused" in res:
            outcomes["refused"] += 1
            continue
        assert not res["intact"], f"a flip at byte {pos} went unnoticed"  # data CRC: none can
        outcomes["recovered"] += 1
        hit = [(a, b) for a, b in payload if a <= pos < b]
        if hit and _same_records(data[slice(*hit[0])], bad[slice(*hit[0])]):
            # zstd decodes some flipped bytes to the very same records (the chunk's CRC holds):
            # nothing is lost, and the data section's CRC still names the damage
            assert not res["lost"] and "data section fails its CRC" in res["problems"][0]
        elif hit:
            outcomes["in_chunk"] += 1
            assert sum(res["lost"].values()) > 0 and "chunk" in res["problems"][0]
    assert outcomes["refused"] <= 1  # a flip in the header's magic or profile
    assert outcomes["in_chunk"] >= 10


def _same_records(compressed: bytes, flipped: bytes) -> bool:
    """Whether a flipped zstd chunk payload still decodes to the original's records."""
    import zstandard

    def records(b: bytes) -> bytes | None:
        try:
            return zstandard.ZstdDecompressor().decompressobj().decompress(b)
        except zstandard.ZstdError:
            return None

    return records(flipped) == records(compressed)


def test_truncation_at_many_offsets(small: tuple[Path, dict], tmp_path: Path) -> None:
    src, original = small
    data = (src / "bag_0.mcap").read_bytes()
    with open(src / "bag_0.mcap", "rb") as fh:
        first = min(
            c.chunk_start_offset + c.chunk_length
            for c in make_reader(fh).get_summary().chunk_indexes
        )
    for i, cut in enumerate([4, 20, *range(200, len(data), len(data) // 11), len(data) - 1]):
        case = tmp_path / f"cut{i}" / "bag"
        shutil.copytree(src, case)
        (case / "metadata.yaml").unlink()  # as after a crash: the recorder never wrote it
        (case / "bag_0.mcap").write_bytes(data[:cut])
        res = _check_case(case, original)
        if "refused" in res:
            assert cut < first, res  # only a file cut before its first chunk is complete
            continue
        assert res["truncated"] and res["lost_unknown"]
        assert (case / "metadata.yaml").exists()


def test_killed_recorder_keeps_what_it_flushed(tmp_path: Path, monkeypatch) -> None:
    w = _write_bag(tmp_path / "bag", monkeypatch, close=False)  # a recorder that never closed
    assert w.stats[STREAMS[0].name].count == N
    res = recover(tmp_path / "bag")
    assert res["truncated"] and not res["lost"]
    assert res["messages"][STREAMS[0].name] == N  # every flushed message is back
    b = load(tmp_path / "bag")
    assert b.stamps[STREAMS[0].name].size == N
    assert b.run["recorded_outcome"] == "running" and b.run["outcome"] == "recovered"
    w._fh.close()


def test_crash_inside_the_swap_leaves_a_readable_bag(small, tmp_path, monkeypatch) -> None:
    src, original = small
    data = bytearray((src / "bag_0.mcap").read_bytes())
    data[len(data) // 2] ^= 0x01
    case = tmp_path / "crash" / "bag"
    shutil.copytree(src, case)
    (case / "bag_0.mcap").write_bytes(bytes(data))

    def die(*_: object) -> None:
        raise OSError("simulated crash between the link and the replace")

    monkeypatch.setattr(recmod.os, "replace", die)
    with pytest.raises(OSError, match="simulated"):
        recover(case)
    assert (case / "bag_0.mcap").read_bytes() == bytes(data)  # the original, untouched
    monkeypatch.undo()
    res = _check_case(case, original)  # the next recover carries on
    assert res["outcome"] == "recovered" and not (case / "bag_0.mcap.recovering").exists()

    case3 = tmp_path / "crash3" / "bag"  # died after the swap, before metadata.yaml
    shutil.copytree(src, case3)
    (case3 / "metadata.yaml").unlink()
    (case3 / "bag_0.mcap").write_bytes(bytes(data))

    def die_late(*_: object) -> None:
        raise OSError("simulated crash before metadata.yaml")

    monkeypatch.setattr(recmod, "write_metadata_yaml", die_late)
    with pytest.raises(OSError, match=r"before metadata\.yaml"):
        recover(case3)
    monkeypatch.undo()
    assert _loads(case3)  # the new file is whole (found without metadata.yaml)
    with pytest.raises(RecordingError, match="already recovered"):
        recover(case3)
    from rosbags.highlevel import AnyReader

    with AnyReader([case3]) as rd:  # metadata.yaml is back, from the file's rosbag2 record
        assert rd.message_count == sum(len(v) for v in _messages(case3 / "bag_0.mcap").values())

    case2 = tmp_path / "crash2" / "bag"
    shutil.copytree(src, case2)
    (case2 / "bag_0.mcap").write_bytes(bytes(data))

    def fail(*_: object, **__: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(recmod, "_write", fail)
    with pytest.raises(OSError, match="disk full"):
        recover(case2)
    assert sorted(p.name for p in case2.iterdir()) == ["bag_0.mcap", "metadata.yaml"]
    assert (case2 / "bag_0.mcap").read_bytes() == bytes(data)


def test_bag_in_a_folder_of_another_name(small: tuple[Path, dict], tmp_path: Path) -> None:
    src, original = small
    data = bytearray((src / "bag_0.mcap").read_bytes())
    data[len(data) // 3] ^= 0x01
    case = tmp_path / "renamed_by_user"
    shutil.copytree(src, case)
    (case / "bag_0.mcap").write_bytes(bytes(data))
    res = _check_case(case, original)
    assert res["outcome"] == "recovered"
    assert sorted(p.name for p in case.iterdir()) == [
        "bag_0.mcap",
        "bag_0.mcap.damaged",
        "metadata.yaml",
        "metadata.yaml.damaged",
    ]
    with pytest.raises(RecordingError) as again:
        recover(case)
    assert "already recovered" in str(again.value)


def test_every_record_and_attachment_is_kept(tmp_path: Path) -> None:
    from mcap.writer import Writer

    folder = tmp_path / "foreign"
    folder.mkdir()
    f = folder / "x.mcap"
    with open(f, "wb") as fh:
        w = Writer(fh, chunk_size=512)
        w.start(profile="ros2")
        sid = w.register_schema("std_msgs/msg/Bool", "ros2msg", b"bool data\n")
        other = w.register_schema("pkg/msg/Other", "ros2msg", b"int32 x\n")
        c1 = w.register_channel("/not/in/the/contract", "cdr", sid, {"a": "b"})
        c2 = w.register_channel("/other", "cdr", other, {})
        w.add_attachment(1, 2, "calibration.yaml", "text/yaml", b"k: 1\n")
        w.add_metadata("operator", {"name": "ana"})
        for k in range(200):
            w.add_message(c1 if k % 2 else c2, 1000 + k, b"\x00\x01\x00\x00\x01", 1000 + k)
        w.finish()
    data = f.read_bytes()
    f.write_bytes(data[: len(data) - 300])  # no footer, no summary
    res = recover(folder)
    assert res["truncated"]
    with open(f, "rb") as fh:
        r = make_reader(fh)
        assert [(a.name, a.data) for a in r.iter_attachments()] == [("calibration.yaml", b"k: 1\n")]
        names = [m.name for m in r.iter_metadata()]
        assert "operator" in names and names.count("vbench.run") == 1
        topics = {c.topic for c in r.get_summary().channels.values()}
    assert topics == {"/not/in/the/contract", "/other"}
    import yaml

    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    listed = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert set(listed) == topics  # every channel of the file, not only the contract's
    assert listed["/other"]["topic_metadata"]["type"] == "pkg/msg/Other"
    assert meta["relative_file_paths"] == ["x.mcap"]


def test_channel_without_its_schema_is_named(tmp_path: Path) -> None:
    from mcap.writer import Writer

    folder = tmp_path / "noschema"
    folder.mkdir()
    with open(folder / "y.mcap", "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2")
        ch = w.register_channel("/orphan", "cdr", 7, {})
        w.add_message(ch, 1, b"\x00\x01\x00\x00", 1)
        w.finish()
    with pytest.raises(RecordingError, match=r"channel /orphan .* has no schema \(id 7\)"):
        recover(folder)
    assert sorted(p.name for p in folder.iterdir()) == ["y.mcap"]


def test_bar_flipped_reference_bag_is_never_completed(tmp_path: Path) -> None:
    """The bar: a reference bag with one byte flipped inside a chunk."""
    src = REF / "air_spring"
    case = tmp_path / "air_spring"
    shutil.copytree(src, case)
    f = mcap_file(case)
    with open(f, "rb") as fh:
        chunks = sorted(
            make_reader(fh).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset
        )
    ci = chunks[len(chunks) // 2]
    data = bytearray(f.read_bytes())
    data[ci.chunk_start_offset + ci.chunk_length // 2] ^= 0x01
    f.write_bytes(bytes(data))
    with pytest.raises(BagReadError, match="recover"):
        load(case)
    env = dict(os.environ)
    out = subprocess.run(
        [vbench_exe(), "bag", "recover", str(case), "--json"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res["outcome"] == "recovered" and not res["intact"]
    assert sum(res["lost"].values()) > 0 and any("chunk" in p for p in res["problems"])
    b = load(case)
    assert b.run["outcome"] == "recovered" and "lost" in b.run["outcome_reason"]
    for t in STREAMS:
        assert b.stamps[t.name].size + res["lost"].get(t.name, 0) == _count(src, t.name)
    assert np.all(np.diff(b.stamps[STREAMS[0].name]) > 0)


def _count(bag: Path, topic: str) -> int:
    with open(mcap_file(bag), "rb") as fh:
        s = make_reader(fh).get_summary()
    ids = [c.id for c in s.channels.values() if c.topic == topic]
    return s.statistics.channel_message_counts.get(ids[0], 0)


def test_not_an_mcap_is_refused_in_one_line(tmp_path: Path) -> None:
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "junk_0.mcap").write_bytes(b"hello, not an mcap\n" * 5)
    out = subprocess.run(
        [vbench_exe(), "bag", "recover", str(tmp_path / "junk")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "not an MCAP" in out.stderr
