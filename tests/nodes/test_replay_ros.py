"""`vbench replay` over real DDS: recorded timing, no loss when accelerated, byte-identical
re-recording, the e-stop and the event log left out unless named, and one-line errors for bad
input."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import BIN, REPO, Processes, vbench_exe
from vbench_bag import cdr
from vbench_bag.window import NAMED_ONLY
from vbench_bag.writer import BagWriter
from vbench_core import contract, sampletime

pytestmark = pytest.mark.ros

FS_HZ = 1000
SECONDS = 10
T0_NS = 1_700_000_000_000_000_000
STREAMS = contract.STREAMS  # the four sample streams, setpoint first
PROBE = str(REPO / "tests" / "replay_probe.py")


def _rows(rng: np.random.Generator) -> list[tuple[str, bytes, int, int]]:
    """(topic, CDR bytes, log time ns, stamp ns) of a 1 kHz bench recording in real time: the
    log (receive) times jitter by a few hundred microseconds after each sample's stamp."""
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Bool

    def received(msg: object) -> bytes:
        # as a recorder stores them: DDS delivers a payload padded to a multiple of 4 bytes
        data = serialize_message(msg)
        return data + bytes(-len(data) % 4)

    setpoint = cdr.JointStateCodec("actuator", ["actuator"], 1, 1, 0)
    feedback = cdr.JointStateCodec("actuator", ["actuator"], 1, 1, 1)
    disp = cdr.JointStateCodec("bench", ["suspension", "tyre"], 2, 0, 2)
    imu = cdr.ImuCodec("sprung_mass")
    rows = [(contract.ESTOP.name, received(Bool(data=False)), T0_NS + 10_000, T0_NS)]
    for i, text in enumerate(("start", "stop")):  # the operator's presses, as the console logs
        ev = cdr.encode_log(T0_NS + i * 5 * 10**9, 20, "console/test", text)
        rows.append((contract.EVENTS.name, ev, T0_NS + i * 5 * 10**9 + 20_000, T0_NS))
    for k in range(FS_HZ * SECONDS):
        stamp = sampletime.stamp_ns(T0_NS, k, FS_HZ)
        sec, nsec = divmod(stamp, 1_000_000_000)
        w = 0.01 * math.sin(2 * math.pi * 1.5 * k / FS_HZ)
        lat = rng.integers(50_000, 600_000, size=4)  # receive latency (ns)
        rows += [
            (
                contract.ACTUATOR_SETPOINT.name,
                setpoint.encode(sec, nsec, (w,), (0.0,)),
                stamp + int(lat[0]) // 4,
                stamp,
            ),
            (
                contract.ACTUATOR_FEEDBACK.name,
                feedback.encode(sec, nsec, (w,), (0.0,), (1e3,)),
                stamp + 200_000 + int(lat[1]),
                stamp,
            ),
            (
                contract.ACCELEROMETER.name,
                imu.encode(sec, nsec, [0.0] * 34 + [0.0, 0.0, w]),
                stamp + 200_000 + int(lat[2]),
                stamp,
            ),
            (
                contract.DISPLACEMENT.name,
                disp.encode(sec, nsec, (0.1 + w, 0.05), (), (0.0, 0.0)),
                stamp + 200_000 + int(lat[3]),
                stamp,
            ),
        ]
        if k % contract.SAFETY_ACK_EVERY == 0:
            msg = received(Time(sec=sec, nanosec=nsec))
            rows.append((contract.SAFETY_CHECKED.name, msg, stamp + 850_000, stamp))
        if k % 100 == 50:  # each node's status on its own topic, as recorded
            for i, (node, topic) in enumerate(contract.STATUS_BY_NODE.items()):
                st = DiagnosticStatus(
                    name=node, message="run", values=[KeyValue(key="sample", value=str(k))]
                )
                msg = received(DiagnosticArray(status=[st]))
                rows.append((topic.name, msg, stamp + 900_000 + i * 1_000, stamp))
    rows.sort(key=lambda r: r[2])
    return rows


@pytest.fixture(scope="session")
def source_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 10 s, 1 kHz recording of every contract topic (plus one latched e-stop message and two
    events),
    written by the recorder's BagWriter: a rosbag2-style MCAP bag."""
    bag = tmp_path_factory.mktemp("replay") / "src"
    w = BagWriter(bag, contract.TOPICS, {"source": "test_replay_ros"})
    for topic, data, log_ns, stamp in _rows(np.random.default_rng(7)):
        w.write(topic, data, log_ns, stamp)
    w.close({"outcome": "completed"})
    return bag


