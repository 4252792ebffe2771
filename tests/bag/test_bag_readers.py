"""Independent readers accept our bags with no error and no warning: the reference bags and a
fresh run's bag, through ``mcap`` + ``mcap_ros2`` (every message decoded), rosbags (every
message deserialized), ``rerun mcap convert`` and ``rerun mcap check --full`` (no ``PROBLEM``:
each node's status on its own topic). Bags with every node's status on the one legacy topic
stay readable by compare, replay, recover and the analysis. And the bags
hold what rosbag2 Jazzy writes: schemas byte for byte, publish time = send time never after
log time = receive time, sequence 0, one metadata record per name but ``rosbag2`` (at open and
at close, the last one ``metadata.yaml``'s mapping).

These tests read only what the bag and the readers say (message counts from the summary's
statistics, not fixed numbers), so they hold for any regeneration of the reference bags.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

from tests.conftest import BIN, REPO, next_domain, vbench_exe
from vbench_bag.layout import mcap_file
from vbench_bag.msgdefs import schema_text
from vbench_bag.writer import TopicInfo, channel_metadata
from vbench_core import contract

REF = REPO / "bags" / "reference"
STATUS_NODE = {t.name: node for node, t in contract.STATUS_BY_NODE.items()}
RUNS = ["air_spring", "hp_original", "hp_optimised"]
# one worker runs this module, so that its module fixtures (a fresh run through ROS among them)
# are made once, not once per pytest-xdist worker
pytestmark = pytest.mark.xdist_group("bag_readers")
# a line in Rerun's log at level WARN or ERROR (its analytics banner has neither)
LOG_PROBLEM = re.compile(r"\b(WARN|ERROR)\b|warning:|error:", re.IGNORECASE)
# The one warning Rerun 0.41 logs on rosbag2 Jazzy's own bags: its SequentialWriter writes the
# `rosbag2` record at open() and again at close() (rosbag2_cpp sequential_writer.cpp), and so
# do we; Rerun merges records by name and keeps the last value. Seen word for word on rosbag2's
# test bag rosbag2_cpp/test/rosbag2_cpp/bags/only_topics.mcap (jazzy branch).
ROSBAG2_TWICE = (
    "Key 'serialized_metadata' appears in multiple MCAP metadata records named 'rosbag2'"
)


def _log_problems(text: str) -> list[str]:
    """Rerun's WARN/ERROR lines, but the one it logs on every rosbag2 bag (ROSBAG2_TWICE)."""
    return [ln for ln in text.splitlines() if LOG_PROBLEM.search(ln) and ROSBAG2_TWICE not in ln]


