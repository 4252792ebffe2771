"""The fast bag loader against rosbags (an independent reader) on every message, and its
refusals of damaged files."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from tests.conftest import REPO
from vbench_bag import cdr, reader
from vbench_bag.reader import STREAMS, BagReadError, Rows, _decode, load
from vbench_bag.writer import BagWriter
from vbench_core import contract

REF = REPO / "bags" / "reference"
RUNS = ["air_spring", "hp_original", "hp_optimised"]


def _rosbags(bag: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per stream: int64 stamps and the value rows, decoded by rosbags."""
    rows: dict[str, list] = {t.name: [] for t in STREAMS}
    stamps: dict[str, list] = {t.name: [] for t in STREAMS}
    with AnyReader([bag]) as rd:
        conns = [c for c in rd.connections if c.topic in rows]
        for c, _, raw in rd.messages(connections=conns):
            m = rd.deserialize(raw, c.msgtype)
            stamps[c.topic].append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)
            if c.msgtype == "sensor_msgs/msg/Imu":
                a = m.linear_acceleration
                rows[c.topic].append([a.x, a.y, a.z, m.linear_acceleration_covariance[0]])
            else:
                rows[c.topic].append([*m.position, *m.velocity, *m.effort])
    out = {}
    for k in rows:
        st = np.array(stamps[k], dtype=np.int64)
        order = np.argsort(st, kind="stable")
        out[k] = (st[order], np.array(rows[k])[order])
    return out


def _ours(bag) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out = {}
    for t in STREAMS:
        f = bag.fields[t.name]
        vals = (
            np.column_stack([f["accel"], f["cov0"]])
            if "accel" in f
            else np.column_stack([f["position"], f["velocity"], f["effort"]])
        )
        out[t.name] = (bag.stamps[t.name], vals)
    return out


@pytest.mark.parametrize("run", RUNS)
def test_every_message_equals_rosbags(run: str) -> None:
    bag = load(REF / run)
    ref = _rosbags(REF / run)
    ours = _ours(bag)
    for t in STREAMS:
        st, vals = ref[t.name]
        assert st.size > 10_000
        np.testing.assert_array_equal(ours[t.name][0], st)
        np.testing.assert_array_equal(ours[t.name][1], vals)  # bit for bit
    assert bag.run["suspension"] == run


def test_mixed_shapes_fall_back_to_per_message_decoding() -> None:
    a = cdr.JointStateCodec("bench", ["suspension", "tyre"], 2, 0, 2)
    b = cdr.JointStateCodec("other", ["suspension", "tyre"], 2, 0, 2)  # same length
    c = cdr.JointStateCodec("bench", ["suspension"], 1, 0, 1)  # another length
    msgs = [a.encode(1, k, (0.1 * k, 0.2), (), (0.0, 1.0)) for k in range(5)]
    msgs.insert(2, b.encode(1, 99, (9.0, 8.0), (), (1.0, 0.0)))
    same_len = np.frombuffer(b"".join(msgs), np.uint8).reshape(len(msgs), -1)
    st, f = _decode([Rows.of(same_len)], imu=False)  # one length, a frame differs: fallback
    assert st.tolist() == [10**9 + k for k in (0, 1, 99, 2, 3, 4)]
    assert f["position"][2].tolist() == [9.0, 8.0]
    st, f = _decode([Rows.of(same_len), c.encode(2, 0, (5.0,), (), (0.0,))], imu=False)
    assert f["position"].shape == (7, 2) and np.isnan(f["position"][6, 1])


