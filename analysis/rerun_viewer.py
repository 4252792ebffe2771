"""The native Rerun viewer as a process (``vbench view``, ``vbench run --rerun``): found beside
this interpreter or on PATH, started detached with its output in a log file, or reused when one
already listens on the port; a viewer that cannot start is one :class:`ViewerError` line.
No ROS.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vbench_core.errors import VbenchError

VIEWER_PORT = 9876  # the Rerun SDK's default: a viewer already listening there is reused
VIEWER_BIND = "127.0.0.1"
"""The viewer's listening address: `rerun --bind` defaults to 0.0.0.0, where anyone on the
network could watch, or log into, a live run; vbench binds to localhost unless asked."""
VIEWER_START_S = 20.0
VIEWER_GRACE_S = 1.0


class ViewerError(VbenchError):
    """The Rerun viewer cannot be started, or the recording cannot be written."""


def viewer_executable() -> str:
    """The ``rerun`` viewer next to this interpreter, else on PATH.

    Raises:
        ViewerError: no display (Linux: neither DISPLAY nor WAYLAND_DISPLAY set), or no viewer.
    """
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise ViewerError("no display for the Rerun viewer (DISPLAY unset); use --rrd FILE")
    exe = Path(sys.executable).parent / "rerun"
    if exe.exists():
        return str(exe)
    found = shutil.which("rerun")
    if found is None:
        raise ViewerError("no Rerun viewer ('rerun') found; install rerun-sdk or use --rrd FILE")
    return found


def _port_open(port: int, host: str = "127.0.0.1") -> bool:
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.settimeout(0.2)
        return s.connect_ex((host, port)) == 0


def viewer_argv(exe: str, port: int, bind: str = VIEWER_BIND, headless: bool = False) -> list[str]:
    """The viewer's command line: listening on ``bind``:``port``; ``headless`` hosts only its
    gRPC server (no window: for tests and machines without a display)."""
    return [
        exe,
        "--port",
        str(port),
        "--bind",
        bind,
        *(["--serve-grpc"] if headless else ["--expect-data-soon"]),
    ]


def _last_error(log: Path) -> str:
    text = re.sub(r"\x1b\[[0-9;]*m", "", log.read_text(errors="replace"))
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error" in ln.lower()]
    return (errors or lines or ["no output"])[-1]


def spawn_viewer(
    exe: str, port: int = VIEWER_PORT, bind: str = VIEWER_BIND, headless: bool = False
) -> subprocess.Popen | None:
    """Start the Rerun viewer, detached, listening on ``bind`` (default localhost only), unless
    one already listens on ``port`` (then reuse it, and return None; else the process).

    Unlike ``rr.spawn``, its output goes to a log file (``vbench-rerun-viewer-<port>.log`` in
    the temp folder), and a viewer that dies at start (no usable display or GPU) is reported.

    Raises:
        ViewerError: the viewer exited, or did not listen within ``VIEWER_START_S``.
    """
    probe = "127.0.0.1" if bind in ("0.0.0.0", "::") else bind
    if _port_open(port, probe):
        return None
    log = Path(tempfile.gettempdir()) / f"vbench-rerun-viewer-{port}.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen(
            viewer_argv(exe, port, bind, headless),
            stdin=subprocess.DEVNULL,
            stdout=fh,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            env=dict(os.environ, RERUN_APP_ONLY="true"),
        )
    start = time.monotonic()
    listening: float | None = None
    while True:
        if proc.poll() is not None:
            raise ViewerError(f"the Rerun viewer exited at start: {_last_error(log)} (log {log})")
        now = time.monotonic()
        if listening is None and _port_open(port, probe):
            listening = now
        # its server listens first; the window opens just after, or the viewer exits at once
        if listening is not None and now - listening >= VIEWER_GRACE_S:
            return proc
        if now - start > VIEWER_START_S:
            proc.kill()
            raise ViewerError(f"the Rerun viewer did not start within {VIEWER_START_S:g} s")
        time.sleep(0.05)
