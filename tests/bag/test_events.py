"""The event log in a bag: written as the recorder writes it (every contract topic), read back by
``vbench_bag.events`` and by rosbags (an independent reader) from the bytes rclpy serialises;
its schema and QoS metadata; a bag without it; refusals; and ``vbench bag recover`` keeps it."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
import yaml

from vbench_bag import cdr
from vbench_bag.errors import BagReadError
from vbench_bag.events import read_events
from vbench_bag.layout import mcap_name
from vbench_bag.writer import BagWriter
from vbench_cli.main import main
from vbench_core import contract
from vbench_core.events import ERROR, FATAL, INFO, Event

T0 = 1_800_000_000 * 10**9
MS = 1_000_000
# (stamp, level, who, what), in publish order: the start is stamped before the first sample
# (the wall clock), the reset shares the e-stop's stamp (no sample came between them)
EVENTS = (
    Event(T0 - 250 * MS, INFO, "console/a1b2", "start: hp_original D 15 km/h"),
    Event(T0 + 1500 * MS, ERROR, "vbench_supervisor", "trip: sprung accel 52.1 m/s² > 49"),
    Event(T0 + 900 * MS, INFO, "console/a1b2", "stop"),  # published late, stamped earlier
    Event(T0 + 2000 * MS, FATAL, "console/a1b2", "e-stop"),
    Event(T0 + 2000 * MS, INFO, "console/a1b2", "reset, acknowledged: 'checked the rig'"),
)


def rclpy_log(e: Event) -> bytes:
    """The bytes rclpy's typesupport serialises for an event (what the recorder receives)."""
    from rcl_interfaces.msg import Log
    from rclpy.serialization import serialize_message

    m = Log(level=e.level, name=e.who, msg=e.text, file="", function="", line=0)
    m.stamp.sec, m.stamp.nanosec = divmod(e.stamp_ns, 10**9)
    return bytes(serialize_message(m))


def write_events_bag(folder: Path, events: tuple[Event, ...] = EVENTS) -> None:
    """A bag of every contract topic: 3 s of accelerometer samples, the events between them
    (log time: 1 ms after each one's publish order slot)."""
    imu = cdr.ImuCodec(contract.FRAME_SPRUNG_MASS)
    w = BagWriter(folder, contract.TOPICS, {"suspension": "test"})
    for k in range(3000):
        t = T0 + k * MS
        w.write(contract.ACCELEROMETER.name, imu.encode(*divmod(t, 10**9), [0.0] * 37), t, t)
        if k % 500 == 1 and k // 500 < len(events):
            w.write(contract.EVENTS.name, rclpy_log(events[k // 500]), t, t)
    w.close({"outcome": "completed"})


def test_events_read_back_as_rosbags_reads_them(tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    bag = tmp_path / "b"
    write_events_bag(bag)
    got = read_events(bag)
    with AnyReader([bag]) as rd:
        conns = [c for c in rd.connections if c.topic == contract.EVENTS.name]
        assert [c.msgtype for c in conns] == ["rcl_interfaces/msg/Log"]
        ref = []
        for c, _, raw in rd.messages(connections=conns):
            m = rd.deserialize(raw, c.msgtype)
            ref.append(Event(m.stamp.sec * 10**9 + m.stamp.nanosec, m.level, m.name, m.msg))
        qos = conns[0].ext.offered_qos_profiles
    # rosbags' events in stamp order (stable: the e-stop before its reset) are the published ones
    assert ref == list(EVENTS)
    assert got == sorted(ref, key=lambda e: e.stamp_ns)
    assert [e.text for e in got[-2:]] == ["e-stop", EVENTS[-1].text]
    assert read_events(mcap_name(bag)) == got  # the .mcap alone, too
    # the contract QoS as the channel's offered profile, in the channel and in metadata.yaml
    assert len(qos) == 1 and qos[0].durability.name == "TRANSIENT_LOCAL"
    assert qos[0].reliability.name == "RELIABLE" and qos[0].depth == 100
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    listed = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    ev = listed[contract.EVENTS.name]
    assert ev["message_count"] == len(EVENTS)
    assert ev["topic_metadata"]["type"] == "rcl_interfaces/msg/Log"
    assert ev["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"


def test_a_bag_without_the_channel_has_no_events(tmp_path: Path) -> None:
    w = BagWriter(tmp_path / "old", contract.STREAMS, {})
    w.close({"outcome": "completed"})
    assert read_events(tmp_path / "old") == []


def test_refusals_are_one_line(tmp_path: Path) -> None:
    with pytest.raises(BagReadError, match="not found"):
        read_events(tmp_path / "none")
    other = dataclasses.replace(contract.EVENTS, msg_type="std_msgs/msg/Bool")
    w = BagWriter(tmp_path / "bool", [other], {})
    w.write(other.name, b"\x00\x01\x00\x00\x01", T0, T0)
    w.close({})
    with pytest.raises(BagReadError, match="is std_msgs/msg/Bool, not rcl_interfaces/msg/Log"):
        read_events(tmp_path / "bool")
    w = BagWriter(tmp_path / "short", [contract.EVENTS], {})
    w.write(contract.EVENTS.name, rclpy_log(EVENTS[0])[:-6], T0, T0)
    w.close({})
    with pytest.raises(BagReadError, match="an event on /vbench/events does not decode"):
        read_events(tmp_path / "short")


def test_recover_keeps_the_events(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A recorder killed after its last chunk (no summary, no metadata.yaml): recover copies
    the event channel with its schema, and every event is read back."""
    from mcap.reader import make_reader

    src = tmp_path / "src"
    write_events_bag(src)
    raw = mcap_name(src).read_bytes()
    with open(mcap_name(src), "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    end = max(c.chunk_start_offset + c.chunk_length for c in chunks)
    bag = tmp_path / "b"
    bag.mkdir()
    (bag / mcap_name(src).name.replace("src", "b")).write_bytes(raw[:end])
    assert main(["bag", "recover", str(bag), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["messages"][contract.EVENTS.name] == len(EVENTS)
    assert read_events(bag) == read_events(src)


def test_replay_leaves_the_events_out_unless_named(tmp_path: Path) -> None:
    """As the e-stop: a replayed log would read as a live operator's presses."""
    from vbench_bag.window import default_topics, load_window

    bag = tmp_path / "b"
    write_events_bag(bag)
    names = [t.name for t in contract.TOPICS]
    assert default_topics(names) == [
        n for n in names if n not in (contract.ESTOP.name, contract.EVENTS.name)
    ]
    window = load_window(bag, None)
    assert {c.name for c in window.channels} == set(default_topics(names))
    assert len(window.data) == 3000  # the samples, no event
    named = load_window(bag, [contract.EVENTS.name])
    assert [c.qos for c in named.channels] == [contract.EVENTS_QOS]
    assert [cdr.decode_log(d).msg for d in named.data] == [e.text for e in EVENTS]
