"""A run that really loses data: the simulated bench killed mid-run. `vbench run` exits 5 and
its verdict (JSON and the bag) names the loss."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, Processes, vbench_exe
from vbench_core import contract

pytestmark = pytest.mark.ros


def _child(parent: int, name: str, timeout: float = 120.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        r = subprocess.run(["pgrep", "-P", str(parent), "-f", name], capture_output=True, text=True)
        if r.stdout.strip():
            return int(r.stdout.split()[0])
        time.sleep(0.1)
    raise AssertionError(f"no {name} child of {parent}")


def test_bench_killed_mid_run_is_incomplete_exit_5(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    run = procs.start(
        [
            vbench_exe(),
            "run",
            "--suspension",
            "hp_original",
            "--road",
            "D",
            "--speed-kmh",
            "15",
            "--highpass-hz",
            "0.1",
            "--duration-s",
            "40",
            "--seed",
            "1",
            "--out",
            str(tmp_path),
            "--name",
            "lost",
            "--json",
        ],
        ros_env,
    )
    bench = _child(run.pid, "vbench-sim-bench")
    probe = procs.start(
        [
            sys.executable,
            str(REPO / "tests/ros_probe.py"),
            "--topic",
            f"{contract.ACTUATOR_FEEDBACK.name}:joint",
            "--expect",
            "1000000",
            "--out",
            str(tmp_path / "probe.npz"),
            "--kill-pid",
            str(bench),
            "--kill-at",
            "5000",
            "--idle-timeout",
            "3",
        ],
        ros_env,
    )
    out, err = run.communicate(timeout=300)
    probe.communicate(timeout=60)
    assert int(np.load(tmp_path / "probe.npz")["recorded_at_kill"]) >= 5000  # it was killed
    assert run.returncode == 5, err[-2000:]
    s = json.loads(out)
    assert s["outcome"] == "incomplete" and not s["clean"]
    sp = s["topics"][contract.ACTUATOR_SETPOINT.name]["received"]
    fb = s["topics"][contract.ACTUATOR_FEEDBACK.name]["received"]
    # the bench answered part; the road tapered out early. The recorder may hold fewer than the
    # probe's 5000 (a CI run: 4718): what the bench had sent the probe but not yet delivered to
    # the recorder died with it, and the verdict below counts it
    assert 0 < fb < sp < 44_000
    reason = s["outcome_reason"]
    assert f"the bench node ended mid-run (exit code {-signal.SIGKILL})" in reason
    assert f"{sp - fb} of {sp} recorded setpoints have no bench sample" in reason
    for t in contract.BENCH_STREAMS:
        assert f"{t.name}: publisher's count unknown" in s["problems"]
    # the bag says so too (its own verdict, from the recorder)
    from vbench_bag.reader import load

    bag = load(tmp_path / "lost")
    assert bag.run["outcome"] == "incomplete"
    assert "publisher's count unknown" in bag.run["outcome_reason"]
    assert bag.integrity()["clean"] is False
    print(reason)
