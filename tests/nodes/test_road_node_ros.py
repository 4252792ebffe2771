"""The road node over real DDS, checked by a subscriber in another process (tests/ros_probe.py)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import BIN, REPO, Processes
from vbench_core.playback import Player, played
from vbench_core.road import generate, make_spec

pytestmark = pytest.mark.ros

NODE = str(BIN / "vbench-road-node")
PARAMS = str(REPO / "ros_ws/params/road_node.yaml")
PROBE = [sys.executable, str(REPO / "tests/ros_probe.py")]


def run_node(
    procs: Processes,
    env: dict[str, str],
    tmp: Path,
    expect: int,
    probe_args: list[str],
    **params: object,
) -> tuple[int, str, dict[str, np.ndarray]]:
    out = tmp / "probe.npz"
    probe = procs.start(
        [
            *PROBE,
            "--topic",
            "/vbench/actuator/setpoint:joint",
            "--expect",
            str(expect),
            "--out",
            str(out),
            "--idle-timeout",
            "3",
            *probe_args,
        ],
        env,
    )
    args = [NODE, "--ros-args", "--params-file", PARAMS]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    node = procs.start(args, env)
    _, err = node.communicate(timeout=300)
    probe.communicate(timeout=60)
    assert probe.returncode == 0
    raw = dict(np.load(out))
    data = {
        "received": raw["t0_received"],
        "stamps": raw["t0_stamps"],
        "pos": raw["t0_pos"][:, 0],
        "vel": raw["t0_vel"][:, 0],
    }
    return node.returncode, err, data


def test_realtime_run_within_the_history_depth_every_sample_exact(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    """8 s at 1 kHz in real time, ramps of 1 s: exactly 10 000 samples, uniform stamps, and the
    received profile equals the generator's output for that seed. 10 000 is the streams'
    history depth (contract.STREAM_QOS), on both sides: a reliable writer then never drops a
    sample however the machine stalls, so the count is deterministic. Longer real-time runs
    under load are a benchmark (tests/bench/bench_realtime.py)."""
    from vbench_core import contract

    spec = make_spec(road_class="D", speed_kmh=10, duration_s=8, highpass_hz=0.1)
    prof = generate(spec, 1000, 7)
    w_nom, wd_nom, _ = played(prof, 1.0, 1.0)
    assert w_nom.size == contract.STREAM_QOS.depth == 10_000
    rc, err, d = run_node(
        procs,
        ros_env,
        tmp_path,
        w_nom.size,
        [],
        duration_s=8.0,
        seed=7,
        ramp_in_s=1.0,
        ramp_out_s=1.0,
    )
    assert rc == 0, err
    assert int(d["received"]) == w_nom.size
    assert np.all(np.diff(d["stamps"]) == 1_000_000)
    run = slice(1000, 9000)
    assert np.array_equal(d["pos"][run], prof.w_m)  # bit-exact through CDR
    assert np.array_equal(d["vel"][run], prof.w_dot_mps)
    assert np.array_equal(d["pos"], w_nom)
    assert np.array_equal(d["vel"], wd_nom)


def _stop_index(received: np.ndarray, nominal: np.ndarray) -> int:
    diff = np.nonzero(received != nominal[: received.size])[0]
    assert diff.size, "the run was never stopped"
    return int(diff[0])


@pytest.mark.parametrize(
    ("probe_flag", "expected_rc", "emergency"),
    [("--estop-after", 4, True), ("--stop-after", 3, False)],
)
def test_stop_and_estop_taper_from_where_they_are(
    procs: Processes,
    ros_env: dict[str, str],
    tmp_path: Path,
    probe_flag: str,
    expected_rc: int,
    emergency: bool,
) -> None:
    """An e-stop (topic) or a stop request (service) mid-run tapers out smoothly from the
    current sample, exactly as the offline Player does, and ends at rest at 0."""
    spec = make_spec(road_class="D", speed_kmh=10, duration_s=8, highpass_hz=0.1)
    prof = generate(spec, 1000, 3)
    w_nom, _, _ = played(prof, 1.0, 1.0)
    rc, err, d = run_node(
        procs,
        ros_env,
        tmp_path,
        w_nom.size,
        [probe_flag, "3000"],
        duration_s=8.0,
        seed=3,
        ramp_in_s=1.0,
        ramp_out_s=1.0,
        stop_ramp_s=2.0,
        estop_ramp_s=0.5,
    )
    assert rc == expected_rc, err
    pos, vel = d["pos"], d["vel"]
    k_stop = _stop_index(pos, w_nom)
    # never before the request; how soon after is a wall-clock figure (reported, not asserted)
    assert k_stop >= 3000
    print(f"stop reaction: {k_stop - 3000} samples after the request was sent")
    # Replay the same stop offline: the taper must match sample for sample.
    player = Player(prof, 1.0, 1.0, 2.0, 0.5)
    ref = []
    while (s := player.next()) is not None:
        ref.append((s.w_m, s.w_dot_mps))
        if s.k == k_stop - 1:
            player.request_stop("test", emergency=emergency)
    ref_arr = np.array(ref)
    assert pos.size == ref_arr.shape[0] == k_stop + (500 if emergency else 2000)
    np.testing.assert_allclose(pos, ref_arr[:, 0], atol=1e-15)
    np.testing.assert_allclose(vel, ref_arr[:, 1], atol=1e-15)
    assert pos[-1] == 0.0
    assert np.max(np.abs(np.diff(pos))) < 1.0 / 1000  # never a step: below 1 m/s per sample
    assert np.all(np.diff(d["stamps"]) == 1_000_000)


def test_node_refuses_bad_parameters_and_infeasible_roads(
    procs: Processes, ros_env: dict[str, str]
) -> None:
    """Bad parameters and a road that fails pre-flight: one line, exit 2, nothing published."""
    for params, needle in (
        (["road_class:=Z"], "unknown ISO 8608 road class"),
        (["speed_kmh:=40.0", "highpass_hz:=0.0"], "pre-flight refused"),
        (["envelope_file:=/nonexistent.yaml"], "not found"),
    ):
        args = [NODE, "--ros-args", "--params-file", PARAMS]
        for p in params:
            args += ["-p", p]
        p = procs.start(args, ros_env)
        out, err = p.communicate(timeout=60)
        assert p.returncode == 2, err
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and needle in lines[0], err
        assert "Traceback" not in err + out


def test_the_first_sample_waits_for_the_bench_streams_readers(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    """With ``bench_stream_subscribers`` the road node waits until the simulated bench's
    streams have matched that many readers (the bench's status says so, writer side): one
    reader here (the probe, on all three), so asking for 2 times out (exit 2, nothing sent),
    asking for 1 plays the run, and every feedback sample reaches the probe from the first."""
    procs.start(
        [
            str(BIN / "vbench-sim-bench"),
            "--ros-args",
            "--params-file",
            str(REPO / "ros_ws/params/sim_bench.yaml"),
        ],
        ros_env,
    )
    feedback = [
        "--topic",
        "/vbench/actuator/feedback:joint",
        "--topic",
        "/vbench/sensors/accel:imu",
        "--topic",
        "/vbench/sensors/displacement:joint",
    ]
    common = {
        "duration_s": 2.0,
        "ramp_in_s": 0.5,
        "ramp_out_s": 0.5,
        "wait_bench": True,
        "min_subscribers": 2,
    }
    # nothing is sent, so the probe gives up 12 s after its start (not its default 60 s)
    rc, err, data = run_node(
        procs,
        ros_env,
        tmp_path,
        3000,
        [*feedback, "--start-timeout", "12"],
        subscriber_timeout_s=6.0,
        bench_stream_subscribers=2,
        **common,
    )
    assert rc == 2 and "no subscriber" in err and int(data["received"]) == 0, err[-1000:]
    rc, err, data = run_node(
        procs, ros_env, tmp_path, 3000, feedback, bench_stream_subscribers=1, **common
    )
    assert rc == 0, err[-2000:]
    fb = np.load(tmp_path / "probe.npz")["t1_stamps"]
    assert int(data["received"]) == fb.size == 3000  # 0.5 + 2 + 0.5 s at 1 kHz
    assert np.all(np.diff(fb) == 1_000_000) and fb[0] == data["stamps"][0]
