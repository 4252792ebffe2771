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
