"""The bag writer's crash safety: every contract topic's channel and rosbag2's own record from
the start, so that a writer killed mid-run leaves them in the file; the open chunk closed by a
timer when no message comes; the MCAP and ``metadata.yaml`` fsynced at close, the folder after
the rename. Files are read back with ``mcap``'s own readers and :func:`mcapscan.scan`."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

from vbench_bag import cdr
from vbench_bag import writer as bagmod
from vbench_bag.layout import mcap_name
from vbench_bag.scan import scan
from vbench_bag.writer import BagWriter
from vbench_core import contract

T0 = 1_800_000_000 * 10**9


class FakeClock:
    """A monotonic clock (s) that moves only when told (from 0, so that steps add exactly)."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s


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


def test_timer_flush_closes_the_chunk_when_no_message_comes(tmp_path: Path) -> None:
    """One message, then nothing: the open chunk stays in the writer until its message has
    waited FLUSH_S, then ``flush_if_due`` (the recorder's timer) writes it; no empty chunk."""
    clock = FakeClock()
    w = BagWriter(tmp_path / "b", [contract.ACCELEROMETER], clock=clock)
    path = mcap_name(w.folder)
    opened = path.stat().st_size
    w.write(contract.ACCELEROMETER.name, _accel(0), T0 + 5, T0)
    clock.now_s = bagmod.FLUSH_S / 2
    assert not w.flush_if_due()
    assert path.stat().st_size == opened and not scan(path).chunks  # in the open chunk only
    clock.now_s = bagmod.FLUSH_S
    assert w.flush_if_due()
    assert path.stat().st_size > opened
    found = scan(path)
    assert len(found.chunks) == 1 and found.chunks[0].ok and sum(found.kept().values()) == 1
    size = path.stat().st_size
    clock.now_s += 10 * bagmod.FLUSH_S
    assert not w.flush_if_due() and path.stat().st_size == size  # nothing open: no chunk
    w.close({"outcome": "completed"})
    assert not w.flush_if_due()  # a timer that fires after the close does nothing


def test_a_write_closes_the_chunk_once_its_oldest_message_waited_flush_s(tmp_path: Path) -> None:
    """Messages 0.3 FLUSH_S apart: the first four stay open; the fifth, 1.2 FLUSH_S after the
    first, closes the chunk with all five."""
    clock = FakeClock()
    w = BagWriter(tmp_path / "b", [contract.ACCELEROMETER], clock=clock)
    chunks = []
    for k in range(5):
        w.write(contract.ACCELEROMETER.name, _accel(k), T0 + k, T0 + k)
        chunks.append([sum(c.counts.values()) for c in scan(mcap_name(w.folder)).chunks])
        clock.now_s += 0.3 * bagmod.FLUSH_S
    assert chunks == [[], [], [], [], [5]]
    w.close({"outcome": "completed"})


def test_close_fsyncs_the_mcap_then_metadata_yaml_then_the_folders(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The MCAP is on disk before ``metadata.yaml`` names it; ``metadata.yaml`` before its
    rename; the rename (the folder) and the bag folder's own entry (its parent) after."""
    synced: list[str] = []
    real = os.fsync

    def fsync(fd: int) -> None:
        synced.append(os.readlink(f"/proc/self/fd/{fd}"))
        real(fd)

    w = BagWriter(tmp_path / "b", contract.TOPICS)
    w.write(contract.ACCELEROMETER.name, _accel(0), T0 + 5, T0)
    monkeypatch.setattr(os, "fsync", fsync)
    w.close({"outcome": "completed"})
    folder = os.path.realpath(w.folder)
    assert synced == [
        f"{folder}/{mcap_name(w.folder).name}",
        f"{folder}/metadata.yaml.part",
        folder,
        os.path.realpath(tmp_path),
    ]
    assert not (w.folder / "metadata.yaml.part").exists()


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
    from vbench_bag import cdr
    from vbench_core import contract
    from vbench_bag.writer import BagWriter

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
    p = subprocess.Popen(
        [sys.executable, "-c", KILLED_WRITER, str(folder), "10", str(T0)],
        stdout=subprocess.PIPE,
        text=True,
    )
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
