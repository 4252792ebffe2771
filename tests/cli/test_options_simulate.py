"""The options of ``vbench simulate`` on a command line.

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
    band_variance,
    csv,
    ok,
    one_line_exit_2,
    run,
)
from tests.conftest import REPO

# --- simulate -----------------------------------------------------------------------------

SIM = [
    "simulate",
    "--suspension",
    "linear",
    "--speed-kmh",
    "10",
    "--duration-s",
    "12",
    "--fs",
    "500",
    "--seed",
    "2",
    "--json",
]


@pytest.fixture(scope="module")
def sim_base(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict[str, np.ndarray]]:
    """Class C, linear suspension, shipped servo and sensors: the report and the CSV."""
    out = tmp_path_factory.mktemp("sim") / "base.csv"
    r = run(*SIM, "--class", "C", "--csv", str(out))
    ok(r)
    return json.loads(r.stdout), csv(out)


def test_simulate_gd_n0_scales_a_linear_bench_by_sqrt_2(sim_base: tuple[dict, dict]) -> None:
    """The linear strut and the servo are linear: twice Gd(n0), every true RMS x sqrt(2)."""
    base, _ = sim_base
    r = run(*SIM, "--gd-n0", str(2 * GD_C))
    ok(r)
    d = json.loads(r.stdout)
    assert d["road"].startswith("Gd(n0)=0.000512 m^3")
    assert base["lift_off_samples"] == d["lift_off_samples"] == 0  # nothing nonlinear happened
    for key in ("rms_accel_mps2", "rms_deflection_m", "rms_tire_load_n", "peak_deflection_m"):
        assert d[key] == pytest.approx(math.sqrt(2) * base[key], rel=1e-9), key


def test_simulate_waviness_and_band_reach_the_played_road(tmp_path: Path) -> None:
    """w = 2.5 over 0.05-1.0 cycles/m: the stationary part of the played road (spectral, so
    its variance is the integral) holds 256e-6 x 0.1^2.5 x (0.05^-1.5 - 1) / 1.5 = 4.7732e-5 m^2.
    """
    out = tmp_path / "w.csv"
    ok(
        run(
            *SIM,
            "--gd-n0",
            str(GD_C),
            "--waviness",
            "2.5",
            "--band-lo",
            "0.05",
            "--band-hi",
            "1.0",
            "--csv",
            str(out),
        )
    )
    w = csv(out)["w_m"][1000:7000]  # the 2 s ramp-in at 500 Hz, then 12 s of road
    assert np.var(w) == pytest.approx(4.7732e-5, rel=1e-4)
    assert np.var(w) == pytest.approx(band_variance(GD_C, 2.5, 0.05, 1.0), rel=1e-6)


def test_simulate_method_plays_the_filtered_road(tmp_path: Path, sim_base: tuple) -> None:
    """--method filtered plays Eq. 7's road: the one ``road generate --method filtered`` writes."""
    out, road = tmp_path / "f.csv", tmp_path / "road.csv"
    r = run(*SIM, "--class", "C", "--method", "filtered", "--csv", str(out))
    ok(r)
    assert json.loads(r.stdout)["method"] == "filtered"
    ok(
        run(
            "road",
            "generate",
            "--class",
            "C",
            "--speed-kmh",
            "10",
            "--duration-s",
            "12",
            "--fs",
            "500",
            "--seed",
            "2",
            "--method",
            "filtered",
            "--csv",
            str(road),
        )
    )
    played = csv(out)["w_m"][1000:7000]
    np.testing.assert_allclose(played, csv(road)["w_m"], rtol=1e-7, atol=1e-13)
    assert not np.allclose(played, sim_base[1]["w_m"][1000:7000])


def test_simulate_ramps_and_settle_set_the_record_and_the_window(tmp_path: Path) -> None:
    """Ramps 1.5 s / 0.5 s, settle 2 s, 12 s at 500 Hz: 750 + 6000 + 250 rows; the window is
    samples 750 + 1000 to 750 + 6000, i.e. 3.5-13.5 s, 5000 samples (not 7-14 s by default)."""
    out = tmp_path / "r.csv"
    r = run(
        *SIM,
        "--class",
        "C",
        "--ramp-in-s",
        "1.5",
        "--ramp-out-s",
        "0.5",
        "--settle-s",
        "2",
        "--csv",
        str(out),
    )
    ok(r)
    d = json.loads(r.stdout)
    assert d["window_s"] == [3.5, 13.5]
    c = csv(out)
    assert c["t_s"].size == 7000
    assert c["w_m"][0] == 0.0 and c["w_m"][-1] == 0.0
    # the analysis window is those 5000 samples: the true RMS deflection read back from the CSV
    defl = c["deflection_m"][1750:6750]
    assert d["rms_deflection_m"] == pytest.approx(np.std(defl), rel=1e-6)


def test_simulate_default_window_is_5_s_after_a_2_s_ramp(sim_base: tuple[dict, dict]) -> None:
    base, c = sim_base
    assert base["window_s"] == [7.0, 14.0] and c["t_s"].size == 1000 + 6000 + 1000
    assert base["rms_deflection_m"] == pytest.approx(np.std(c["deflection_m"][3500:7000]), rel=1e-6)


