"""The simulated bench's limits, each made to happen: sensor saturation flags, the end stops,
tyre lift-off and the actuator's force limit (Table 4 and section 2.6.1 of the paper)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vbench_core.playback import played
from vbench_core.road import generate, make_spec
from vbench_physics.model import simulate
from vbench_physics.sensors import load_sensors, read
from vbench_physics.suspension import SuspensionConfig, load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle

FS = 1000


def _road(seed: int = 1, kmh: float = 15.0, dur: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    spec = make_spec(road_class="D", speed_kmh=kmh, duration_s=dur, highpass_hz=0.1)
    w, wd, _ = played(generate(spec, FS, seed), 1.0, 1.0)
    return w, wd


def test_saturation_flags_at_each_sensors_range() -> None:
    """Hand-worked readings with the noise set to zero: a reading beyond its range is flagged
    and held at the range, one within it is not."""
    s = load_sensors(None)
    r = s.accel_range_mps2  # 49.03325 (5 g)
    accel = np.array([0.0, r * 0.999, r * 1.001, -r * 1.001])
    defl = np.array([0.0, 0.124, 0.126, -0.126])  # pull-wire offset 0.125 m of 0..0.25 m
    tyre = np.array([0.0, 0.049, 0.051, -0.051])  # pull-rod offset 0.050 m of 0..0.10 m
    rd = read(s, FS, accel, defl, tyre, np.zeros((4, 5)))
    np.testing.assert_array_equal(rd.accel_saturated, [False, False, True, True])
    np.testing.assert_array_equal(rd.wire_saturated, [False, False, True, True])
    np.testing.assert_array_equal(rd.rod_saturated, [False, False, True, True])
    assert rd.accel_mps2[2, 2] == r and rd.accel_mps2[3, 2] == -r
    assert rd.wire_m[2] == s.wire_range_m and rd.wire_m[3] == 0.0
    assert rd.rod_m[2] == s.rod_range_m and rd.rod_m[3] == 0.0
    assert abs(rd.wire_m[1] - 0.249) <= s.wire_range_m / 2**s.wire_adc_bits / 2


def test_saturation_happens_in_a_run_exactly_where_the_reading_leaves_its_range() -> None:
    w, wd = _road()
    sen = dataclasses.replace(load_sensors(None), accel_range_mps2=1.0)  # a 0.1 g sensor
    r = simulate(
        load_vehicle(),
        load_suspension("hp_original"),
        w,
        wd,
        FS,
        load_actuator(),
        sen,
        noise_seed=3,
    )
    rd = r.sensors
    assert rd is not None
    raw = rd.accel_raw_mps2
    expected = np.any((raw < -1.0) | (raw > 1.0), axis=1)
    assert 0 < expected.sum() < expected.size
    np.testing.assert_array_equal(rd.accel_saturated, expected)
    assert np.all(np.abs(rd.accel_mps2) <= 1.0)


def _air(travel_m: float) -> SuspensionConfig:
    base = load_suspension("air_spring")
    vals = {**base.values, "travel_m": travel_m}
    return SuspensionConfig(base.name, base.type, vals, base.source, "")


def test_end_stops_engage_beyond_half_the_travel() -> None:
    """Air spring with +/-10 mm of travel on a class D road: the flag is set exactly where
    |x_u - x_s| > 10 mm and the stop holds the deflection back; with the shipped +/-100 mm of
    travel it never engages."""
    w, wd = _road()
    tight = simulate(load_vehicle(), _air(0.020), w, wd, FS, load_actuator())
    c = tight.x_u - tight.x_s
    assert tight.end_stop.sum() > 100
    np.testing.assert_array_equal(tight.end_stop, np.abs(c) > 0.010)
    free = simulate(load_vehicle(), load_suspension("air_spring"), w, wd, FS, load_actuator())
    assert not free.end_stop.any() and np.max(np.abs(free.deflection_m)) > 0.010
    # the stop holds the deflection back against the free run's
    assert np.max(np.abs(c)) < np.max(np.abs(free.deflection_m))


def test_tyre_lift_off_when_the_road_drops_away() -> None:
    """The ideal actuator drops 60 mm in 10 ms (6 m/s): the wheel cannot follow, the tyre
    force is held at minus the static load (it cannot pull), and the flag says so."""
    veh = load_vehicle()
    n = 3000
    t = np.arange(n) / FS
    w = np.where(t < 1.0, 0.0, -0.06 * np.clip((t - 1.0) / 0.01, 0.0, 1.0))
    wd = np.gradient(w, 1 / FS)
    r = simulate(veh, load_suspension("hp_original"), w, wd, FS, load_actuator(mode="ideal"))
    static = (veh.sprung_mass_kg + veh.unsprung_mass_kg) * veh.gravity_mps2
    assert r.lift_off[1005:1015].any() and not r.lift_off[:1000].any()
    np.testing.assert_array_equal(r.f_tyre_n[r.lift_off], -static)
    assert np.all(r.f_tyre_n >= -static)


@pytest.mark.parametrize("limit_n", [30_000.0, 60_000.0])
def test_actuator_force_limit_holds(limit_n: float) -> None:
    """A 30 Hz, +/-20 mm setpoint demands over 80 kN of the servo actuator (84 kN: platen,
    tyre and the 26.5 kN static load): with a lower limit the force never exceeds it and
    reaches it; the shipped 100 kN is not reached."""
    n = 4000
    t = np.arange(n) / FS
    ramp = np.clip(t / 0.5, 0.0, 1.0)
    w = 0.020 * ramp * np.sin(2 * np.pi * 30 * t)
    wd = np.gradient(w, 1 / FS)
    veh, hp = load_vehicle(), load_suspension("hp_original")
    free = simulate(veh, hp, w, wd, FS, load_actuator())
    assert np.max(np.abs(free.f_act_n)) > 80_000.0
    assert np.max(np.abs(free.f_act_n)) <= 100_000.0 * (1 + 1e-12)
    act = dataclasses.replace(load_actuator(), force_limit_n=limit_n)
    held = simulate(veh, hp, w, wd, FS, act)
    assert np.max(np.abs(held.f_act_n)) <= limit_n * (1 + 1e-12)
    assert np.max(np.abs(held.f_act_n)) == pytest.approx(limit_n, rel=1e-9)
