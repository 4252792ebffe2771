"""The operator's event log through a real run over DDS: a console stand-in (another process,
``tests/events_actor.py``) logs one event before the run starts and one during it; both land in
the bag, read by rosbags and by ``vbench_bag.events`` (and ``rerun mcap check`` finds the
topic in order), and ``vbench compare --json`` lists them with their times from the run's first
sample."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import BIN, REPO, Processes, vbench_exe, vbench_inprocess
from vbench_bag.events import read_events
from vbench_core import contract
from vbench_core.events import Event

pytestmark = pytest.mark.ros


@pytest.mark.slow  # 35 s on the shared 2-core machine
def test_a_run_records_the_events_logged_before_and_during_it(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    from rosbags.highlevel import AnyReader

    out = tmp_path / "logged.json"
    actor = procs.start(
        [sys.executable, str(REPO / "tests/events_actor.py"), "--after", "1000", "--out", str(out)],
        ros_env,
    )
    assert actor.stdout is not None and actor.stdout.readline().strip() == "ready"
    r = subprocess.run(
        [
            vbench_exe(),
            "run",
            "--suspension",
            "hp_original",
            *("--road", "D", "--speed-kmh", "15", "--highpass-hz", "0.1"),
            *("--duration-s", "4", "--seed", "1"),
            *("--out", str(tmp_path), "--name", "ev", "--json"),
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    procs.end_all()  # the actor's publisher goes once the recorder has closed the bag
    logged = json.loads(out.read_text())
    assert len(logged) == 2, logged  # the second once the road ran: it did
    want = [Event(e["stamp_ns"], e["level"], e["name"], e["msg"]) for e in logged]
    bag = tmp_path / "ev"

    with AnyReader([bag]) as rd:  # an independent reader
        conns = [c for c in rd.connections if c.topic == contract.EVENTS.name]
        assert [c.msgtype for c in conns] == ["rcl_interfaces/msg/Log"]
        got = []
        for c, _, raw in rd.messages(connections=conns):
            m = rd.deserialize(raw, c.msgtype)
            got.append(Event(m.stamp.sec * 10**9 + m.stamp.nanosec, m.level, m.name, m.msg))
        sp = [c for c in rd.connections if c.topic == contract.ACTUATOR_SETPOINT.name]
        t0_ns = min(
            (lambda s: s.sec * 10**9 + s.nanosec)(rd.deserialize(raw, c.msgtype).header.stamp)
            for c, _, raw in rd.messages(connections=sp)
        )
    assert got == want  # in publish order: the one before the run came through the history
    assert read_events(bag) == sorted(want, key=lambda e: e.stamp_ns)
    assert want[0].stamp_ns < t0_ns < want[1].stamp_ns  # before the run's samples, then in it
    check = subprocess.run(
        [str(BIN / "rerun"), "mcap", "check", "--full", str(bag / "ev_0.mcap")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert check.returncode == 0, check.stderr[-2000:]
    rows = [ln.split() for ln in check.stdout.splitlines() if contract.EVENTS.name in ln]
    assert [row[0] for row in rows] == ["ok"], check.stdout  # its stamps in order

    c = vbench_inprocess("compare", str(bag), "--settle-s", "0", "--json")
    assert c.returncode == 0, c.stderr
    (run,) = json.loads(c.stdout)["runs"]
    assert [(e["level"], e["who"], e["text"]) for e in run["events"]] == [
        ("info", e.who, e.text) if e.level == 20 else ("warn", e.who, e.text) for e in want
    ]
    for row, e in zip(run["events"], want, strict=True):
        assert row["stamp_s"] == pytest.approx((e.stamp_ns - t0_ns) * 1e-9, abs=1e-9)
