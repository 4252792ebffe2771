"""Suspension, vehicle, actuator and sensor files: validated on load, errors name file and key."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from tests.conftest import vbench_exe, vbench_inprocess
from tests.sensor_noise import tolerance
from vbench_core.errors import ConfigError
from vbench_physics.suspension import SUSPENSION_DIR, load_suspension
from vbench_physics.vehicle import CONFIG_DIR, load_actuator, load_vehicle


def _write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(text)
    return p


HP = (SUSPENSION_DIR / "hp_original.yaml").read_text()


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("type: magnetic\n", "key 'type' = 'magnetic' is not one of"),
        (HP.replace("bore_diameter_m:", "#bore_diameter_m:"), "missing key 'bore_diameter_m'"),
        (
            HP.replace("orifice_4_diameter_m: 0.003", "orifice_4_diameter_m: 0"),
            "key 'orifice_4_diameter_m' = 0 is outside",
        ),
        (
            HP.replace("precharge_pressure_pa: 12.0e+6", "precharge_pressure_pa: 12.0e+9"),
            "key 'precharge_pressure_pa' = 1.2e+10 is outside",
        ),
        (
            HP.replace("bore_diameter_m: 0.063", "bore_diameter_m: 0.030"),
            "key 'piston_rod_diameter_m' must be below",
        ),
        (
            HP.replace("precharge_pressure_pa: 12.0e+6", "precharge_pressure_pa: 30.0e+6"),
            "key 'precharge_pressure_pa'",
        ),
        (HP + "extra_key: 1\n", "unknown key 'extra_key'"),
        ("type: linear\nstiffness_n_per_m: [1\n", "YAML syntax error at line"),
        ("- a list\n", "expected a mapping"),
    ],
)
def test_bad_suspension_files(tmp_path: Path, text: str, needle: str) -> None:
    p = _write(tmp_path, "s.yaml", text)
    with pytest.raises(ConfigError) as exc:
        cfg = load_suspension(p)
        cfg.bind(load_vehicle())
    assert needle in str(exc.value)
    assert str(p) in str(exc.value)


def test_unknown_shipped_name_lists_the_shipped_ones() -> None:
    with pytest.raises(ConfigError, match="hp_original"):
        load_suspension("hp_imaginary")


def test_negative_mass_in_vehicle_file(tmp_path: Path) -> None:
    text = (CONFIG_DIR / "vehicle.yaml").read_text().replace("2400.0", "-2400.0")
    p = _write(tmp_path, "v.yaml", text)
    with pytest.raises(ConfigError, match=r"key 'sprung_mass_kg' = -2400 is outside"):
        load_vehicle(p)


def test_the_vehicle_gives_its_empty_tank_and_it_must_be_the_lighter(tmp_path: Path) -> None:
    veh = load_vehicle()
    assert (veh.sprung_mass_kg, veh.empty_sprung_mass_kg) == (2400.0, 1650.0)
    assert veh.sprung_masses_kg == (2400.0, 1650.0)
    text = (CONFIG_DIR / "vehicle.yaml").read_text()
    heavy = _write(
        tmp_path,
        "h.yaml",
        text.replace("empty_sprung_mass_kg: 1650.0", "empty_sprung_mass_kg: 2500.0"),
    )
    with pytest.raises(ConfigError, match=r"'empty_sprung_mass_kg' \(2500\) must not exceed"):
        load_vehicle(heavy)
    lines = [ln for ln in text.splitlines() if not ln.startswith("empty_sprung_mass_kg")]
    one = load_vehicle(_write(tmp_path, "one.yaml", "\n".join(lines)))
    assert one.empty_sprung_mass_kg is None and one.sprung_masses_kg == (2400.0,)


def test_actuator_mode_override() -> None:
    assert load_actuator(mode="ideal").mode == "ideal"
    with pytest.raises(ConfigError, match="is not one of"):
        load_actuator(mode="magic")


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([vbench_exe(), *args], capture_output=True, text=True, timeout=300)


def test_simulate_cli_json_and_csv(tmp_path: Path) -> None:
    csv = tmp_path / "run.csv"
    r = run(
        "simulate",
        "--suspension",
        "hp_original",
        "--road",
        "D",
        "--speed-kmh",
        "15",
        "--duration-s",
        "30",
        "--seed",
        "1",
        "--highpass-hz",
        "0.1",
        "--json",
        "--csv",
        str(csv),
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # the readings against the true states, within the sensors' own noise (derived from the
    # sensor files; docs/analysis.md's agreement figures: +0.10..0.15 %, 0.000 %, -0.03..-0.05 %)
    n = (30 - 5) * 1000  # the run segment minus the 5 s settle time
    for key, k in (
        ("rms_accel", "rms_accel_mps2"),
        ("rms_deflection", "rms_deflection_m"),
        ("rms_tyre_load", "rms_tire_load_n"),
    ):
        assert d[k] > 0 and abs(d[k + "_sensor"] - d[k]) <= tolerance(key, d[k], n), (k, d)
    header = csv.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t_s", "w_m", "x_a_m"] and "wire_m" in header
    r2 = run(
        "simulate",
        "--suspension",
        "hp_original",
        "--road",
        "D",
        "--speed-kmh",
        "15",
        "--duration-s",
        "30",
        "--csv",
        str(csv),
    )
    assert r2.returncode == 2 and "refusing to overwrite" in r2.stderr


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--suspension", "nope"], "unknown suspension"),
        (["--suspension", "/nonexistent/s.yaml"], "not found"),
        (["--suspension", "hp_original", "--speed-kmh", "40"], "pre-flight refused"),
        (["--suspension", "hp_original", "--vehicle", "/nope.yaml"], "not found"),
    ],
)
def test_simulate_bad_input(args: list[str], needle: str) -> None:
    base = ["simulate", "--road", "D", "--duration-s", "20"]
    if "--speed-kmh" not in args:
        base += ["--speed-kmh", "15"]
    r = vbench_inprocess(*base, *args)  # main() in this process: an error path
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and needle in lines[0], r.stderr


def test_carrying_another_load_keeps_the_nominal_one() -> None:
    veh = load_vehicle()
    once = veh.carrying(1650.0)
    assert (once.sprung_mass_kg, once.nominal_mass_kg) == (1650.0, 2400.0)
    assert once.carrying(2000.0).nominal_mass_kg == 2400.0
    assert veh.nominal_mass_kg == 2400.0
