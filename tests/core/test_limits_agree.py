"""The bench's limits are restated in several shipped YAML files (the envelope the road is
checked against, the actuator and vehicle the simulator uses, the sensors' ranges and the
safety supervisor's warn and trip levels). This test ties them together: a change to one that
the others do not follow fails here, not on the bench."""

from __future__ import annotations

from pathlib import Path

import yaml

from tests.conftest import PACKAGES

CORE = PACKAGES["vbench_core"] / "config"
PHYS = PACKAGES["vbench_physics"] / "config"


def _yaml(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def test_the_envelope_and_the_actuator_are_one_actuator() -> None:
    env, act = _yaml(CORE / "envelope.yaml"), _yaml(PHYS / "actuator.yaml")
    assert env["stroke_m"] == act["stroke_m"] == 0.100  # the brief's +/-100 mm
    assert env["force_n"] == act["force_limit_n"] >= 100_000.0  # >= 100 kN
    assert env["platen_mass_kg"] == act["platen_mass_kg"]
    assert env["band_lo_hz"] == 0.1 and env["band_hi_hz"] == 200.0  # 0.1-200 Hz


def test_the_envelope_carries_the_shipped_vehicle() -> None:
    env, veh = _yaml(CORE / "envelope.yaml"), _yaml(PHYS / "vehicle.yaml")
    for key in (
        "sprung_mass_kg",
        "unsprung_mass_kg",
        "tyre_stiffness_n_per_m",
        "tyre_damping_n_s_per_m",
    ):
        assert env[key] == veh[key], key


def test_safety_levels_lie_inside_what_they_guard() -> None:
    env, saf, sen = (
        _yaml(CORE / "envelope.yaml"),
        _yaml(CORE / "safety.yaml"),
        _yaml(PHYS / "sensors.yaml"),
    )
    assert 0 < saf["stroke_warn_m"] < saf["stroke_trip_m"] < env["stroke_m"]
    assert 0 < saf["velocity_warn_mps"] < saf["velocity_trip_mps"] < env["velocity_mps"]
    assert 0 < saf["accel_warn_mps2"] < saf["accel_trip_mps2"] < sen["accel_range_mps2"]
    # the supervisor reads the displacement sensors with the sensors' own offsets
    assert saf["wire_offset_m"] == sen["wire_offset_m"]
    assert saf["rod_offset_m"] == sen["rod_offset_m"]
    # suspension travel is measured from mid-range: its trip lies inside the pull-wire's half range
    assert 0 < saf["travel_warn_m"] < saf["travel_trip_m"] < sen["wire_range_m"] / 2
    # tyre unloading is the pull-rod extending from its static reading: inside its half range
    assert 0 < saf["tyre_unload_warn_m"] < saf["tyre_unload_trip_m"] <= sen["rod_range_m"] / 2
