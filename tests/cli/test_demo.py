"""The demo's steps: `python -m analysis.agreement` against the derived sensor tolerance,
`python -m analysis.suspension_curves`, and `make demo` end to end on the small reference
campaign (slow)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.conftest import REPO
from tests.sensor_noise import tolerance

REF = REPO / "bags" / "reference"
TRIO = ("air_spring", "hp_optimised", "hp_original")
KEYS = {
    "rms_accel_mps2": "rms_accel",
    "rms_deflection_m": "rms_deflection",
    "rms_tire_load_n": "rms_tyre_load",
    "rms_tire_load_spring_n": "rms_tyre_load_spring",
}
ROW = re.compile(r"^(\w+)\s+(rms_\w+)\s+([-+0-9.e]+)\s+([-+0-9.e]+)\s+([-+0-9.]+)$")


def _check_agreement(text: str, n: int) -> None:
    rows = [m.groups() for ln in text.splitlines() if (m := ROW.match(ln.strip()))]
    assert sorted({r[0] for r in rows}) == list(TRIO) and len(rows) == 12, text
    for susp, key, bag, sim, _ in rows:
        b, s = float(bag), float(sim)
        # the printed figures have 5 significant digits: allow their rounding too
        assert abs(b - s) <= tolerance(KEYS[key], s, n) + 1e-4 * s, (susp, key, b, s)
    ratio = re.search(r"bags ([0-9.]+), simulate ([0-9.]+)", text)
    assert ratio is not None and float(ratio[1]) == pytest.approx(float(ratio[2]), rel=0.01)


def test_agreement_of_the_reference_bags_with_the_simulator() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "analysis.agreement", str(REF)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    _check_agreement(r.stdout, n=3000)  # 8 s runs minus the 5 s settle time


def test_suspension_curves_writes_its_figure(tmp_path: Path) -> None:
    png = tmp_path / "curves.png"
    r = subprocess.run(
        [sys.executable, "-m", "analysis.suspension_curves", str(png)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


@pytest.mark.slow
@pytest.mark.ros
def test_make_demo_on_the_reference_campaign(ros_env: dict[str, str], tmp_path: Path) -> None:
    out, bags = tmp_path / "out", tmp_path / "bags"
    r = subprocess.run(
        [
            "make",
            "-C",
            str(REPO),
            "demo",
            "DEMO_CAMPAIGN=ros_ws/campaigns/reference.yaml",
            f"DEMO_OUT={out}",
            f"DEMO_BAGS={bags}",
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=1200,
    )
    assert r.returncode == 0, (r.stdout[-2000:], r.stderr[-2000:])
    for name in TRIO:
        meta = yaml.safe_load((bags / "reference" / name / "metadata.yaml").read_text())
        assert meta["rosbag2_bagfile_information"]["custom_data"]["outcome"] == "completed"
    table = (out / "table9.txt").read_text()
    head = table.split("\n")[0].split()
    assert head[0] == "metric" and sorted(head[1:]) == sorted(TRIO)
    _check_agreement((out / "agreement.txt").read_text(), n=3000)
    assert (out / "report" / "report.md").exists()
    for f in ("campaign.rrd", "road_check_D_26kmh.png", "suspension_curves.png"):
        assert (out / f).stat().st_size > 0, f
