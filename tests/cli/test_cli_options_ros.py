"""The ``vbench run``, ``campaign`` and ``bench check`` options that need ROS processes, passed
on a command line and checked in the bag they record: the road options against the ISO 8608
integral over the band the run asked for (the road node rebuilds that road), ``--sensors``
against the ADC step, ``--actuator-config`` (ideal) by feedback equal to setpoint, ``--rerun``
by what the live bridge logged into a headless Rerun server, and the ``bench check --move``
motion options by the recorded setpoints.

Three short ROS runs in all (a 5 s run, a 2 s campaign, a 3 s motion).
"""

from __future__ import annotations

import json
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.cli.option_checks import band_variance, csv
from tests.conftest import BIN, REPO, Processes, vbench_exe, vbench_inprocess
from tests.nodes.test_hardware_ros import stand_in
from vbench_bag.reader import load
from vbench_core import contract

pytestmark = pytest.mark.ros
SHIPPED = REPO / "sim_nodes" / "vbench_physics" / "config"
HALF_LSB_WIRE_M = 0.25 / 2**16 / 2
"""Half a step of the pull-wire's 16-bit ADC over its 0.25 m range (m): 1.9 um."""


def config_files(folder: Path) -> tuple[Path, Path]:
    """Sensors with the pull-wire's offset at 0.100 m (shipped 0.125) and no wire noise; the
    actuator in ``mode: ideal`` (the platen is the setpoint)."""
    sensors, actuator = folder / "sensors.yaml", folder / "actuator.yaml"
    sensors.write_text(
        (SHIPPED / "sensors.yaml")
        .read_text()
        .replace("wire_offset_m: 0.125", "wire_offset_m: 0.100")
        .replace("wire_noise_m: 2.0e-5", "wire_noise_m: 0.0")
    )
    actuator.write_text(
        (SHIPPED / "actuator.yaml").read_text().replace("mode: servo", "mode: ideal")
    )
    return sensors, actuator


