"""One run per safety action class, over real DDS on the simulated path: a warning that does not
trip, the envelope guard (exit 4), a stop (Ctrl-C of `vbench run`: exit 3, bag kept), the road
node's answer timeout (exit 4), and /vbench/safety/reset of a latched trip."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.conftest import BIN, REPO, Processes, vbench_exe
from vbench_core import contract
from vbench_core.envelope import load_envelope
from vbench_core.playback import played
from vbench_core.road import generate, make_spec

pytestmark = pytest.mark.ros
PARAMS = REPO / "ros_ws" / "params"
PROBE = [sys.executable, str(REPO / "tests/ros_probe.py")]
SETPOINT = f"{contract.ACTUATOR_SETPOINT.name}:joint"


def _node(exe: str, params: str, **values: object) -> list[str]:
    args = [str(BIN / exe), "--ros-args", "--params-file", str(PARAMS / f"{params}.yaml")]
    for k, v in values.items():
        args += ["-p", f"{k}:={v}"]
    return args


def _supervisor_status(bag: Path) -> list[dict[str, str]]:
    from rosbags.highlevel import AnyReader

    out = []
    with AnyReader([bag]) as rd:
        conns = [c for c in rd.connections if c.topic == contract.STATUS_SUPERVISOR.name]
        for c, _, raw in rd.messages(connections=conns):
            for st in rd.deserialize(raw, c.msgtype).status:
                if st.name == "vbench_supervisor":
                    out.append({x.key: x.value for x in st.values})
    return out


def _within_envelope(pos: np.ndarray, vel: np.ndarray) -> None:
    env = load_envelope()
    assert np.all(np.abs(pos) <= env.stroke_m) and np.all(np.abs(vel) <= env.velocity_mps)
    steps = np.abs(np.diff(np.concatenate([[0.0], pos])))
    assert np.all(steps <= env.velocity_mps / 1000 + 1e-15)  # never a step beyond 1 m/s


def test_a_warning_is_recorded_and_does_not_trip(ros_env: dict[str, str], tmp_path: Path) -> None:
    limits = yaml.safe_load((REPO / "bench_nodes/vbench_core/config/safety.yaml").read_text())
    limits.update(travel_warn_m=0.010)  # the road exceeds it; the trip stays at 0.115 m
    lim = tmp_path / "warn.yaml"
    lim.write_text(yaml.safe_dump(limits))
    r = subprocess.run(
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
            "8",
            "--seed",
            "1",
            "--safety",
            str(lim),
            "--out",
            str(tmp_path),
            "--name",
            "warn",
            "--json",
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=600,
        cwd=REPO,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads(r.stdout)
    assert s["outcome"] == "completed" and s["clean"]
    status = _supervisor_status(tmp_path / "warn")
    assert all(st["tripped"] == "" for st in status)
    warned = [st["warnings"] for st in status if st["warnings"]]
    assert warned and "suspension travel (m)" in warned[-1]
    assert "beyond the warn limit 0.01" in warned[-1]


def test_envelope_guard_trips_exit_4_and_never_sends_a_step(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    """A stop ramp of one sample asks for a step to 0 from wherever the road is (|w| > 1.5 mm
    from sample 2955 to 7287 of this road): the guard limits it to 1 mm per sample, trips, and
    the node exits 4; no sent setpoint leaves the envelope."""
    spec = make_spec(road_class="D", speed_kmh=10, duration_s=12, highpass_hz=0.1)
    w_nom, _, _ = played(generate(spec, 1000, 10), 1.0, 1.0)
    assert np.all(np.abs(w_nom[2955:7287]) > 1.5e-3)
    out = tmp_path / "probe.npz"
    probe = procs.start(
        [
            *PROBE,
            "--topic",
            SETPOINT,
            "--expect",
            str(w_nom.size),
            "--out",
            str(out),
            "--idle-timeout",
            "3",
            "--stop-after",
            "3000",
        ],
        ros_env,
    )
    node = procs.start(
        _node(
            "vbench-road-node",
            "road_node",
            duration_s=12.0,
            seed=10,
            speed_kmh=10.0,
            ramp_in_s=1.0,
            ramp_out_s=1.0,
            stop_ramp_s=0.001,
        ),
        ros_env,
    )
    stdout, err = node.communicate(timeout=300)
    probe.communicate(timeout=60)
    assert node.returncode == 4, err[-2000:]
    assert "trip: envelope guard at sample" in err
    d = np.load(out)
    pos, vel = d["t0_pos"][:, 0], d["t0_vel"][:, 0]
    k = int(np.nonzero(pos != w_nom[: pos.size])[0][0])
    assert 3000 <= k < 7287
    _within_envelope(pos, vel)
    assert pos[-1] == 0.0  # tapered to rest, not left where the guard stopped it
    assert json.loads(stdout.strip().splitlines()[-1])["sent"] == pos.size  # all of it seen


def test_ctrl_c_of_vbench_run_stops_exit_3_and_keeps_the_bag(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    probe = procs.start(
        [
            *PROBE,
            "--topic",
            SETPOINT,
            "--expect",
            "3000",
            "--out",
            str(tmp_path / "probe.npz"),
            "--idle-timeout",
            "30",
        ],
        ros_env,
    )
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
            "60",
            "--seed",
            "1",
            "--out",
            str(tmp_path),
            "--name",
            "stop",
            "--json",
        ],
        ros_env,
    )
    probe.communicate(timeout=300)  # the run is under way: 3000 setpoints seen
    run.send_signal(signal.SIGINT)  # Ctrl-C
    out, err = run.communicate(timeout=300)
    assert run.returncode == 3, err[-2000:]
    s = json.loads(out)
    assert s["outcome"] == "stopped" and s["clean"], s["outcome_reason"]
    n = s["topics"][contract.ACTUATOR_SETPOINT.name]["received"]
    assert 3000 <= n < 64_000
    from vbench_bag.reader import load

    bag = load(tmp_path / "stop")
    assert bag.run["outcome"] == "stopped"
    pos = bag.fields[contract.ACTUATOR_SETPOINT.name]["position"][:, 0]
    assert pos.size == n and pos[-1] == 0.0  # tapered out over the stop ramp
    assert np.max(np.abs(np.diff(pos))) < 1e-3


def test_road_node_trips_when_the_bench_stops_answering(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    """Accelerated lockstep (flow window 8) with the bench frozen (SIGSTOP) after 3000 answers:
    the road node waits 5 s for an answer, trips, tapers out on its own clock, exits 4."""
    bench = procs.start(_node("vbench-sim-bench", "sim_bench"), ros_env)
    probe = procs.start(
        [
            *PROBE,
            "--topic",
            f"{contract.ACTUATOR_FEEDBACK.name}:joint",
            "--topic",
            SETPOINT,
            "--expect",
            "100000",
            "--out",
            str(tmp_path / "probe.npz"),
            "--idle-timeout",
            "8",
            "--signal-pid",
            str(bench.pid),
            "--signal-after",
            "3000",
            "--signal",
            "STOP",
        ],
        ros_env,
    )
    node = procs.start(
        _node(
            "vbench-road-node",
            "road_node",
            duration_s=30.0,
            seed=2,
            speed_kmh=10.0,
            flow_window=8,
            min_subscribers=2,
        ),
        ros_env,
    )
    try:
        _, err = node.communicate(timeout=300)
        probe.communicate(timeout=60)
    finally:
        bench.send_signal(signal.SIGCONT)
    assert node.returncode == 4, err[-2000:]
    assert "trip: no answer on the /vbench/actuator/feedback for 5 s at sample" in err
    d = np.load(tmp_path / "probe.npz")
    pos, vel = d["t1_pos"][:, 0], d["t1_vel"][:, 0]
    m = re.search(r"for 5 s at sample (\d+) \(last answer: sample (\d+)\)", err)
    assert m, err[-2000:]
    k_trip, last = int(m.group(1)), int(m.group(2))
    # the probe saw the bench answer 3000 samples, so at least as many were sent; the road node
    # stopped at exactly the flow window (8) past its last answer (the probe's own count of
    # answers lags the road node's by a varying amount: a frozen process's sends are pending)
    assert int(d["t0_received"]) >= 3000 and k_trip >= 3000
    assert k_trip == last + 1 + 8, (k_trip, last)
    # then the 0.5 s e-stop taper on its own clock, and nothing more
    assert k_trip <= pos.size <= k_trip + 500 + 1, (k_trip, pos.size)
    _within_envelope(pos, vel)
    assert pos[-1] == 0.0


FAKE_RECORDER = """
import rclpy, time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from vbench_core import contract
from vbench_ros import rostypes
rclpy.init()
n = rclpy.create_node("fake_recorder")
p = n.create_publisher(DiagnosticArray, contract.STATUS_RECORDER.name,
                       rostypes.qos_profile(contract.STATUS_QOS))
