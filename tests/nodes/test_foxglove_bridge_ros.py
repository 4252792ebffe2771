"""`vbench run --foxglove`: a plain WebSocket client speaking the client side of the Foxglove
WebSocket protocol subscribes to every channel while a run plays, and reads what it is sent
with an independent reader (rosbags' CDR deserialiser, its types built from the advertised
schema text): the schemas are the bag's, the bytes are the recorded ones, the log time is the
sample-clock stamp; and a bridge whose port is taken says so in one line, exit 2."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader

from tests.conftest import BIN, Processes, vbench_exe
from vbench_bag import cdr
from vbench_core import contract

pytestmark = pytest.mark.ros

SUBPROTOCOL = "foxglove.sdk.v1"
"""What foxglove-sdk 0.30's server speaks (the ws-protocol's ``foxglove.websocket.v1``, under
the SDK's name: it answers any other with HTTP 400)."""
MESSAGE_DATA = 0x01  # server binary opcode: uint32 subscription id, uint64 log time, payload
KEEP = 200  # messages kept per channel (the counts are of all)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


async def _watch(port: int, until: float) -> dict[str, Any]:
    """Connect (retrying until the server is up), subscribe to every channel advertised, and
    collect message data until the server closes the connection or ``until`` (monotonic s)."""
    import websockets

    while True:
        try:
            ws = await websockets.connect(
                f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], max_size=None
            )
            break
        except OSError:
            if time.monotonic() > until:
                raise
            await asyncio.sleep(0.1)
    out: dict[str, Any] = {"info": None, "channels": {}, "messages": {}, "counts": {}}
    async with ws:
        while time.monotonic() < until:
            try:
                frame = await asyncio.wait_for(ws.recv(), timeout=until - time.monotonic())
            except (websockets.ConnectionClosed, TimeoutError):
                break
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "serverInfo":
                    out["info"] = msg
                elif msg["op"] == "advertise":
                    new = [c for c in msg["channels"] if c["id"] not in out["channels"]]
                    out["channels"].update({c["id"]: c for c in new})
                    subs = [{"id": c["id"], "channelId": c["id"]} for c in new]
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                continue
            assert frame[0] == MESSAGE_DATA, frame[:1]
            sub, log_time = struct.unpack_from("<IQ", frame, 1)
            out["counts"][sub] = out["counts"].get(sub, 0) + 1
            kept = out["messages"].setdefault(sub, [])
            if len(kept) < KEEP:
                kept.append((log_time, bytes(frame[13:])))
    return out


def _bag(path: Path) -> tuple[dict[str, tuple[str, str, str]], dict[str, dict[int, bytes]]]:
    """The bag's (schema name, encoding, text) per topic, and its stream messages by stamp."""
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        schemas = {
            c.topic: (
                summary.schemas[c.schema_id].name,
                summary.schemas[c.schema_id].encoding,
                summary.schemas[c.schema_id].data.decode(),
            )
            for c in summary.channels.values()
        }
        streams = {t.name for t in contract.STREAMS}
        by_stamp: dict[str, dict[int, bytes]] = {t: {} for t in streams}
        for _, channel, message in reader.iter_messages(topics=sorted(streams)):
            by_stamp[channel.topic][cdr.stamp_ns(message.data)] = message.data
    return schemas, by_stamp


def _check_content(decoded: dict[str, list[tuple[int, Any]]]) -> None:
    """The decoded messages say what the contract says they carry."""
    for topic in (contract.ACTUATOR_SETPOINT.name, contract.ACTUATOR_FEEDBACK.name):
        for _, m in decoded[topic]:
            assert list(m.name) == ["actuator"] and m.header.frame_id == contract.FRAME_ACTUATOR
    for _, m in decoded[contract.DISPLACEMENT.name]:
        assert list(m.name) == ["suspension", "tyre"]
    for _, m in decoded[contract.ACCELEROMETER.name]:
        assert (
            m.header.frame_id == contract.FRAME_SPRUNG_MASS and m.orientation_covariance[0] == -1.0
        )
    for t in contract.status_topics():
        assert all(len(m.status) == 1 for _, m in decoded[t.name]), t.name
    assert {m.status[0].name for _, m in decoded[contract.STATUS_ROAD.name]} == {contract.ROAD_NODE}


