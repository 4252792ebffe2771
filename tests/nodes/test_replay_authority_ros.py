"""`vbench replay` and command authority: recorded setpoints go to the replay namespace unless
--to-actuator, which is refused while a bench publishes feedback on the domain."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from tests.conftest import REPO, Processes, vbench_exe
from tests.nodes.test_hardware_ros import stand_in
from vbench_core import contract

pytestmark = pytest.mark.ros
REFERENCE = REPO / "bags/reference/hp_original"
JS = "sensor_msgs/msg/JointState"


def test_replay_without_a_flag_puts_nothing_on_the_actuator_setpoint_topic(
    procs: Processes, ros_env: dict[str, str], tmp_path
) -> None:
    out = tmp_path / "p.npz"
    probe = procs.start(
        [
            sys.executable,
            str(REPO / "tests/replay_probe.py"),
            f"--topic={contract.REPLAY_SETPOINT}:{JS}:12000",
            f"--topic={contract.ACTUATOR_SETPOINT.name}:{JS}:1",
            "--idle-timeout",
            "3",
            "--out",
            str(out),
        ],
        ros_env,
    )
    r = subprocess.run(
        [
            vbench_exe(),
            "replay",
            str(REFERENCE),
            "--topics",
            contract.ACTUATOR_SETPOINT.name,
            "--wait-subscribers",
            "1",
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        cwd=REPO,
        stdin=subprocess.DEVNULL,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads([ln for ln in r.stdout.splitlines() if ln.startswith("{")][-1])
    n = s["published"][contract.REPLAY_SETPOINT]
    assert n == 12_000 and contract.ACTUATOR_SETPOINT.name not in s["published"]
    probe.wait(timeout=60)
    got = np.load(out)
    assert got["t0_recv_ns"].size == n  # every setpoint, under the replay namespace ...
    assert got["t1_recv_ns"].size == 0  # ... and none on the actuator's topic


def test_to_actuator_is_refused_while_a_bench_publishes_feedback(
    procs: Processes, ros_env: dict[str, str]
) -> None:
    stand_in(procs, ros_env, ready=True)
    r = subprocess.run(
        [vbench_exe(), "replay", str(REFERENCE), "--to-actuator", "--duration-s", "1"],
        env=ros_env,
        capture_output=True,
        text=True,
        cwd=REPO,
        stdin=subprocess.DEVNULL,
        timeout=120,
    )
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "refusing --to-actuator" in lines[0] and "/vbench_sim_bench" in lines[0]
    assert "Traceback" not in r.stderr