sp = contract.ACTUATOR_SETPOINT.name
st = DiagnosticStatus(name=contract.RECORDER_NODE, values=[
    KeyValue(key="publishers:" + sp, value="1"), KeyValue(key="received:" + sp, value="3000")])
print("ready", flush=True)
while True:
    p.publish(DiagnosticArray(status=[st]))
    time.sleep(0.1)
"""


def test_road_node_waits_for_a_recorder_that_falls_behind(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    """The recorder lead: in accelerated lockstep the road node runs at most ``recorder_lead``
    samples ahead of what the recorder says it has received. A stand-in recorder stuck at 3000
    setpoints (lead 300): the bench answers everything, yet the road node stops sending at
    sample 3300, trips after 5 s, tapers out and exits 4."""
    fake = procs.start([sys.executable, "-c", FAKE_RECORDER], ros_env)
    assert fake.stdout is not None and fake.stdout.readline().strip() == "ready"
    procs.start(_node("vbench-sim-bench", "sim_bench"), ros_env)
    probe = procs.start(
        [
            *PROBE,
            "--topic",
            SETPOINT,
            "--expect",
            "100000",
            "--out",
            str(tmp_path / "probe.npz"),
            "--idle-timeout",
            "8",
        ],
        ros_env,
    )
    node = procs.start(
        _node(
            "vbench-road-node",
            "road_node",
            duration_s=30.0,
            seed=2,
            speed_kmh=10.0,
            flow_window=8,
            min_subscribers=2,
            recorder_lead=300,
            wait_recorder=True,
        ),
        ros_env,
    )
    _, err = node.communicate(timeout=300)
    probe.communicate(timeout=60)
    assert node.returncode == 4, err[-2000:]
    assert (
        "trip: the recorder was 300 samples behind for 5 s at sample 3300 (recorder lead 300)"
    ) in err, err[-2000:]
    d = np.load(tmp_path / "probe.npz")
    pos, vel = d["t0_pos"][:, 0], d["t0_vel"][:, 0]
    assert 3300 <= pos.size <= 3300 + 500 + 1 and pos[-1] == 0.0  # then the e-stop taper
    _within_envelope(pos, vel)


def test_reset_service_clears_a_latched_trip(procs: Processes, ros_env: dict[str, str]) -> None:
    """A setpoint the supervisor cannot read trips it (a blind supervisor is not a safe one):
    the e-stop is latched true; /vbench/safety/reset clears it and says what it cleared."""
    procs.start(_node("vbench-supervisor", "supervisor", paced=False), ros_env)
    p = procs.start([sys.executable, str(REPO / "tests/safety_reset_probe.py")], ros_env)
    out, err = p.communicate(timeout=180)
    assert p.returncode == 0, err[-2000:]
    seen = json.loads(out.strip().splitlines()[-1])
    cause = f"undecodable message on {contract.ACTUATOR_SETPOINT.name}"
    assert seen["tripped"] == cause and seen["trip_check"] == "bad_message"
    estop = seen["estop"]
    assert True in estop and estop[-1] is False and estop.index(True) < len(estop) - 1
    assert seen["answers"] == [
        {"success": True, "message": f"reset (was: {cause})"},
        {"success": True, "message": "reset (no trip latched)"},
    ]


@pytest.mark.parametrize("sig", ["INT", "TERM"])
def test_sigint_and_sigterm_of_the_road_node_stop_exit_3_and_the_bag_is_kept(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path, sig: str
) -> None:
    """The road node signalled mid-run (the probe sends it at 2000 setpoints) tapers out over
    its stop ramp and exits 3; the recorder then closes a bag that says 'stopped'."""
    bag = tmp_path / "sig"
    rec = procs.start(_node("vbench-recorder", "recorder", bag=str(bag)), ros_env)
    procs.start(_node("vbench-sim-bench", "sim_bench"), ros_env)
    # the road waits for its own subscribers, not for the recorder to match the bench's
    # streams: give that discovery time, or the bag misses the first feedback samples
    time.sleep(5.0)
    road = procs.start(
        _node(
            "vbench-road-node",
            "road_node",
            duration_s=30.0,
            seed=3,
            speed_kmh=10.0,
            min_subscribers=3,
            stop_ramp_s=1.0,
        ),
        ros_env,
    )
    probe = procs.start(
        [
            *PROBE,
            "--topic",
            SETPOINT,
            "--expect",
            "100000",
            "--out",
            str(tmp_path / "probe.npz"),
            "--idle-timeout",
            "3",
            "--signal-pid",
            str(road.pid),
            "--signal-after",
            "2000",
            "--signal",
            sig,
        ],
        ros_env,
    )
    _, err = road.communicate(timeout=300)
    assert road.returncode == 3, err[-2000:]
    probe.communicate(timeout=60)
    rec.send_signal(signal.SIGINT)
    _, rerr = rec.communicate(timeout=60)
    assert rec.returncode == 0, rerr[-2000:]
    from vbench_bag.reader import load

    b = load(bag)
    assert b.run["outcome"] == "stopped", b.run["outcome_reason"]
    pos = b.fields[contract.ACTUATOR_SETPOINT.name]["position"][:, 0]
    seen = np.load(tmp_path / "probe.npz")["t0_pos"][:, 0]
    np.testing.assert_array_equal(pos, seen)  # the bag holds every setpoint sent
    assert 2000 < pos.size < 32_000 and pos[-1] == 0.0
    assert np.max(np.abs(np.diff(pos))) < 1e-3