def test_foxglove_client_reads_every_topic_with_the_bags_schemas(
    ros_env: dict[str, str], tmp_path: Path, procs: Processes
) -> None:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    port = _free_port()
    run = procs.start(
        [
            vbench_exe(),
            "run",
            "--suspension",
            "hp_original",
            *("--road", "D", "--speed-kmh", "15", "--highpass-hz", "0.1"),
            *("--duration-s", "6", "--realtime"),  # 10 s of sample time, ramps included
            *("--out", str(tmp_path), "--name", "fox"),
            *("--foxglove", f"127.0.0.1:{port}", "--json"),
        ],
        ros_env,
    )
    seen = asyncio.run(_watch(port, time.monotonic() + 120))
    out, err = run.communicate(timeout=120)
    assert run.returncode == 0, err[-2000:]
    summary = json.loads(out)
    assert summary["clean"], summary.get("problems")
    schemas, recorded = _bag(tmp_path / "fox" / "fox_0.mcap")

    assert seen["info"]["name"] == "vbench"
    channels = {c["topic"]: c for c in seen["channels"].values()}
    assert set(channels) == {t.name for t in contract.TOPICS}
    for topic, c in channels.items():  # the schemas exactly as the bag carries them
        assert c["encoding"] == "cdr"
        assert (c["schemaName"], c["schemaEncoding"], c["schema"]) == schemas[topic], topic

    store = get_typestore(Stores.EMPTY)
    for c in channels.values():
        store.register(get_types_from_msg(c["schema"], c["schemaName"]))
    got = {c["topic"]: seen["messages"].get(i, []) for i, c in seen["channels"].items()}
    # every topic that carried messages in the run reached the client (the e-stop did not
    # fire, and no console logged events: no message on either), no more than the bridge
    # forwarded (the server drops the oldest of a
    # slow client's backlog, and what is queued when it stops)
    forwarded = summary["foxglove_forwarded"]
    counts = {seen["channels"][i]["topic"]: n for i, n in seen["counts"].items()}
    for t in contract.TOPICS:
        if t in (contract.ESTOP, contract.EVENTS):
            assert not got[t.name] and forwarded[t.name] == 0
            continue
        assert got[t.name], (t.name, counts, forwarded)
        assert 0 < counts[t.name] <= forwarded[t.name], t.name
    decoded = {
        topic: [
            (lt, store.deserialize_cdr(data, channels[topic]["schemaName"])) for lt, data in msgs
        ]
        for topic, msgs in got.items()
        if msgs
    }
    _check_content(decoded)
    # a stream message's bytes are the recorded ones at its stamp, and its log time that stamp
    for t in contract.STREAMS:
        for log_time, data in got[t.name]:
            assert recorded[t.name][cdr.stamp_ns(data)] == data, t.name
            assert log_time == cdr.stamp_ns(data), t.name
    # the safety supervisor's checked stamps are on the sample clock of the setpoints
    stamps = recorded[contract.ACTUATOR_SETPOINT.name]
    for _, m in decoded[contract.SAFETY_CHECKED.name]:
        assert m.sec * 1_000_000_000 + m.nanosec in stamps


def test_a_bridge_whose_port_is_taken_says_so_in_one_line(ros_env: dict[str, str]) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = subprocess.run(
            [str(BIN / "vbench-foxglove-bridge"), "--ros-args", "-p", f"port:={port}"],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert r.returncode == 2, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith(f"vbench_foxglove_bridge: cannot serve Foxglove on 127.0.0.1:{port}")
    assert "Traceback" not in r.stderr
