"""The bag writer's crash safety: every contract topic's channel and rosbag2's own record from
the start, so that a writer killed mid-run leaves them in the file. Files are read back with
``mcap``'s own readers and :func:`mcapscan.scan`."""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import yaml

from bench_nodes import bag as bagmod
from bench_nodes import cdr, contract
from bench_nodes.bag import BagWriter, mcap_name
from bench_nodes.mcapscan import scan

T0 = 1_800_000_000 * 10**9


def _accel(k: int) -> bytes:
    stamp = T0 + k * 1_000_000
    return cdr.ImuCodec("sprung_mass").encode(*divmod(stamp, 10**9), [0.1 * k] * cdr.IMU_DOUBLES)


def _messages(path: Path) -> list[int]:
    """Log times of the messages in a killed writer's file (no footer), read by ``mcap``'s
    NonSeekingReader up to where the file ends."""
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader

    out: list[int] = []
    with open(path, "rb") as fh, contextlib.suppress(McapError, EOFError):
        for _, _, m in NonSeekingReader(fh).iter_messages(log_time_order=False):
            out.append(m.log_time)
    return out


def test_rosbag2_record_at_open_and_at_close(tmp_path: Path) -> None:
    """As rosbag2 Jazzy's SequentialWriter: one ``rosbag2`` record at open (every topic, no
    message yet) and one at close, whose mapping is ``metadata.yaml``'s."""
    from mcap.reader import make_reader

    w = BagWriter(tmp_path / "b", contract.TOPICS, {"suspension": "test"})
    w.write(contract.ACCELEROMETER.name, _accel(0), T0 + 5, T0)
    w.close({"outcome": "completed"})
    with open(mcap_name(w.folder), "rb") as fh:
        recs = [(m.name, dict(m.metadata)) for m in make_reader(fh).iter_metadata()]
    assert [n for n, _ in recs] == ["vbench.run.start", "rosbag2", "vbench.run", "rosbag2"]
    first, last = (yaml.safe_load(m["serialized_metadata"]) for n, m in recs if n == "rosbag2")
    assert first["message_count"] == 0 and first["custom_data"]["outcome"] == "running"
    listed = [t["topic_metadata"]["name"] for t in first["topics_with_message_count"]]
    assert listed == [t.name for t in contract.TOPICS]
    meta = yaml.safe_load((w.folder / "metadata.yaml").read_text())
    assert last == meta["rosbag2_bagfile_information"] and last["message_count"] == 1


KILLED_WRITER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from bench_nodes import cdr, contract
    from bench_nodes.bag import BagWriter

    w = BagWriter(Path(sys.argv[1]), contract.TOPICS, {"suspension": "test"})
    imu = cdr.ImuCodec("sprung_mass")
    for k in range(int(sys.argv[2])):
        t = int(sys.argv[3]) + k * 1_000_000
        data = imu.encode(*divmod(t, 10**9), [0.0] * cdr.IMU_DOUBLES)
        w.write(contract.ACCELEROMETER.name, data, t, t)
    w.flush()  # what the recorder's timer does once the chunk is due
    print("flushed", flush=True)
    time.sleep(60)
    """
)


def test_a_killed_writer_leaves_every_channel_and_rosbag2s_record(tmp_path: Path) -> None:
    """SIGKILL a writer process after its first chunk: the file has a channel for every
    contract topic, /vbench/estop (never published) too, each with its contract QoS as
    ``metadata.yaml`` would list it, and the open-time ``rosbag2`` record."""
    folder = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, "-c", KILLED_WRITER, str(folder), "10", str(T0)],
                         stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert p.stdout is not None and p.stdout.readline().strip() == "flushed"
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=30)
    assert p.returncode == -signal.SIGKILL and not (folder / "metadata.yaml").exists()
    found = scan(mcap_name(folder))
    assert found.truncated and sum(found.kept().values()) == 10
    channels = {c.topic: c for c in found.channels.values()}
    assert set(channels) == {t.name for t in contract.TOPICS}
    assert contract.ESTOP.name in channels
    recs = {m.name: dict(m.metadata) for m in found.metadata}
    assert set(recs) == {"vbench.run.start", "rosbag2"}
    info = yaml.safe_load(recs["rosbag2"]["serialized_metadata"])
    for t in info["topics_with_message_count"]:  # the record and the channels say the same
        md = t["topic_metadata"]
        offered = yaml.safe_load(channels[md["name"]].metadata["offered_qos_profiles"])
        qos = next(c for c in contract.TOPICS if c.name == md["name"]).qos
        assert offered == md["offered_qos_profiles"] == bagmod.qos_profiles(qos)
    assert _messages(mcap_name(folder)) == [T0 + k * 1_000_000 for k in range(10)]