def test_simulate_sensors_and_actuator_config_files(tmp_path: Path, sim_base: tuple) -> None:
    """A sensors file with the pull-wire at 0.100 m and no noise: its reading is the deflection
    plus 0.100 m, to the 16-bit ADC's half step over 0.25 m (1.9 um). An actuator file with
    ``mode: ideal``: the platen is the setpoint exactly (the servo lags it)."""
    shipped = REPO / "sim_nodes" / "vbench_physics" / "config"
    sensors = tmp_path / "sensors.yaml"
    sensors.write_text(
        (shipped / "sensors.yaml")
        .read_text()
        .replace("wire_offset_m: 0.125", "wire_offset_m: 0.100")
        .replace("wire_noise_m: 2.0e-5", "wire_noise_m: 0.0")
    )
    actuator = tmp_path / "actuator.yaml"
    actuator.write_text(
        (shipped / "actuator.yaml").read_text().replace("mode: servo", "mode: ideal")
    )
    out = tmp_path / "s.csv"
    r = run(
        *SIM,
        "--class",
        "C",
        "--sensors",
        str(sensors),
        "--actuator-config",
        str(actuator),
        "--csv",
        str(out),
    )
    ok(r)
    assert json.loads(r.stdout)["actuator"] == "ideal"
    c, base = csv(out), sim_base[1]
    half_lsb = 0.25 / 2**16 / 2
    assert np.max(np.abs(c["wire_m"] - c["deflection_m"] - 0.100)) <= half_lsb * 1.001
    assert np.max(np.abs(base["wire_m"] - base["deflection_m"] - 0.125)) > 2 * half_lsb  # noise
    np.testing.assert_array_equal(c["x_a_m"], c["w_m"])
    assert np.max(np.abs(base["x_a_m"] - base["w_m"])) > 1e-5


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--settle-s", "-1"], "settle time must be >= 0 s, got -1"),
        (["--settle-s", "12"], "settle time 12 s is not shorter than the run"),
        (["--sensors", "/nonexistent/sensors.yaml"], "sensors file '/nonexistent/sensors.yaml'"),
        (["--actuator-config", "/nonexistent/a.yaml"], "actuator file '/nonexistent/a.yaml'"),
        (["--gd-n0", "0"], "Gd(n0) must be a finite number > 0"),
        (["--waviness", "0.1"], "waviness w = 0.1 is outside 0.5..4"),
        (["--band-lo", "3"], "n_lo < n_hi"),
        (["--method", "ar1"], "invalid choice: 'ar1'"),
        (["--ramp-in-s", "0"], "ramp-in must be in (0, 20] s"),
        (["--ramp-out-s", "-2"], "ramp-out must be in (0, 20] s"),
        (["--sprung-mass-kg", "heavy"], "--sprung-mass-kg must be a number in 1..1e5 kg"),
        (["--sprung-mass-kg", "0"], "--sprung-mass-kg must be a number in 1..1e5 kg"),
    ],
)
def test_bad_simulate_options_are_one_line_exit_2(extra: list[str], needle: str) -> None:
    road = [] if "--gd-n0" in extra else ["--class", "C"]
    one_line_exit_2(run(*SIM, *road, *extra), needle)


def test_bad_values_inside_sensors_and_actuator_files_name_the_key(tmp_path: Path) -> None:
    shipped = REPO / "sim_nodes" / "vbench_physics" / "config"
    sensors = tmp_path / "sensors.yaml"
    sensors.write_text(
        (shipped / "sensors.yaml").read_text().replace("wire_noise_m: 2.0e-5", "wire_noise_m: 5.0")
    )
    one_line_exit_2(run(*SIM, "--class", "C", "--sensors", str(sensors)), "wire_noise_m")
    actuator = tmp_path / "actuator.yaml"
    actuator.write_text(
        (shipped / "actuator.yaml").read_text().replace("bandwidth_hz: 40.0", "bandwidth_hz: -3")
    )
    one_line_exit_2(run(*SIM, "--class", "C", "--actuator-config", str(actuator)), "bandwidth_hz")


def test_simulate_sprung_mass_sets_the_load_and_empty_is_the_vehicles_empty_tank() -> None:
    """hp_original at the empty tank: static pressure 1650 g / A_rod + 1 atm (closed form);
    Table 7's 45 mm rod cannot carry it below its 12 MPa precharge (one line, exit 2)."""
    hp = ["simulate", "--suspension", "hp_original", "--class", "D", "--speed-kmh", "15"]
    hp += ["--duration-s", "12", "--fs", "500", "--seed", "2", "--json"]
    for given in ("empty", "1650"):
        r = run(*hp, "--sprung-mass-kg", given)
        ok(r)
        rep = json.loads(r.stdout)
        assert rep["sprung_mass_kg"] == 1650.0
        want = 1650.0 * 9.80665 / (math.pi * 0.035**2 / 4) + 101_325.0
        assert rep["static_pressure_pa"] == pytest.approx(want, rel=1e-12)
    opt = [a if a != "hp_original" else "hp_optimised" for a in hp]
    one_line_exit_2(
        run(*opt, "--sprung-mass-kg", "empty"),
        "key 'precharge_pressure_pa' (1.2e+07 Pa) must be below the static pressure",
    )


def test_an_air_spring_at_another_load_keeps_its_size_and_is_levelled() -> None:
    """Its area is the one that carries the nominal 2400 kg at Table 5's 0.518 MPa; at the
    empty tank the pressure is levelled to 1650 / 2400 of that (closed form)."""
    air = ["simulate", "--suspension", "air_spring", "--class", "D", "--speed-kmh", "15"]
    air += ["--duration-s", "12", "--fs", "500", "--seed", "2", "--json"]
    full, empty = (json.loads(run(*air, *x).stdout) for x in ([], ["--sprung-mass-kg", "empty"]))
    assert full["static_pressure_pa"] == pytest.approx(0.518e6 + 101_325.0, rel=1e-12)
    want = 0.518e6 * 1650.0 / 2400.0 + 101_325.0
    assert empty["static_pressure_pa"] == pytest.approx(want, rel=1e-12)