@pytest.fixture(scope="module")
def fresh_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short accelerated run through real processes and DDS."""
    out = tmp_path_factory.mktemp("fresh")
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(next_domain()),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    r = subprocess.run(
        [
            vbench_exe(),
            "run",
            "--suspension",
            "hp_original",
            "--road",
            "D",
            "--speed-kmh",
            "15",
            "--duration-s",
            "3",
            "--seed",
            "2",
            "--highpass-hz",
            "0.1",
            "--out",
            str(out),
            "--name",
            "fresh",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return out / "fresh"


@pytest.fixture(params=[*RUNS, pytest.param("fresh", marks=pytest.mark.ros)])
def bag(request: pytest.FixtureRequest) -> Path:
    if request.param == "fresh":
        return request.getfixturevalue("fresh_bag")
    return REF / request.param


def test_mcap_and_mcap_ros2_decode_every_message(bag: Path) -> None:
    from mcap_ros2.decoder import DecoderFactory

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with open(mcap_file(bag), "rb") as fh:
            rd = make_reader(fh, decoder_factories=[DecoderFactory()])
            stats = rd.get_summary().statistics
            n = 0
            pub_after_log = 0
            last_pub: dict[tuple[str, str], int] = {}
            backwards = 0
            for _, ch, msg, obj in rd.iter_decoded_messages(log_time_order=False):
                assert obj is not None
                n += 1
                pub_after_log += msg.publish_time > msg.log_time
                assert msg.sequence == 0  # rosbag2 Jazzy writes no sequence
                if ch.topic in STATUS_NODE:  # one node per status topic, its own
                    assert [st.name for st in obj.status] == [STATUS_NODE[ch.topic]]
                backwards += msg.publish_time < last_pub.get(ch.topic, 0)
                last_pub[ch.topic] = msg.publish_time
            names = [m.name for m in rd.iter_metadata()]
    assert n == stats.message_count > 0
    assert pub_after_log == 0  # sent before received: never the header's sample stamp
    assert backwards == 0  # each topic's (one publisher's) send times go forward
    assert set(last_pub) >= set(STATUS_NODE)  # road, bench, supervisor, recorder: all heard
    assert contract.LEGACY_STATUS not in last_pub
    twice = {n for n in names if names.count(n) > 1}
    assert twice <= {"rosbag2"} and names.count("rosbag2") <= 2, names  # open and close
    with open(mcap_file(bag), "rb") as fh:
        last = [m for m in make_reader(fh).iter_metadata() if m.name == "rosbag2"][-1]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert yaml.safe_load(last.metadata["serialized_metadata"]) == meta


def test_rosbags_reads_every_message(bag: Path) -> None:
    from rosbags.highlevel import AnyReader

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with AnyReader([bag]) as rd:
            n = 0
            for conn, _, raw in rd.messages():
                rd.deserialize(raw, conn.msgtype)
                n += 1
            assert n == rd.message_count > 0
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == n
    assert meta["ros_distro"] == "jazzy"
    with open(mcap_file(bag), "rb") as fh:
        channels = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    assert {t["topic_metadata"]["name"] for t in meta["topics_with_message_count"]} == channels


def test_schemas_are_rosbag2s_byte_for_byte(bag: Path) -> None:
    with open(mcap_file(bag), "rb") as fh:
        for s in make_reader(fh).get_summary().schemas.values():
            assert s.encoding == "ros2msg"
            assert s.data == schema_text(s.name).encode(), s.name


def test_rerun_converts_without_a_warning(bag: Path, tmp_path: Path) -> None:
    """No WARN or ERROR line but the one rosbag2's own bags get (ROSBAG2_TWICE)."""
    rrd = tmp_path / "out.rrd"
    r = subprocess.run(
        [
            str(BIN / "rerun"),
            "mcap",
            "convert",
            str(mcap_file(bag)),
            "--application-id",
            "vbench",
            "-o",
            str(rrd),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    problems = _log_problems(r.stdout + r.stderr)
    assert not problems, problems
    assert rrd.stat().st_size > 0


def _rerun_check(path: Path, full: bool = True) -> list[str]:
    """``rerun mcap check`` (the shipped CLI; ``--full``: with the header stamps too) on one
    file: its ``ok``/``PROBLEM`` rows, after asserting that it ran and logged no warning."""
    args = ["--full"] if full else []
    r = subprocess.run(
        [str(BIN / "rerun"), "mcap", "check", *args, str(path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    problems = _log_problems(r.stdout + r.stderr)
    assert not problems, problems
    return [ln.strip() for ln in r.stdout.splitlines() if ln.strip().startswith(("ok", "PROBLEM"))]


def test_rerun_check_finds_no_problem(bag: Path) -> None:
    """Every topic is ``ok`` on every timeline (log, publish, and with ``--full`` the header
    stamp), the status topics too: each has one publisher (see the last tests for why one
    topic of four nodes could not pass), and no line says ``PROBLEM``."""
    rows = _rerun_check(mcap_file(bag))
    assert len(rows) >= 12  # 9 topics with messages (the e-stop has none) and the fields
    assert {ln.split()[-2] for ln in rows} >= set(STATUS_NODE)
    bad = [ln for ln in rows if not ln.startswith("ok")]
    assert not bad, bad


def _legacy_info(info: dict) -> dict:
    """A ``rosbag2_bagfile_information`` mapping with its status topics merged into the legacy
    one, as the recorder listed it then: one topic, every publisher's offered QoS."""
    topics = info["topics_with_message_count"]
    status = [t for t in topics if t["topic_metadata"]["name"] in STATUS_NODE]
    merged = dict(
        status[0]["topic_metadata"],
        name=contract.LEGACY_STATUS,
        offered_qos_profiles=[
            q for t in status for q in t["topic_metadata"]["offered_qos_profiles"]
        ],
    )
    rest = [t for t in topics if t not in status]
    n = sum(t["message_count"] for t in status)
    return dict(
        info, topics_with_message_count=[{"topic_metadata": merged, "message_count": n}, *rest]
    )


def _legacy_metadata(name: str, meta: dict[str, str]) -> dict[str, str]:
    """A metadata record as the legacy recorder wrote it: its ``rosbag2`` mapping too."""
    if name == "rosbag2":  # the mapping itself, as rosbag2 writes it
        old = yaml.safe_load(meta["serialized_metadata"])
        meta["serialized_metadata"] = yaml.safe_dump(_legacy_info(old), sort_keys=False)
    return meta


def _legacy_status(src: Path, dst: Path) -> int:
    """Copy bag folder ``src`` to ``dst`` record for record and chunk for chunk (same times,
    bytes, chunk boundaries and metadata records), but with every status message on the one
    topic of bags recorded before one topic per node, ``contract.LEGACY_STATUS``, one channel,
    and ``metadata.yaml`` (and its copy in the file) saying so, as that recorder wrote them.
    Returns the number of status messages moved."""
    from mcap.records import Channel, Chunk, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader, breakup_chunk
    from mcap.writer import Writer

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    out_schema: dict[int, int] = {}
    out_channel: dict[str, int] = {}
    moved = 0
    dst.mkdir()
    info = _legacy_info(
        yaml.safe_load((src / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    )
    (dst / "metadata.yaml").write_text(
        yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False)
    )
    legacy = info["topics_with_message_count"][0]["topic_metadata"]  # its channel says the same
    legacy_meta = channel_metadata(
        TopicInfo(
            legacy["name"],
            legacy["type"],
            tuple(legacy["offered_qos_profiles"]),
            legacy["type_description_hash"],
        )
    )
    with open(mcap_file(src), "rb") as fh, open(dst / mcap_file(src).name, "xb") as out:
        w = Writer(out, use_chunking=True, chunk_size=1 << 30)  # chunks end where src's do
        w.start(profile="ros2", library="test")

        def write(rec: object) -> None:
            nonlocal moved
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                channels[rec.id] = rec
            elif isinstance(rec, Metadata):
                w.add_metadata(rec.name, _legacy_metadata(rec.name, dict(rec.metadata)))
            elif isinstance(rec, Message):
                ch = channels[rec.channel_id]
                sc = schemas[ch.schema_id]
                topic = ch.topic
                meta = dict(ch.metadata)
                if topic in STATUS_NODE:
                    topic, meta, moved = contract.LEGACY_STATUS, legacy_meta, moved + 1
                if sc.id not in out_schema:
                    out_schema[sc.id] = w.register_schema(sc.name, sc.encoding, sc.data)
                if topic not in out_channel:
                    out_channel[topic] = w.register_channel(
                        topic, ch.message_encoding, out_schema[sc.id], meta
                    )
                w.add_message(
                    out_channel[topic], rec.log_time, rec.data, rec.publish_time, rec.sequence
                )

        for rec in StreamReader(fh, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                for inner in breakup_chunk(rec, validate_crc=True):
                    write(inner)
                w.flush()
            else:
                write(rec)
        w.finish()
    return moved


@pytest.fixture(scope="module")
def legacy_ref(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, int]]:
    """The reference campaign as the recorder wrote it before one status topic per node (every
    status message on ``/vbench/status``), with the number of them per run."""
    out = tmp_path_factory.mktemp("legacy") / "reference"
    out.mkdir()
    moved = {run: _legacy_status(REF / run, out / run) for run in RUNS}
    assert all(moved.values())
    shutil.copy(REF / "campaign.json", out / "campaign.json")
    return out, moved


def _vbench(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [vbench_exe(), *args], capture_output=True, text=True, timeout=600, stdin=subprocess.DEVNULL
    )


def test_legacy_status_bags_stay_readable(
    legacy_ref: tuple[Path, dict[str, int]], tmp_path: Path
) -> None:
    """Bags with every node's status on the one legacy topic: rosbags reads them, ``vbench bag
    recover`` finds them intact and repairs a crashed one (the legacy topic kept, listed in
    its new ``metadata.yaml``), ``vbench compare`` says exactly what it says of the same runs
    with one status topic per node, the analysis reads the same streams, and replay finds the
    status topic by its legacy name."""
    from rosbags.highlevel import AnyReader

    from vbench_bag.reader import load
    from vbench_bag.window import load_window

    old_ref, moved = legacy_ref
    for run in RUNS:
        with AnyReader([old_ref / run]) as rd:
            conns = [c for c in rd.connections if c.topic == contract.LEGACY_STATUS]
            names = {
                st.name
                for c, _, raw in rd.messages(connections=conns)
                for st in rd.deserialize(raw, c.msgtype).status
            }
        assert names == set(STATUS_NODE.values())
        r = _vbench("bag", "recover", str(old_ref / run), "--json")
        assert r.returncode == 0, r.stderr[-2000:]
        v = json.loads(r.stdout)
        assert v["intact"] and v["messages"][contract.LEGACY_STATUS] == moved[run]
    crashed = tmp_path / "crashed"  # the recorder killed: no metadata.yaml, the file cut
    crashed.mkdir()
    raw = mcap_file(old_ref / "air_spring").read_bytes()
    (crashed / "crashed_0.mcap").write_bytes(raw[: len(raw) * 3 // 5])
    r = _vbench("bag", "recover", str(crashed), "--json")
    assert r.returncode == 0, r.stderr[-2000:]
    v = json.loads(r.stdout)
    assert v["truncated"] and 0 < v["messages"][contract.LEGACY_STATUS] < moved["air_spring"]
    info = yaml.safe_load((crashed / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    listed = {
        t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]
    }
    assert listed[contract.LEGACY_STATUS] == v["messages"][contract.LEGACY_STATUS]
    new, old = _vbench("compare", str(REF), "--json"), _vbench("compare", str(old_ref), "--json")
    assert new.returncode == old.returncode == 0, old.stderr[-2000:]

    def result(r: subprocess.CompletedProcess[str]) -> dict:
        out = json.loads(r.stdout)
        for run in out["runs"]:
            run.pop("bag")  # where the bag is: the only difference allowed
        return out

    assert result(old) == result(new)
    a, b = load(old_ref / "air_spring"), load(REF / "air_spring")
    for t in (contract.ACTUATOR_SETPOINT, contract.ACCELEROMETER, contract.DISPLACEMENT):
        assert np.array_equal(a.stamps[t.name], b.stamps[t.name])
    win = load_window(old_ref / "air_spring", [contract.LEGACY_STATUS])
    assert [c.name for c in win.channels] == [contract.LEGACY_STATUS]
    assert win.channels[0].qos.reliability == "reliable" and len(win.data) == moved["air_spring"]


def _two_publishers(path: Path, channel_per_publisher: bool, topic_per_publisher: bool) -> None:
    """Two publishers, A and B, each in order on both timelines, A's second message delayed:
    sent at 20 ms, received at 45 ms, after B's (sent 30 ms, received 31 ms). Raw times only
    (the payload is not a message: ``rerun mcap check`` without ``--full`` never decodes)."""
    from mcap.writer import Writer

    sent_recv = {"a": [(10, 11), (20, 45)], "b": [(30, 31), (40, 50)]}  # ms
    with open(path, "xb") as out:
        w = Writer(out)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("std_msgs/msg/Empty", "ros2msg", b"")
        chans: dict[str, int] = {}
        for who in sent_recv:
            key = who if channel_per_publisher or topic_per_publisher else ""
            if key not in chans:
                topic = f"/status/{who}" if topic_per_publisher else "/status"
                chans[key] = w.register_channel(topic, "cdr", sid, {})
        rows = sorted((r, s, who) for who, v in sent_recv.items() for s, r in v)
        for recv, sent, who in rows:  # in receive order, as a recorder writes them
            ch = chans[who if channel_per_publisher or topic_per_publisher else ""]
            w.add_message(ch, recv * 1_000_000, b"\x00\x01\x00\x00", sent * 1_000_000, 0)
        w.finish()


def test_rerun_checks_a_topic_not_a_channel(tmp_path: Path) -> None:
    """Why each node has a status topic of its own (the contract's ``status_topics``) rather
    than one channel per publisher on a shared topic: Rerun 0.41 checks all the messages of a
    topic name together, whatever their channels, so when two nodes' messages arrive in
    another order than they were sent the shared topic's send times step back; one channel
    per publisher changes nothing (and rosbag2 writes one channel per topic name); only
    separate topic names pass. If a Rerun release checks channels instead, this test fails."""
    verdicts = {}
    for name, per_channel, per_topic in [
        ("one", False, False),
        ("channels", True, False),
        ("topics", False, True),
    ]:
        path = tmp_path / f"{name}.mcap"
        _two_publishers(path, per_channel, per_topic)
        verdicts[name] = {ln.split()[0] for ln in _rerun_check(path, full=False)}
    assert verdicts == {"one": {"PROBLEM"}, "channels": {"PROBLEM"}, "topics": {"ok"}}


@pytest.mark.ros
def test_fresh_bag_times_are_the_middlewares(fresh_bag: Path) -> None:
    """Log time = receive time and publish time = send time: the gap is the DDS latency, and
    the header keeps the sample clock (here accelerated, so it runs ahead of real time)."""
    from vbench_bag.reader import load

    b = load(fresh_bag)
    assert b.run["outcome"] == "completed"
    with open(mcap_file(fresh_bag), "rb") as fh:
        msgs = make_reader(fh).iter_messages(log_time_order=False)
        lat = np.array([m.log_time - m.publish_time for _, _, m in msgs])
    assert lat.min() >= 0 and np.median(lat) > 0
