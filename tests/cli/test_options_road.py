"""The options of ``vbench road check`` and ``vbench road generate`` on a command line.

In process, no ROS; the shared checks and how each test works: tests/cli/option_checks.py.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.cli.option_checks import (
    GD_C,
    ROAD,
    band_variance,
    csv,
    ok,
    one_line_exit_2,
    run,
)

# --- road check / road generate -----------------------------------------------------------


def test_gd_n0_twice_the_class_scales_the_road_by_sqrt_2(tmp_path: Path) -> None:
    """Twice Gd(n0) doubles every spectral line's variance: the same seed's road, x sqrt(2)."""
    a, b = tmp_path / "c.csv", tmp_path / "gd.csv"
    ok(run("road", "generate", "--class", "C", *ROAD, "--csv", str(a)))
    ok(run("road", "generate", "--gd-n0", str(2 * GD_C), *ROAD, "--csv", str(b)))
    ca, cb = csv(a), csv(b)
    np.testing.assert_allclose(cb["w_m"], math.sqrt(2) * ca["w_m"], rtol=1e-7, atol=1e-14)
    np.testing.assert_allclose(
        cb["w_dot_mps"], math.sqrt(2) * ca["w_dot_mps"], rtol=1e-7, atol=1e-14
    )
    # the spectral record's plain variance is the ISO integral (module docstring of road.py)
    var = band_variance(2 * GD_C, 2.0, 0.011, 2.83)
    assert np.var(cb["w_m"]) == pytest.approx(var, rel=1e-6)


def test_waviness_sets_the_exponent_of_the_road(tmp_path: Path) -> None:
    """w = 2.5: sigma by the ISO integral; the fit finds 2.5 back (test_road_spectral's 0.1)."""
    r = run(
        "road",
        "check",
        "--gd-n0",
        "300e-6",
        "--waviness",
        "2.5",
        "--speed-kmh",
        "20",
        "--duration-s",
        "200",
        "--seed",
        "4",
        "--highpass-hz",
        "0.1",
        "--json",
    )
    d = json.loads(r.stdout)
    # 300e-6 x 0.1^2.5 x (0.011^-1.5 - 2.83^-1.5) / 1.5 = 5.4807e-4 m^2: sigma 23.411 mm
    assert d["sigma_iso_m"] == pytest.approx(0.023411, abs=5e-7)
    assert d["sigma_iso_m"] == pytest.approx(
        math.sqrt(band_variance(300e-6, 2.5, 0.011, 2.83)), rel=1e-12
    )
    assert d["sigma_band_m"] == pytest.approx(d["sigma_iso_m"], rel=1e-9)
    assert d["fitted_w"] == pytest.approx(2.5, abs=0.1)
    assert d["fitted_gd_n0_m3"] == pytest.approx(300e-6, rel=0.1)


def test_band_limits_set_the_band_of_the_reported_sigma() -> None:
    """Class C over 0.05-1.0 cycles/m: 256e-6 x 0.01 x (1/0.05 - 1/1) = 4.864e-5 m^2."""
    args = ["road", "check", "--class", "C", *ROAD, "--json"]
    full = json.loads(run(*args).stdout)
    part = json.loads(run(*args, "--band-lo", "0.05", "--band-hi", "1.0").stdout)
    assert full["sigma_iso_m"] == pytest.approx(
        math.sqrt(256e-8 * (1 / 0.011 - 1 / 2.83)), rel=1e-12
    )
    assert part["sigma_iso_m"] == pytest.approx(math.sqrt(4.864e-5), rel=1e-12)  # 6.974 mm
    assert part["sigma_band_m"] == pytest.approx(part["sigma_iso_m"], rel=1e-9)
    assert part["sigma_band_m"] < 0.5 * full["sigma_band_m"]


def test_method_filtered_is_another_road_of_the_same_class(tmp_path: Path) -> None:
    """Eq. 7 makes other samples; its in-band sigma is the class's within 3 x the one-record
    spread of 5.9 % the README states at 40 km/h (test_road_filtered holds that spread)."""
    args = ["--class", "C", "--speed-kmh", "40", "--duration-s", "200", "--seed", "2"]
    a, b = tmp_path / "s.csv", tmp_path / "f.csv"
    ok(run("road", "generate", *args, "--highpass-hz", "0.1", "--csv", str(a)))
    ok(
        run(
            "road",
            "generate",
            *args,
            "--highpass-hz",
            "0.1",
            "--method",
            "filtered",
            "--csv",
            str(b),
        )
    )
    ws, wf = csv(a)["w_m"], csv(b)["w_m"]
    assert ws.size == wf.size == 200_000
    assert abs(np.corrcoef(ws, wf)[0, 1]) < 0.2  # another realisation, not a rescaled one
    d = json.loads(run("road", "check", *args, "--method", "filtered", "--json").stdout)
    assert d["method"] == "filtered"
    assert d["sigma_iso_m"] == pytest.approx(0.03045 / 2, abs=5e-6)  # class C: half of D
    assert abs(d["sigma_band_m"] / d["sigma_iso_m"] - 1) < 3 * 0.059
    assert d["fitted_class"] == "C"


def test_ramp_options_set_the_ramps_written(tmp_path: Path) -> None:
    """--with-ramps --ramp-in-s 1.5 --ramp-out-s 0.5 at 1 kHz: 1500 + 20 000 + 500 rows."""
    plain, ramped = tmp_path / "p.csv", tmp_path / "r.csv"
    ok(run("road", "generate", "--class", "C", *ROAD, "--csv", str(plain)))
    ok(
        run(
            "road",
            "generate",
            "--class",
            "C",
            *ROAD,
            "--with-ramps",
            "--ramp-in-s",
            "1.5",
            "--ramp-out-s",
            "0.5",
            "--csv",
            str(ramped),
        )
    )
    p, r = csv(plain)["w_m"], csv(ramped)["w_m"]
    assert r.size == 1500 + 20_000 + 500
    np.testing.assert_array_equal(r[1500:21_500], p)
    assert r[0] == 0.0 and r[-1] == 0.0
    assert np.all(r[1:1500] != 0.0)  # the ramp-in is 1500 samples of moving road


def test_generate_force_overwrites(tmp_path: Path) -> None:
    out, fresh = tmp_path / "road.csv", tmp_path / "fresh.csv"
    ok(run("road", "generate", "--class", "C", *ROAD, "--csv", str(out)))
    args = [
        "road",
        "generate",
        "--class",
        "C",
        "--speed-kmh",
        "10",
        "--duration-s",
        "20",
        "--seed",
        "5",
    ]
    one_line_exit_2(run(*args, "--csv", str(out)), "refusing to overwrite")
    ok(run(*args, "--csv", str(out), "--force"))
    ok(run(*args, "--csv", str(fresh)))
    assert out.read_bytes() == fresh.read_bytes()  # now seed 5's road
    assert not (tmp_path / "road.csv.part").exists()
    # a folder as --csv, even with --force: one line, and nothing left in it
    folder = tmp_path / "dir"
    folder.mkdir()
    one_line_exit_2(run(*args, "--csv", str(folder), "--force"), "is a folder: give the drive")
    assert list(folder.iterdir()) == [] and not (tmp_path / "dir.part").exists()


BAD_ROAD = [
    (["--gd-n0", "-1"], "Gd(n0) must be a finite number > 0"),
    (["--gd-n0", "2"], "outside the plausible 1e-9..1 m^3"),
    (["--gd-n0", "1e-4", "--class", "D"], "give exactly one of a road class"),
    (["--class", "D", "--waviness", "5"], "waviness w = 5 is outside 0.5..4"),
    (["--class", "D", "--waviness", "2.5", "--method", "filtered"], "only makes w = 2"),
    (["--class", "D", "--band-lo", "1", "--band-hi", "0.5"], "n_lo < n_hi"),
    (["--class", "D", "--band-lo", "0"], "n_lo must be a finite number > 0"),
    (["--class", "D", "--band-hi", "nan"], "n_hi must be a finite number > 0"),
    (["--class", "D", "--method", "euler"], "invalid choice: 'euler'"),
    (["--class", "D", "--ramp-in-s", "-1"], "ramp-in must be in (0, 20] s"),
    (["--class", "D", "--ramp-out-s", "30"], "ramp-out must be in (0, 20] s"),
]


@pytest.mark.parametrize("cmd", ["check", "generate"])
@pytest.mark.parametrize(("extra", "needle"), BAD_ROAD)
def test_bad_road_options_are_one_line_exit_2(
    tmp_path: Path, cmd: str, extra: list[str], needle: str
) -> None:
    out = ["--csv", str(tmp_path / "x.csv")] if cmd == "generate" else []
    one_line_exit_2(
        run("road", cmd, "--speed-kmh", "10", "--duration-s", "20", *extra, *out), needle
    )
    assert not (tmp_path / "x.csv").exists()
