"""Drive files through real ROS: a sweep's transmissibility, and drive iteration on the bench."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from analysis.frf import load_frf
from tests.cli.test_drive import _target, noise_frf
from tests.conftest import REPO, vbench_exe
from tests.physics.test_sim_linear_closed_form import _closed_form
from vbench_core.drive import file_sha256
from vbench_physics.vehicle import load_actuator, load_vehicle

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _vbench(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [vbench_exe(), *args], env=env, capture_output=True, text=True, cwd=REPO, timeout=1800
    )


def test_sweep_run_records_a_complete_bag_and_its_transmissibility_is_the_closed_form(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    sweep = tmp_path / "sweep.csv"
    r = _vbench(
        ros_env,
        "drive",
        "make",
        "sweep",
        "--f-start-hz",
        "0.1",
        "--f-stop-hz",
        "20",
        "--velocity-mps",
        "0.06",
        "--duration-s",
        "40",
        "--fade-s",
        "2",
        "--csv",
        str(sweep),
    )
    assert r.returncode == 0, r.stderr
    r = _vbench(
        ros_env,
        "run",
        "--suspension",
        "linear",
        "--drive",
        str(sweep),
        "--out",
        str(tmp_path),
        "--name",
        "sweep",
        "--json",
    )
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads(r.stdout)
    assert s["outcome"] == "completed" and s["clean"]
    for t in s["topics"].values():
        assert t["received"] == 44_000 and t["gaps"] == 0
    meta = yaml.safe_load((tmp_path / "sweep" / "metadata.yaml").read_text())
    custom = meta["rosbag2_bagfile_information"]["custom_data"]
    assert custom["drive_sha256"] == file_sha256(sweep)
    assert custom["drive_file"] == str(sweep.resolve())
    frf = tmp_path / "frf.npz"
    r = _vbench(
        ros_env,
        "drive",
        "identify",
        str(tmp_path / "sweep"),
        "--response",
        "accel",
        "--seg-s",
        "5",
        "--frf-out",
        str(frf),
    )
    assert r.returncode == 0, r.stderr
    h = load_frf(frf)
    ha, _, _ = _closed_form(load_vehicle(), 26_000.0, 8_000.0, load_actuator(), h.f_hz)
    sel = (h.coherence > 0.9) & (h.f_hz >= 0.1) & (h.f_hz <= 20.0)  # coherent, in the sweep
    db = 20 * np.log10(np.abs(h.h[sel]) / np.sqrt(ha[sel]))
    lo, hi, worst = h.f_hz[sel].min(), h.f_hz[sel].max(), np.max(np.abs(db))
    print(
        f"sweep transmissibility vs closed form: {sel.sum()} lines {lo:g}-{hi:g} Hz, "
        f"max {worst:.2f} dB"
    )
    assert sel.sum() > 50 and h.f_hz[sel].min() < 1.0 and h.f_hz[sel].max() > 15.0
    assert np.max(np.abs(db)) <= 1.0


@pytest.mark.timeout(1800)  # three 68 s runs; 8 min here under a load average of 13
def test_drive_iteration_through_ros_replicates_hp_original(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    """The bar through ROS: every iteration a real ``vbench run --drive`` (accelerated
    lockstep); the FRF from offline noise runs (not from the target's road)."""
    target, frf = _target(tmp_path), noise_frf(tmp_path)
    r = _vbench(
        ros_env,
        "drive",
        "iterate",
        "--target",
        str(target),
        "--frf",
        str(frf),
        "--suspension",
        "hp_original",
        "--iterations",
        "6",
        "--goal",
        "0.10",
        "--out",
        str(tmp_path / "it"),
        "--json",
    )
    assert r.returncode == 0, r.stderr[-2000:]
    rep = json.loads(r.stdout)
    errs = [i["rms_error"] for i in rep["iterations"]]
    print(
        f"ROS iteration errors: {[round(e, 4) for e in errs]}; PSD within "
        f"{rep['psd_max_abs_db']:.2f} dB over 0.5-15 Hz"
    )
    assert rep["mode"] == "ros" and len(errs) <= 6 and rep["final_rms_error"] <= 0.10
    # the offline rehearsal predicts the bench: lockstep plays what simulate computes
    r = _vbench(
        ros_env,
        "drive",
        "iterate",
        "--target",
        str(target),
        "--frf",
        str(frf),
        "--suspension",
        "hp_original",
        "--iterations",
        "6",
        "--goal",
        "0.10",
        "--offline",
        "--out",
        str(tmp_path / "offline"),
        "--json",
    )
    assert r.returncode == 0, r.stderr[-2000:]
    off = [i["rms_error"] for i in json.loads(r.stdout)["iterations"]]
    np.testing.assert_allclose(errs, off, rtol=1e-3)
    for i in rep["iterations"]:
        bag = Path(i["bag"])
        custom = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"][
            "custom_data"
        ]
        assert custom["outcome"] == "completed" and custom["drive_sha256"] == i["sha256"]
