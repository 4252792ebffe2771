"""The simulated bench node over real DDS: lockstep equals `simulate`, sample for sample."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import BIN, REPO, Processes
from vbench_core import contract
from vbench_core.playback import played
from vbench_core.road import generate, make_spec
from vbench_physics.model import simulate
from vbench_physics.sensors import load_sensors
from vbench_physics.suspension import load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle

pytestmark = pytest.mark.ros

PROBE = [sys.executable, str(REPO / "tests/ros_probe.py")]


def _start_bench(procs: Processes, env: dict[str, str], *params: str):
    args = [
        str(BIN / "vbench-sim-bench"),
        "--ros-args",
        "--params-file",
        str(REPO / "ros_ws/params/sim_bench.yaml"),
    ]
    for p in params:
        args += ["-p", p]
    return procs.start(args, env)


def test_lockstep_run_equals_simulate(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    """Road node (real time, ungated) -> bench node (lockstep) -> probe: no lost sample, the
    same sensor readings as `simulate` on the same road and seed, stamps of the setpoints.
    10 000 samples, the streams' history depth: a reliable writer then never drops one however
    the probe stalls (a 200 s run lost 12 % of them under load here: that is a benchmark,
    tests/bench/bench_realtime.py, not a test)."""
    seed, kmh, dur = 4, 15.0, 6.0
    spec = make_spec(road_class="D", speed_kmh=kmh, duration_s=dur, highpass_hz=0.1)
    prof = generate(spec, 1000, seed)
    w, wd, _ = played(prof, 2.0, 2.0)
    n = w.size
    assert n == contract.STREAM_QOS.depth
    out = tmp_path / "probe.npz"
    probe = procs.start(
        [
            *PROBE,
            "--topic",
            f"{contract.ACTUATOR_SETPOINT.name}:joint",
            "--topic",
            f"{contract.ACTUATOR_FEEDBACK.name}:joint",
            "--topic",
            f"{contract.ACCELEROMETER.name}:imu",
            "--topic",
            f"{contract.DISPLACEMENT.name}:joint",
            "--expect",
            str(n),
            "--out",
            str(out),
            "--idle-timeout",
            "5",
        ],
        ros_env,
    )
    bench = _start_bench(procs, ros_env, "suspension:=hp_optimised", f"noise_seed:={seed}")
    road = procs.start(
        [
            str(BIN / "vbench-road-node"),
            "--ros-args",
            "--params-file",
            str(REPO / "ros_ws/params/road_node.yaml"),
            "-p",
            f"seed:={seed}",
            "-p",
            f"speed_kmh:={kmh}",
            "-p",
            f"duration_s:={dur}",
            "-p",
            "min_subscribers:=2",
            # and until the bench's streams have matched the probe (a CI run lost the first
            # feedback samples: the probe's feedback reader matched after the road began)
            "-p",
            "wait_bench:=true",
            "-p",
            "bench_stream_subscribers:=1",
        ],
        ros_env,
    )
    _, err = road.communicate(timeout=300)
    assert road.returncode == 0, err
    probe.communicate(timeout=120)
    assert probe.returncode == 0
    bench.terminate()
    bench.communicate(timeout=30)
    d = dict(np.load(out))
    for i in range(4):
        assert int(d[f"t{i}_received"]) == n, f"topic {i}: {d[f't{i}_received']} of {n}"
        assert np.all(np.diff(d[f"t{i}_stamps"]) == 1_000_000)
    # every output carries the stamp of the setpoint that produced it
    for i in (1, 2, 3):
        assert np.array_equal(d[f"t{i}_stamps"], d["t0_stamps"])
    assert np.array_equal(d["t0_pos"][:, 0], w)

    veh = load_vehicle()
    ref = simulate(
        veh, load_suspension("hp_optimised"), w, wd, 1000, load_actuator(), load_sensors(), seed
    )
    rd = ref.sensors
    assert rd is not None
    np.testing.assert_allclose(d["t1_pos"][:, 0], ref.x_a, rtol=0, atol=1e-9)
    np.testing.assert_allclose(d["t1_vel"][:, 0], ref.v_a, rtol=0, atol=1e-9)
    np.testing.assert_allclose(d["t1_eff"][:, 0], ref.f_act_n, rtol=1e-12, atol=1e-6)
    # the published readings are the ADC's: identical to simulate's
    np.testing.assert_allclose(d["t2_acc"], rd.accel_mps2, rtol=0, atol=1e-9)
    np.testing.assert_allclose(d["t3_pos"][:, 0], rd.wire_m, rtol=0, atol=1e-9)
    np.testing.assert_allclose(d["t3_pos"][:, 1], rd.rod_m, rtol=0, atol=1e-9)
    assert np.all(d["t3_eff"] == 0.0) and np.all(d["t2_cov0"] > 0)


def test_bench_node_refuses_bad_parameters(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("type: hydropneumatic\nbore_diameter_m: 0.063\n")
    for params, needle in (
        (["suspension:=nonexistent"], "unknown suspension"),
        ([f"suspension:={bad}"], "missing key"),
        (["mode:=turbo"], "is not one of"),
        (["vehicle_file:=/nope.yaml"], "not found"),
    ):
        p = _start_bench(procs, ros_env, *params)
        out, err = p.communicate(timeout=60)
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert p.returncode == 2 and len(lines) == 1 and needle in lines[0], err
        assert "Traceback" not in out + err