def _messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Per topic, (log time ns, bytes) in log-time order, read with the mcap reader."""
    from mcap.reader import make_reader

    out: dict[str, list[tuple[int, bytes]]] = {}
    with open(next(bag.glob("*.mcap")), "rb") as fh:
        reader = make_reader(fh)
        for ch in reader.get_summary().channels.values():
            out[ch.topic] = []
        for _, ch, msg in reader.iter_messages(log_time_order=True):
            out[ch.topic].append((msg.log_time, msg.data))
    return out


def _replay(procs: Processes, env: dict[str, str], *args: str) -> subprocess.Popen[str]:
    # on the live topic names (no bench on the test's domain):
    # tests/nodes/test_replay_authority_ros.py covers the default replay namespace for setpoints
    return procs.start(
        [vbench_exe(), "replay", "--to-actuator", *args], env, stdin=subprocess.DEVNULL
    )


def _probe(procs: Processes, env: dict[str, str], out: Path, topics: dict[str, int]):
    by_name = {t.name: t.msg_type for t in contract.TOPICS} | {"/clock": "rosgraph_msgs/msg/Clock"}
    specs = [f"--topic={t}:{by_name[t]}:{n}" for t, n in topics.items()]
    return procs.start([sys.executable, PROBE, *specs, "--out", str(out)], env)


def _finish(p: subprocess.Popen[str], timeout: float = 180) -> tuple[int, str, str]:
    out, err = p.communicate(timeout=timeout)
    return p.returncode, out, err


def _summary(stdout: str) -> dict:
    lines = [ln for ln in stdout.strip().splitlines() if ln.startswith("{")]
    assert len(lines) == 1, stdout
    return json.loads(lines[0])


@pytest.mark.parametrize("rate", [1.0, 2.5])
def test_pacer_deadlines_are_the_recorded_offsets_over_the_rate(
    source_bag: Path, rate: float
) -> None:
    """The schedule replay follows: each message of the window is due at its recorded log-time
    offset (read with the mcap reader) over the rate, in log-time order. How closely the
    machine keeps to it is a benchmark (tests/bench/bench_replay.py), not a test."""
    from vbench_bag.window import load_window
    from vbench_core.replay_pacing import Pacer

    names = [t.name for t in STREAMS]
    msgs = _messages(source_bag)
    w = load_window(source_bag, names)
    first = min(v[0][0] for v in msgs.values())  # the window starts at the bag's first message
    log = sorted((t - first, data) for n in names for t, data in msgs[n])
    assert w.offsets_ns == [t for t, _ in log]
    assert sorted(w.data) == sorted(d for _, d in log)
    p = Pacer(rate)
    p.start(123_456_789)
    due = np.array([p.deadline_ns(o) for o in w.offsets_ns])
    offsets = np.array(w.offsets_ns)
    np.testing.assert_array_equal(due - 123_456_789, np.round(offsets / rate).astype(np.int64))
    assert np.all(np.diff(due) >= 0)


def test_replay_at_rate_1_loses_and_reorders_nothing(
    source_bag: Path, ros_env: dict[str, str], procs: Processes, tmp_path: Path
) -> None:
    """Rate 1 into a subscriber process: every message of the 1 kHz streams arrives, in order,
    with its recorded stamp. (Interval errors and the span are printed, not asserted.)"""
    msgs = _messages(source_bag)
    names = [t.name for t in STREAMS]
    probe = _probe(procs, ros_env, tmp_path / "p.npz", {n: len(msgs[n]) for n in names})
    rp = _replay(
        procs,
        ros_env,
        str(source_bag),
        "--rate",
        "1",
        "--topics",
        *names,
        "--wait-subscribers",
        "1",
    )
    rc, out, err = _finish(rp)
    assert rc == 0, err[-2000:]
    assert _finish(probe)[0] == 0
    s = _summary(out)
    assert s["published"] == {n: len(msgs[n]) for n in names}
    got = np.load(tmp_path / "p.npz")
    for i, n in enumerate(names):
        stamps = np.array([sampletime.stamp_ns(T0_NS, k, FS_HZ) for k in range(len(msgs[n]))])
        assert got[f"t{i}_recv_ns"].size == stamps.size  # nothing lost
        np.testing.assert_array_equal(got[f"t{i}_stamp_ns"], stamps)  # nor reordered
    print(f"replay late p99 {s['late_p99_ms']} ms, max {s['late_max_ms']} ms (reported only)")


def test_replay_at_rate_5_loses_nothing(
    source_bag: Path, ros_env: dict[str, str], procs: Processes, tmp_path: Path
) -> None:
    """Five times faster, every replayed topic: each count equals the bag's. The e-stop and the
    event log are not replayed when --topics does not name them."""
    msgs = _messages(source_bag)
    counts = {n: len(v) for n, v in msgs.items() if n not in NAMED_ONLY}
    probe = _probe(procs, ros_env, tmp_path / "p.npz", counts)
    rp = _replay(procs, ros_env, str(source_bag), "--rate", "5", "--wait-subscribers", "1")
    rc, out, err = _finish(rp)
    assert rc == 0, err[-2000:]
    assert _finish(probe)[0] == 0
    s = _summary(out)
    assert s["published"] == counts and not set(NAMED_ONLY) & set(s["published"])
    got = np.load(tmp_path / "p.npz")
    received = {n: int(got[f"t{i}_recv_ns"].size) for i, n in enumerate(counts)}
    recorded_s = max(m[-1][0] for m in msgs.values()) - min(m[0][0] for m in msgs.values())
    print(
        f"\nrate 5: received {received}; played {s['duration_s']:.3f} s for "
        f"{recorded_s * 1e-9:.3f} s of bag (late max {s['late_max_ms']} ms)"
    )
    assert received == counts


def test_rerecording_a_replay_gives_the_same_messages(
    source_bag: Path, ros_env: dict[str, str], procs: Processes, tmp_path: Path
) -> None:
    """Replay into vbench-recorder: per topic, the new bag holds the same message bytes in the
    same order. Status: the recorder's own status messages come on top, on its own topic;
    e-stop and events: not replayed."""
    new = tmp_path / "again"
    rec = procs.start([str(BIN / "vbench-recorder"), "--ros-args", "-p", f"bag:={new}"], ros_env)
    rp = _replay(procs, ros_env, str(source_bag), "--rate", "1", "--wait-subscribers", "1")
    rc, out, err = _finish(rp)
    assert rc == 0, err[-2000:]
    rec.send_signal(signal.SIGINT)
    rc, _, rec_err = _finish(rec, timeout=60)
    assert rc == 0, rec_err[-2000:]
    src, got = _messages(source_bag), _messages(new)
    replayed = {n: len(m) for n, m in src.items() if n not in NAMED_ONLY}
    assert _summary(out)["published"] == replayed
    for topic, m in src.items():
        want = [d for _, d in m]
        have = [d for _, d in got[topic]]
        if topic in NAMED_ONLY:
            assert have == [] and len(want) == {contract.ESTOP.name: 1}.get(topic, 2), topic
        elif contract.is_status(topic):
            from diagnostic_msgs.msg import DiagnosticArray
            from rclpy.serialization import deserialize_message

            ours = [d for d in have if d in set(want)]
            assert ours == want
            extra = Counter(
                st.name
                for d in have
                if d not in set(want)
                for st in deserialize_message(d, DiagnosticArray).status
            )
            own = {contract.RECORDER_NODE} if topic == contract.STATUS_RECORDER.name else set()
            assert set(extra) == own, topic  # the recorder's, on its topic only
        else:
            assert len(have) == len(want) and have == want, topic


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["{tmp}/nope"], "not found"),
        (["{tmp}/junk.mcap"], "not an MCAP file"),
        (["{tmp}/cut.mcap"], "vbench bag recover"),
        (["{bag}", "--topics", "/vbench/nope"], "is not in"),
        (["{bag}", "--rate", "0"], "--rate must be > 0"),
        (["{bag}", "--rate", "-2"], "--rate must be > 0"),
        (["{bag}", "--start-s", "60"], "no message"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    source_bag: Path, ros_env: dict[str, str], tmp_path: Path, args: list[str], needle: str
) -> None:
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    raw = next(source_bag.glob("*.mcap")).read_bytes()
    (tmp_path / "cut.mcap").write_bytes(raw[: len(raw) // 2])  # a recorder killed mid-run
    argv = [a.format(tmp=tmp_path, bag=source_bag) for a in args]
    r = subprocess.run(
        [vbench_exe(), "replay", *argv],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and needle in lines[0], r.stderr
    assert r.stdout == ""


def test_node_without_a_bag_parameter_is_one_line_and_exit_2(ros_env: dict[str, str]) -> None:
    r = subprocess.run(
        [str(BIN / "vbench-replay")],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and "'bag'" in lines[0], r.stderr


def test_estop_and_events_are_replayed_only_when_named(
    source_bag: Path, ros_env: dict[str, str], procs: Processes, tmp_path: Path
) -> None:
    """--topics naming the e-stop and the event log replays them (latched QoS from the bag),
    with the others named; --clock publishes the bag time on /clock."""
    msgs = _messages(source_bag)
    status = contract.STATUS_BENCH.name
    want = {contract.ESTOP.name: 1, contract.EVENTS.name: 2, status: len(msgs[status])}
    probe = _probe(procs, ros_env, tmp_path / "p.npz", want | {"/clock": 0})
    rp = _replay(
        procs,
        ros_env,
        str(source_bag),
        "--rate",
        "10",
        "--topics",
        *want,
        "--wait-subscribers",
        "1",
        "--clock",
    )
    rc, out, err = _finish(rp)
    assert rc == 0, err[-2000:]
    assert _finish(probe)[0] == 0
    assert _summary(out)["published"] == want
    got = np.load(tmp_path / "p.npz")
    assert [int(got[f"t{i}_recv_ns"].size) for i in range(len(want))] == list(want.values())
    clock = got[f"t{len(want)}_stamp_ns"]  # best effort, 100 Hz for the ~1 s of the replay
    first = min(m[0][0] for n, m in msgs.items() if n in want)
    last = max(m[-1][0] for n, m in msgs.items() if n in want)
    print(f"\n/clock: {clock.size} messages, {(clock[-1] - clock[0]) * 1e-9:.3f} s of bag time")
    assert clock.size > 20 and np.all(np.diff(clock) >= 0)
    assert first <= clock[0] and clock[-1] <= last


def test_window_and_loop(source_bag: Path, ros_env: dict[str, str], procs: Processes) -> None:
    """--start-s/--duration-s select [first + 2 s, first + 3 s) of bag time; --loop repeats it
    until SIGINT, which still ends with the summary and exit 0."""
    msgs = _messages(source_bag)
    first = min(m[0][0] for m in msgs.values())
    lo, hi = first + 2_000_000_000, first + 3_000_000_000
    per_pass = {n: sum(lo <= t < hi for t, _ in m) for n, m in msgs.items()}
    per_pass = {n: k for n, k in per_pass.items() if k and n != contract.ESTOP.name}
    args = [str(source_bag), "--start-s", "2", "--duration-s", "1", "--rate", "10"]
    rc, out, err = _finish(_replay(procs, ros_env, *args))
    assert rc == 0, err[-2000:]
    assert _summary(out)["published"] == per_pass
    rp = _replay(procs, ros_env, *args, "--loop")
    deadline = time.monotonic() + 60
    while "(loop)" not in (line := rp.stderr.readline()) and time.monotonic() < deadline:
        assert line, "the replay ended before it started"
    time.sleep(1.0)  # 10 passes of 0.1 s
    rp.send_signal(signal.SIGINT)
    rc, out, err = _finish(rp)
    s = _summary(out)
    assert rc == 0 and s["stopped"] and s["passes"] >= 2, err[-2000:]
    for n, k in per_pass.items():
        assert s["passes"] * k <= s["published"][n] <= (s["passes"] + 1) * k


def test_offered_qos_is_adapted_like_rosbag2() -> None:
    """The QoS republished with, from rosbag2's offered_qos_profiles (names or rmw enums)."""
    from vbench_bag.window import qos_from_offered

    named = "- {history: keep_last, depth: 7, reliability: reliable, durability: transient_local}"
    assert qos_from_offered(named) == contract.QosSpec("reliable", "transient_local", 7)
    mixed = (
        "- {history: 1, depth: 5, reliability: 1, durability: 2}\n"
        "- {history: 1, depth: 9, reliability: 2, durability: 2}"
    )
    assert qos_from_offered(mixed) == contract.QosSpec("best_effort", "volatile", 9)
    assert qos_from_offered("") is None and qos_from_offered("[1, 2]") is None


