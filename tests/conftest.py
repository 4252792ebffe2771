"""Shared fixtures: isolated ROS environments and processes that are always ended."""

from __future__ import annotations

import contextlib
import io
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
PACKAGES = {
    "vbench_core": REPO / "bench_nodes" / "vbench_core",
    "vbench_bag": REPO / "bench_nodes" / "vbench_bag",
    "vbench_physics": REPO / "sim_nodes" / "vbench_physics",
    "vbench_ros": REPO / "bench_nodes" / "vbench_ros",
    "analysis": REPO / "analysis",
    "bench_nodes": REPO / "bench_nodes" / "bench_nodes",
    "sim_nodes": REPO / "sim_nodes" / "sim_nodes",
    "vbench_cli": REPO / "bench_nodes" / "vbench_cli",
}
"""Every Python package of the product, by floor (docs/architecture.md), and its folder."""
SHIPPED_CONFIG = PACKAGES["vbench_physics"] / "config"


def source_files() -> list[Path]:
    """Every module of the product (not the tests)."""
    return sorted(p for d in PACKAGES.values() for p in d.rglob("*.py"))


def vbench_exe() -> str:
    """Path of the installed ``vbench`` console script."""
    exe = BIN / "vbench"
    return str(exe) if exe.exists() else shutil.which("vbench") or "vbench"


def vbench_inprocess(*args: str) -> subprocess.CompletedProcess[str]:
    """``vbench ARGS`` through ``main()`` in this process (no 2 s of imports per call): exit
    code, stdout and stderr as a subprocess would give them. For paths that start no ROS."""
    from vbench_cli.main import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(list(args))
        except SystemExit as exc:  # argparse: --help (0) and usage errors (2)
            rc = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    return subprocess.CompletedProcess(["vbench", *args], rc, out.getvalue(), err.getvalue())


_DOMAIN_SLOT = [random.Random(os.getpid() + time.time_ns()).randrange(1 << 30)]


def next_domain() -> int:
    """The next ROS domain for a test: VBENCH_TEST_DOMAINS=lo-hi (default 1-100) keeps parallel
    checkouts apart; within it, each pytest-xdist worker takes the domains congruent to its
    index (so two tests running at once never share one), in turn from a random start."""
    lo, hi = (int(x) for x in os.environ.get("VBENCH_TEST_DOMAINS", "1-100").partition("-")[::2])
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    index = int(os.environ.get("PYTEST_XDIST_WORKER", "gw0").removeprefix("gw"))
    slots = max(1, (hi - lo + 1) // workers)
    _DOMAIN_SLOT[0] += 1
    return lo + (_DOMAIN_SLOT[0] % slots) * workers + index % workers


@pytest.fixture
def ros_env() -> dict[str, str]:
    """Environment for ROS processes: a domain of this test's own, discovery on localhost."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(next_domain())
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONUNBUFFERED"] = "1"
    return env


class Processes:
    """Starts processes in their own session and ends every one of them at teardown."""

    def __init__(self) -> None:
        self.procs: list[subprocess.Popen[str]] = []

    def start(self, args: list[str], env: dict[str, str], **kw: object) -> subprocess.Popen[str]:
        """Start ``args``; stdout/stderr are captured as text."""
        p = subprocess.Popen(
            args,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            cwd=REPO,
            **kw,  # type: ignore[arg-type]
        )
        self.procs.append(p)
        return p

    def end_all(self) -> None:
        """SIGTERM every process group still alive, then SIGKILL what remains."""
        for p in self.procs:
            if p.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, signal.SIGTERM)
        deadline = time.monotonic() + 5.0
        for p in self.procs:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=5)


@pytest.fixture
def procs() -> Iterator[Processes]:
    """Processes started by a test; all of them are ended when it finishes, pass or fail."""
    p = Processes()
    try:
        yield p
    finally:
        p.end_all()


def pytest_sessionstart(session: pytest.Session) -> None:
    """Compile the simulator's kernel into numba's cache once, before any test starts a bench
    node in another process (which would otherwise compile it while a run waits for it). The
    pytest-xdist workers take a lock, so one compiles and the others load its cache."""
    import fcntl
    import tempfile

    from vbench_physics.model import warm_up

    with open(Path(tempfile.gettempdir()) / "vbench-test-warm-up.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        warm_up()