def rerun_server(procs: Processes, env: dict[str, str]) -> str:
    """A headless Rerun gRPC server on a free localhost port; its URL once it listens."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    procs.start(
        [str(BIN / "rerun"), "--port", str(port), "--bind", "127.0.0.1", "--serve-grpc"], env
    )
    for _ in range(600):  # up to 60 s on a busy machine
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return f"rerun+http://127.0.0.1:{port}/proxy"
        time.sleep(0.1)
    raise AssertionError("the headless Rerun server did not listen")


def streams(bag_path: Path) -> tuple[dict[str, str], np.ndarray, np.ndarray, np.ndarray]:
    """Run metadata, setpoint and feedback positions (m), pull-wire readings (m) of a bag."""
    b = load(bag_path)
    sp = b.fields[contract.ACTUATOR_SETPOINT.name]["position"][:, 0]
    fb = b.fields[contract.ACTUATOR_FEEDBACK.name]["position"][:, 0]
    wire = b.fields[contract.DISPLACEMENT.name]["position"][:, 0]
    return b.run, sp, fb, wire


@pytest.mark.slow
def test_run_and_campaign_options_reach_the_bag(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    sensors, actuator = config_files(tmp_path)
    url = rerun_server(procs, ros_env)
    road = [
        "--gd-n0",
        "64e-6",
        "--waviness",
        "2.5",
        "--method",
        "spectral",
        "--speed-kmh",
        "40",
        "--duration-s",
        "5",
        "--seed",
        "2",
        "--ramp-in-s",
        "1",
        "--ramp-out-s",
        "0.5",
        "--band-lo",
        "0.05",
        "--band-hi",
        "1.0",
    ]
    bench = [
        "--sensors",
        str(sensors),
        "--actuator-config",
        str(actuator),
        "--lead-s",
        "0.3",
        "--rerun",
        url,
    ]
    r = subprocess.run(
        [
            vbench_exe(),
            "run",
            "--suspension",
            "linear",
            *road,
            *bench,
            "--out",
            str(tmp_path),
            "--name",
            "opts",
            "--json",
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads(r.stdout)
    assert s["outcome"] == "completed" and s["clean"], s
    info, sp, fb, wire = streams(tmp_path / "opts")
    # ramps: 1000 + 5000 + 500 samples at 1 kHz, from and to rest
    assert sp.size == fb.size == wire.size == 6500
    assert (info["ramp_in_samples"], info["ramp_out_samples"]) == ("1000", "500")
    assert sp[0] == 0.0 and sp[-1] == 0.0 and sp[999] != 0.0
    # Gd(n0), waviness and band: the spectral record's variance is the ISO integral over the
    # band, 64e-6 x 0.1^2.5 x (0.05^-1.5 - 1.0^-1.5) / 1.5 = 1.1933e-5 m^2 (55.6 m of road:
    # cells of 1 / 55.6 m; the band's edges fall inside cells, whose in-band part is kept)
    assert np.var(sp[1000:6000]) == pytest.approx(1.1933e-5, rel=1e-4)
    assert np.var(sp[1000:6000]) == pytest.approx(band_variance(64e-6, 2.5, 0.05, 1.0), rel=1e-6)
    assert info["band_cpm"] == "0.05-1.0"
    assert info["method"] == "spectral" and float(info["gd_n0_m3"]) == 64e-6
    # the files as played are in the metadata, and they acted: ideal platen, 0.100 m wire
    assert info["sensors_yaml"] == sensors.read_text()
    assert info["actuator_yaml"] == actuator.read_text()
    np.testing.assert_array_equal(fb, sp)
    offline = tmp_path / "offline.csv"
    sim = vbench_inprocess(
        "simulate",
        "--suspension",
        "linear",
        *road,
        "--sensors",
        str(sensors),
        "--actuator-config",
        str(actuator),
        "--settle-s",
        "1",
        "--csv",
        str(offline),
    )
    assert sim.returncode == 0, sim.stderr
    c = csv(offline)
    np.testing.assert_allclose(wire, c["wire_m"], rtol=0, atol=1e-9)  # the same bench, offline
    assert np.max(np.abs(wire - c["deflection_m"] - 0.100)) <= HALF_LSB_WIRE_M * 1.001
    # --rerun: the live bridge logged to the server (best effort: every 10th sample at most)
    assert 0 < s["rerun_logged"]["road"] <= 650
    # --lead-s acts on hardware runs only (play stamps on the bench's clock): a simulated run
    # records no lead. A finding, reported: the option is validated and otherwise ignored here.
    assert "setpoint_lead_s" not in info

    camp = tmp_path / "c.yaml"
    camp.write_text(
        yaml.safe_dump(
            {
                "name": "c",
                "road_class": "C",
                "speed_kmh": 10.0,
                "duration_s": 2.0,
                "seed": 4,
                "pause_s": 0.0,
                "suspensions": ["linear"],
            }
        )
    )
    r = subprocess.run(
        [vbench_exe(), "campaign", str(camp), *bench, "--out", str(tmp_path / "bags"), "--json"],
        env=ros_env,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    (run,) = json.loads(r.stdout)
    assert run["outcome"] == "completed" and run["clean"], run
    info, sp, fb, wire = streams(Path(run["bag"]))
    assert sp.size == 6000  # two 2 s ramps and 2 s of road
    assert info["sensors_yaml"] == sensors.read_text()
    np.testing.assert_array_equal(fb, sp)
    assert abs(np.mean(wire) - 0.100) < 0.005  # 0.100 m + the deflection's small mean
    assert 0 < run["rerun_logged"]["road"] <= 600


@pytest.mark.slow
@pytest.mark.xdist_group("paced")  # a paced run, one at a time (test_hardware_ros.py)
def test_bench_check_move_options_shape_the_recorded_motion(
    procs: Processes, ros_env: dict[str, str], tmp_path: Path
) -> None:
    """--amplitude-mm 2 --period-s 1 --move-s 3 --lead-s 1 against the stand-in: the hardware
    run's metadata names the motion, its 3 periods of 1000 samples and the 1 s lead; the
    setpoints are 2 s of ramp, 3 s of 1 mm x (1 - cos(2 pi t / 1 s)), 2 s of ramp (7000
    samples, 2 mm peak).

    On this shared machine a process can stall for longer than the supervisor's 0.5 s
    staleness limit (seen here: the stand-in's displacement stream, a trip that names it) or
    than the lead (0.3 s: an underrun, seen here too; hence a 1 s lead, above the default).
    The metadata is checked first; a run stopped by such a stall is then checked for its
    smooth taper to rest instead of the whole motion."""
    stand_in(procs, ros_env)
    r = subprocess.run(
        [
            vbench_exe(),
            "bench",
            "check",
            "--domain-id",
            ros_env["ROS_DOMAIN_ID"],
            "--json",
            "--move",
            "--amplitude-mm",
            "2",
            "--period-s",
            "1",
            "--move-s",
            "3",
            "--lead-s",
            "1",
            "--discovery-s",
            "30",
            "--out",
            str(tmp_path),
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
    )
    rep = json.loads(r.stdout)
    bag = next(tmp_path.glob("bench_check_move_*"))
    info, sp, _, _ = streams(bag)
    assert info["purpose"] == "vbench bench check --move" and info["mode"] == "hardware"
    assert info["road"] == "raised-cosine motion 2 mm, 1 s"
    assert info["setpoint_lead_s"] == "1.0" and info["run_samples"] == "3000"
    why = info.get("outcome_reason", "")
    if info.get("outcome") != "completed" and ("behind the setpoints" in why or "underrun" in why):
        # a stall of this machine tripped the run: it still tapered to rest, smoothly
        assert r.returncode != 0 and sp[-1] == 0.0 and np.max(np.abs(np.diff(sp))) < 1e-3, why
        return
    assert r.returncode == 0 and rep["ok"] is True, [x for x in rep["checks"] if not x["ok"]]
    assert sp.size == 7000
    t = np.arange(3000) / 1000
    np.testing.assert_allclose(
        sp[2000:5000], 0.001 * (1 - np.cos(2 * np.pi * t)), rtol=0, atol=1e-9
    )
    assert np.max(sp) == pytest.approx(0.002, abs=1e-9)
