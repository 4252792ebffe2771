"""The console's exposure (issue 25 §2), over real HTTP to a real console process: served on
another address than localhost, every request needs the printed token; the presses need the
controlling session; a page's input is checked on the server."""

from __future__ import annotations

import json
import os
import socket
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import Processes, next_domain, vbench_exe

pytestmark = pytest.mark.ros  # the console is a ROS node on its domain


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start(procs: Processes, tmp: Path, *extra: str) -> tuple[Any, list[str]]:
    port = _port()
    p = procs.start(
        [
            vbench_exe(),
            "console",
            "--port",
            str(port),
            "--out",
            str(tmp / "bags"),
            "--domain-id",
            str(next_domain()),
            *extra,
        ],
        dict(os.environ, PYTHONUNBUFFERED="1"),
    )
    lines: list[str] = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = p.stdout.readline()
        assert line, p.stderr.read()
        lines.append(line.strip())
        if "http://" in line:
            return port, lines
    raise AssertionError(lines)


def _call(url: str, body: Any = None, headers: dict[str, str] | None = None) -> tuple[int, Any]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        url, data=data, headers={"Content-Type": "application/json", **(headers or {})}
    )
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, json.loads(r.read() or b"null") if "json" in r.headers.get(
                "content-type", ""
            ) else r.read()
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def test_another_address_needs_the_printed_token(procs: Processes, tmp_path: Path) -> None:
    port, lines = _start(procs, tmp_path, "--listen", "0.0.0.0")
    assert any("the network can reach it" in x for x in lines), lines
    token = lines[-1].split("?token=")[1]
    base = f"http://127.0.0.1:{port}"
    assert _call(f"{base}/") == (401, {"error": "this console needs its access token"})
    assert _call(f"{base}/api/session", {})[0] == 401
    assert _call(f"{base}/?token=wrong")[0] == 401
    status, page = _call(f"{base}/?token={token}")
    assert status == 200 and b"E-STOP" in page
    status, s = _call(f"{base}/api/session?token={token}", {})
    assert status == 200 and s["who"].startswith("console/")


def test_presses_need_the_controlling_session_and_checked_input(
    procs: Processes, tmp_path: Path
) -> None:
    port, lines = _start(procs, tmp_path)
    assert "?token=" not in lines[-1]  # localhost: no token
    base = f"http://127.0.0.1:{port}/api"
    first = _call(f"{base}/session", {})[1]["session"]
    second = _call(f"{base}/session", {})[1]["session"]
    run = {"kind": "run", "speed_kmh": 15, "duration_s": 5, "realtime": False}
    status, out = _call(f"{base}/start", run, {"X-Session": second})
    assert status == 403 and out["error"].startswith("view-only: console/"), out
    status, out = _call(f"{base}/start", run, {"X-Session": first})
    assert status == 400 and out["error"] == "run the pre-flight check of this choice first"
    status, out = _call(f"{base}/check", {**run, "speed_kmh": "x"}, {"X-Session": first})
    assert (status, out["error"]) == (400, "speed kmh: not a number: 'x'")
    status, out = _call(f"{base}/check", {**run, "cmd": "rm"}, {"X-Session": first})
    assert (status, out["error"]) == (400, "unknown field(s): cmd")
    status, out = _call(f"{base}/stop", {}, {"X-Session": "forged"})
    assert status == 403 and "unknown console session" in out["error"]
    status, out = _call(f"{base}/reset", {"acknowledged": ""}, {"X-Session": first})
    assert (status, out["error"]) == (400, "nothing to reset: no trip or e-stop is latched")
    assert not list((tmp_path / "bags").glob("run-*"))  # nothing started


def test_another_site_is_refused(procs: Processes, tmp_path: Path) -> None:
    port, _ = _start(procs, tmp_path)
    base = f"http://127.0.0.1:{port}"
    status, out = _call(f"{base}/", headers={"Host": f"evil.example:{port}"})  # DNS rebinding
    assert (status, out["error"]) == (403, "this console answers its own pages only")
    status, out = _call(f"{base}/api/session", {}, {"Origin": "http://evil.example"})
    assert status == 403
    assert _call(f"{base}/api/session", {}, {"Origin": f"http://localhost:{port}"})[0] == 200