def test_damaged_files_are_refused_never_misread(tmp_path: Path) -> None:
    src = REF / "hp_original" / "hp_original_0.mcap"
    good = _ours(load(src))
    data = src.read_bytes()
    rng = np.random.default_rng(0)
    refused = 0
    for i, pos in enumerate(rng.integers(len(data) // 10, len(data) - 64, 12)):
        bad = bytearray(data)
        bad[pos : pos + 4] = bytes(x ^ 0x5A for x in bad[pos : pos + 4])
        f = tmp_path / f"flip{i}.mcap"
        f.write_bytes(bytes(bad))
        try:
            got = _ours(load(f))
        except BagReadError as exc:
            refused += 1
            assert "\n" not in str(exc)
            continue
        for k, (st, vals) in good.items():  # a flip outside the streams: identical numbers
            np.testing.assert_array_equal(got[k][0], st)
            np.testing.assert_array_equal(got[k][1], vals)
    assert refused >= 8  # most of the file is stream chunks
    cases = {
        "truncated.mcap": data[: len(data) // 2],
        "empty.mcap": b"",
        "text.mcap": b"not an mcap file at all\n" * 10,
    }
    for name, content in cases.items():
        (tmp_path / name).write_bytes(content)
        with pytest.raises(BagReadError) as e:
            load(tmp_path / name)
        assert "\n" not in str(e.value)
    with pytest.raises(BagReadError, match="recover"):
        load(tmp_path / "truncated.mcap")
    (tmp_path / "nobag").mkdir()
    with pytest.raises(BagReadError, match=r"no \.mcap"):
        load(tmp_path / "nobag")


def test_missing_channel_is_refused(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap.writer import Writer

    src = REF / "hp_original" / "hp_original_0.mcap"
    dst = tmp_path / "partial.mcap"
    with open(src, "rb") as fi, open(dst, "wb") as fo:
        r = make_reader(fi)
        w = Writer(fo)
        w.start(profile="ros2")
        ids: dict[int, int] = {}
        for schema, ch, msg in r.iter_messages():
            if ch.topic == contract.ACCELEROMETER.name:
                continue
            if ch.id not in ids:
                sid = w.register_schema(schema.name, schema.encoding, schema.data)
                ids[ch.id] = w.register_channel(ch.topic, ch.message_encoding, sid, ch.metadata)
            w.add_message(ids[ch.id], msg.log_time, msg.data, msg.publish_time)
        w.finish()
    with pytest.raises(BagReadError, match="no channel /vbench/sensors/accel"):
        load(dst)
    shutil.rmtree(tmp_path)


@pytest.mark.parametrize("run", RUNS)
def test_batch_by_batch_decoding_equals_rosbags(run: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """One batch per chunk (the bounded-memory path of a long recording) reads every message
    as rosbags does, bit for bit."""
    monkeypatch.setattr(reader, "BATCH_BYTES", 1)
    ours, ref = _ours(load(REF / run)), _rosbags(REF / run)
    for t in STREAMS:
        np.testing.assert_array_equal(ours[t.name][0], ref[t.name][0])
        np.testing.assert_array_equal(ours[t.name][1], ref[t.name][1])


def test_shapes_that_change_between_batches_are_nan_padded_as_in_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A stream whose layout changes from chunk to chunk (one joint, then two; another
    frame): batch by batch, the same arrays as all in one batch."""
    ticks = iter(range(10**6))
    bw = BagWriter(tmp_path / "mixed", STREAMS, {"fs_hz": "1000"}, clock=lambda: next(ticks))
    one = cdr.JointStateCodec("bench", ["suspension"], 1, 0, 1)
    two = cdr.JointStateCodec("bench", ["suspension", "tyre"], 2, 0, 2)
    other = cdr.JointStateCodec("other", ["suspension", "tyre"], 2, 0, 2)
    imu = cdr.ImuCodec(contract.FRAME_SPRUNG_MASS)
    for k in range(60):
        ns = 10**9 + k * 10**6
        codec = (one, two, other)[k // 20]
        pos = (0.1 * k,) if codec is one else (0.1 * k, 0.2)
        eff = (0.0,) if codec is one else (0.0, 1.0)
        bw.write(contract.DISPLACEMENT.name, codec.encode(1, k * 10**6, pos, (), eff), ns, ns)
        bw.write(contract.ACCELEROMETER.name, imu.encode(1, k * 10**6, [k] * 37), ns, ns)
    bw.close({"outcome": "completed"})
    whole = load(tmp_path / "mixed")
    monkeypatch.setattr(reader, "BATCH_BYTES", 1)
    parts = load(tmp_path / "mixed")
    for t in STREAMS:
        np.testing.assert_array_equal(parts.stamps[t.name], whole.stamps[t.name])
        for k, v in whole.fields[t.name].items():
            np.testing.assert_array_equal(parts.fields[t.name][k], v)
    pos = parts.fields[contract.DISPLACEMENT.name]["position"]
    assert pos.shape == (60, 2) and np.isnan(pos[:20, 1]).all() and pos[59, 1] == 0.2


@pytest.mark.parametrize("hint", ["exact", "short", "long", "none"])
def test_a_wrong_message_count_still_reads_every_message(
    hint: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The summaries' counts only size the arrays: too few (the rest kept aside and joined),
    too many (trimmed) or none (joined), batch by batch, the same bag as rosbags reads."""
    real = reader._message_counts
    shift = {"exact": 0, "short": -7, "long": 5}.get(hint)
    monkeypatch.setattr(
        reader,
        "_message_counts",
        lambda files: {} if shift is None else {t: n + shift for t, n in real(files).items()},
    )
    monkeypatch.setattr(reader, "BATCH_BYTES", 1)
    ours, ref = _ours(load(REF / "hp_original")), _rosbags(REF / "hp_original")
    for t in STREAMS:
        np.testing.assert_array_equal(ours[t.name][0], ref[t.name][0])
        np.testing.assert_array_equal(ours[t.name][1], ref[t.name][1])


def test_kept_fields_are_those_of_the_whole_load(monkeypatch: pytest.MonkeyPatch) -> None:
    """``keep`` drops the other fields, and ``accel_z`` is the IMU's z column alone."""
    whole = load(REF / "air_spring")
    acc, disp = contract.ACCELEROMETER.name, contract.DISPLACEMENT.name
    keep = {acc: (reader.ACCEL_Z, "cov0"), disp: ("effort",)}
    monkeypatch.setattr(reader, "BATCH_BYTES", 1)
    lean = load(REF / "air_spring", keep)
    for t in STREAMS:
        np.testing.assert_array_equal(lean.stamps[t.name], whole.stamps[t.name])
    assert set(lean.fields[acc]) == {reader.ACCEL_Z, "cov0"}
    np.testing.assert_array_equal(
        lean.fields[acc][reader.ACCEL_Z], whole.fields[acc]["accel"][:, 2]
    )
    np.testing.assert_array_equal(lean.fields[acc]["cov0"], whole.fields[acc]["cov0"])
    assert set(lean.fields[disp]) == {"effort"}
    np.testing.assert_array_equal(lean.fields[disp]["effort"], whole.fields[disp]["effort"])
    assert lean.fields[contract.ACTUATOR_SETPOINT.name] == {}