def test_pacer_scales_by_rate_and_skips_paused_time() -> None:
    from vbench_core.replay_pacing import Pacer

    p = Pacer(rate=2.0)
    p.start(1_000)
    assert p.deadline_ns(4_000) == 3_000  # 4 us of bag time at rate 2: due 2 us later
    assert p.toggle(2_000) and p.played_ns(9_000) == 1_000  # frozen while paused
    assert not p.toggle(6_000) and p.deadline_ns(4_000) == 7_000
    p.rebase(4_000)  # next pass: offset 0 is due where offset 4 us was
    assert p.deadline_ns(0) == 7_000 and p.total_played_ns(7_000) == 2_000


def test_no_subscriber_within_the_timeout_exits_2(
    source_bag: Path, ros_env: dict[str, str]
) -> None:
    args = [
        str(source_bag),
        "--topics",
        contract.STATUS_BENCH.name,
        "--wait-subscribers",
        "1",
        "--wait-timeout-s",
        "1",
    ]
    r = subprocess.run(
        [vbench_exe(), "replay", *args],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    last = r.stderr.strip().splitlines()[-1]
    assert r.returncode == 2
    assert f"fewer than 1 subscriber(s) on {contract.STATUS_BENCH.name}" in last
    assert "Traceback" not in r.stderr and r.stdout == ""