def test_estop_from_any_page_latches_and_a_restarted_console_stays_latched(
    procs: Processes, tmp_path: Path
) -> None:
    port, _ = _start(procs, tmp_path)
    base = f"http://127.0.0.1:{port}/api"
    sid = _call(f"{base}/session", {})[1]["session"]
    assert _call(f"{base}/estop", {}, {"X-Session": "never-joined"}) == (200, {"ok": True})
    view = _call(f"{base}/view", headers={"X-Session": sid})[1]
    assert view["state"] == "e-stopped"
    assert view["reason"] == "e-stop pressed by console/unknown-page"
    procs.end_all()  # the console ends (SIGTERM); its folder keeps the latch
    port, _ = _start(procs, tmp_path)
    base = f"http://127.0.0.1:{port}/api"
    sid = _call(f"{base}/session", {})[1]["session"]
    view = _call(f"{base}/view", headers={"X-Session": sid})[1]
    assert view["state"] == "e-stopped" and view["reason"].startswith("e-stop pressed by")
    assert any(e["text"].startswith("restarted latched:") for e in view["events"])
    run = {"kind": "run", "speed_kmh": 15, "duration_s": 5, "realtime": False}
    assert _call(f"{base}/check", run, {"X-Session": sid})[0] == 200
    status, out = _call(f"{base}/start", run, {"X-Session": sid})
    assert status == 400 and out["error"].startswith("reset first: e-stop pressed by")
    ok = _call(f"{base}/reset", {"acknowledged": view["reason"]}, {"X-Session": sid})
    assert ok == (200, {"ok": True}) and not (tmp_path / "bags" / "latched.json").exists()


CAMPAIGN = """\
name: two_runs
suspensions: [hp_original, hp_optimised]
road_class: D
speed_kmh: 15
duration_s: 20
highpass_hz: 0.1
method: spectral
seed: 3
repeats: 1
pause_s: 0
"""


def _wait_view(base: str, sid: str, cond: Any, timeout: float = 180.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = _call(f"{base}/view", headers={"X-Session": sid})[1]
        if cond(v):
            return v
        time.sleep(0.2)
    raise AssertionError(v)


@pytest.mark.slow
def test_stop_or_estop_ends_a_campaign_and_its_first_bag_holds_the_presses(
    procs: Processes, tmp_path: Path
) -> None:
    from rosbags.highlevel import AnyReader

    camps = tmp_path / "campaigns"
    camps.mkdir()
    (camps / "two_runs.yaml").write_text(CAMPAIGN)
    port, _ = _start(procs, tmp_path, "--campaigns", str(camps))
    base = f"http://127.0.0.1:{port}/api"
    sid = _call(f"{base}/session", {})[1]["session"]
    camp = {"kind": "campaign", "campaign": "two_runs.yaml", "realtime": False}
    for press in ("stop", "estop"):
        assert _call(f"{base}/check", camp, {"X-Session": sid})[1]["ok"]
        assert _call(f"{base}/start", camp, {"X-Session": sid}) == (200, {"ok": True})
        _wait_view(base, sid, lambda v: v["state"] == "running")
        assert _call(f"{base}/{press}", {}, {"X-Session": sid}) == (200, {"ok": True})
        v = _wait_view(base, sid, lambda v: v["job"]["exit_code"] is not None)
        outcomes = [q["outcome"] for q in v["progress"]["queue"]]
        assert outcomes == ["stopped" if press == "stop" else "tripped", "not run"], outcomes
        assert v["job"]["outcome"] == "interrupted"  # the campaign's own exit: 130
        bags = sorted(tmp_path.glob("bags/campaign-*/two_runs/hp_original"))
        with AnyReader([bags[-1]]) as rd:
            conns = [c for c in rd.connections if c.topic == "/vbench/events"]
            texts = [rd.deserialize(raw, c.msgtype).msg for c, _, raw in rd.messages(conns)]
        # first what was carried from before (the last campaign's end), then this one's start
        starts = [i for i, x in enumerate(texts) if x.startswith("start campaign: two_runs")]
        assert len(starts) == 1 and texts[starts[0] + 1].startswith("run 1/2:"), texts
        carried = texts[: starts[0]]
        assert carried == ([] if press == "stop" else ["campaign ended: interrupted (exit 130)"])
        assert ("stop pressed" if press == "stop" else "E-STOP pressed") in texts, texts
        assert not list(tmp_path.glob("bags/campaign-*/two_runs/hp_optimised"))
        if press == "estop":
            assert any(x.startswith("trip (estop") for x in texts), texts
