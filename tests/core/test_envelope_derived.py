"""The actuator's velocity and acceleration limits, derived from its data (issue 10, section 5).

Every expected number is worked by hand here, from the data the envelope YAML cites:
supply 21 MPa (MTS Series 201), a 90 gpm servo valve rated at 1000 psi drop (MTS Series 244
ports, Moog's rating convention), the paper's 100 kN dynamic force, Table 1 masses and the
100 kg platen.
"""

from __future__ import annotations

import math
import re
import shlex
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from vbench_core.envelope import (
    DEFAULT_ENVELOPE,
    check,
    derive_limits,
    load_envelope,
    suggest,
    valve_force_n,
    valve_margin,
)
from vbench_core.errors import ConfigError
from vbench_core.road import generate, make_spec

GPM_M3_PER_S = 3.785411784e-3 / 60.0  # US gallon per minute
PSI_PA = 6894.757293168
G = 9.80665

# Hand calculation (the YAML's comments):
#   A      = 100e3 / (2/3 * 21e6)                     = 7.142857e-3 m^2
#   F_st   = A * 21e6                                 = 150 000 N
#   Q_R    = 90 * 3.785411784e-3 / 60                 = 5.678118e-3 m^3/s
#   v_nl   = Q_R * sqrt(21e6 / 6.894757e6) / A
#          = 5.678118e-3 * 1.745216 / 7.142857e-3     = 1.387339 m/s
#   v_rate = v_nl / sqrt(3)                           = 0.800981 m/s
#   a      = (100e3 - 2800 * 9.80665) / 100           = 725.4138 m/s^2
HAND = {
    "area": 7.142857e-3,
    "stall": 150_000.0,
    "v_nl": 1.387339,
    "v_rated": 0.800981,
    "accel": 725.4138,
}


def _derived():
    return derive_limits(
        rated_force_n=100e3,
        supply_pressure_pa=21e6,
        valve_rated_flow_m3_per_s=90 * GPM_M3_PER_S,
        valve_rated_drop_pa=1000 * PSI_PA,
        moving_mass_kg=100.0,
        static_load_n=(2400 + 300 + 100) * G,
    )


def test_derived_limits_against_the_hand_calculation() -> None:
    d = _derived()
    assert d.piston_area_m2 == pytest.approx(HAND["area"], rel=1e-6)
    assert d.stall_load_n == pytest.approx(HAND["stall"], rel=1e-9)
    assert d.no_load_velocity_mps == pytest.approx(HAND["v_nl"], rel=1e-5)
    assert d.rated_force_velocity_mps == pytest.approx(HAND["v_rated"], rel=1e-5)
    assert d.acceleration_mps2 == pytest.approx(HAND["accel"], rel=1e-6)


def test_shipped_envelope_carries_the_derived_numbers() -> None:
    env = load_envelope()
    d = _derived()
    assert env.force_n == 100e3  # paper, section 2.6.1
    assert env.velocity_mps == pytest.approx(d.no_load_velocity_mps, abs=5e-4)
    assert env.acceleration_mps2 == pytest.approx(d.acceleration_mps2, abs=0.05)
    assert env.stall_load_n == pytest.approx(d.stall_load_n, rel=1e-9)
    # the static load of the derivation is the envelope's own masses
    total = env.sprung_mass_kg + env.unsprung_mass_kg + env.platen_mass_kg
    assert total == 2800.0 and env.platen_mass_kg == 100.0


def test_valve_force_velocity_limit_at_hand_worked_points() -> None:
    env = load_envelope()
    v = np.array([0.0, HAND["v_rated"], 1.0, -1.2, 1.2])
    f = np.array([150e3, 100e3, 50e3, 40e3, 40e3])
    m = valve_margin(v, f, env)
    v_nl = env.velocity_mps
    assert m[0] == pytest.approx(0.0, abs=1e-12)  # stall: all the supply across the piston
    assert m[1] == pytest.approx(1 - 1 / 1.5 - (HAND["v_rated"] / v_nl) ** 2, abs=1e-12)
    assert abs(m[1]) < 1e-3  # the rated 100 kN is just available at v_nl / sqrt(3)
    assert m[2] == pytest.approx(1 - 1 / 3 - (1 / v_nl) ** 2, abs=1e-12)  # 0.1469: fits
    assert m[2] == pytest.approx(0.1469, abs=1e-3)
    # moving down while the weight pushes up: the load aids the flow (+F/F_stall)
    assert m[3] == pytest.approx(1 + 40 / 150 - (1.2 / v_nl) ** 2, abs=1e-12)
    # moving up against 40 kN at 1.2 m/s: 1 - 0.2667 - 0.7482 < 0, refused
    assert m[4] == pytest.approx(1 - 40 / 150 - (1.2 / v_nl) ** 2, abs=1e-12) and m[4] < 0
    assert valve_force_n(1.2, env) == pytest.approx(150e3 * (1 - (1.2 / v_nl) ** 2), rel=1e-12)
    assert np.all(valve_margin(v, f, replace(env, stall_load_n=None)) == 1.0)


def test_paper_speed_40kmh_is_refused_by_velocity_not_by_stroke_at_02hz() -> None:
    """Class D, 40 km/h, seed 1: with a 0.2 Hz high-pass the stroke fits (93 mm), but the road's
    velocity (white in f, so no high-pass lowers it) peaks at 1.59 m/s, above the valve's
    1.387 m/s no-load velocity."""
    spec = make_spec(road_class="D", speed_kmh=40, duration_s=200, highpass_hz=0.2)
    res = check(generate(spec, 1000, 1), load_envelope())
    assert not res.ok
    assert res.peak_stroke_m < 0.1
    assert res.peak_velocity_mps == pytest.approx(1.593, abs=0.002)
    assert any(v.startswith("peak velocity 1.593 m/s") for v in res.violations)
    assert not any("stroke" in v or "force" in v.split(":")[0] for v in res.violations)


def test_the_valve_curve_refuses_what_the_separate_limits_pass() -> None:
    """34 km/h, 0.2 Hz: peak velocity 1.28 m/s < 1.387 and peak force 47 kN < 100 kN, but the
    actuator must lift 43.6 kN at 1.267 m/s, where the valve leaves 150 (1 - (1.267/1.387)^2)
    = 24.8 kN."""
    env = load_envelope()
    spec = make_spec(road_class="D", speed_kmh=34, duration_s=200, highpass_hz=0.2)
    prof = generate(spec, 1000, 1)
    res = check(prof, env)
    assert res.peak_velocity_mps < env.velocity_mps and res.peak_force_n < env.force_n
    assert len(res.violations) == 1 and res.violations[0].startswith("servo valve: 43.6 kN")
    assert check(prof, replace(env, stall_load_n=None)).ok


def test_closest_speed_to_the_paper_that_fits_is_32kmh() -> None:
    """Seed 1, class D: 32 km/h with a 0.2 Hz high-pass fits; 33 km/h does not (valve)."""
    env = load_envelope()
    ok = make_spec(road_class="D", speed_kmh=32, duration_s=200, highpass_hz=0.2)
    assert check(generate(ok, 1000, 1), env).ok
    for hp in (0.2, 0.3):
        bad = make_spec(road_class="D", speed_kmh=33, duration_s=200, highpass_hz=hp)
        res = check(generate(bad, 1000, 1), env)
        assert [v.split(":")[0] for v in res.violations] == ["servo valve"]


def test_suggestions_are_truthful() -> None:
    """Every 'would fit' for the paper's speed, applied, passes pre-flight."""
    env = load_envelope()
    spec = make_spec(road_class="D", speed_kmh=40, duration_s=200, highpass_hz=0.1)
    fixes = suggest(spec, 1000, 1, env, 2.0, 2.0)
    assert any("--speed-kmh" in f for f in fixes)
    for fix in fixes:
        flags = dict(re.findall(r"--([a-z-]+) (\S+)", " ".join(shlex.split(fix.split("(")[1]))))
        args = {"road_class": "D", "speed_kmh": 40.0, "highpass_hz": 0.1}
        if "class" in flags:
            args["road_class"] = flags["class"].rstrip(")")
        if "speed-kmh" in flags:
            args["speed_kmh"] = float(flags["speed-kmh"].rstrip(")"))
        if "highpass-hz" in flags:
            args["highpass_hz"] = float(flags["highpass-hz"].rstrip(")"))
        fixed = make_spec(duration_s=200, **args)  # type: ignore[arg-type]
        assert check(generate(fixed, 1000, 1), env).ok, fix


def test_stall_load_is_optional_and_checked(tmp_path: Path) -> None:
    base = DEFAULT_ENVELOPE.read_text()
    p = tmp_path / "env.yaml"
    p.write_text(re.sub(r"(?m)^stall_load_n:.*$", "", base))
    assert load_envelope(p).stall_load_n is None
    p.write_text(base.replace("stall_load_n: 150000.0", "stall_load_n: 90000.0"))
    with pytest.raises(ConfigError, match="stall_load_n must be at least force_n"):
        load_envelope(p)
    assert math.isinf(valve_force_n(0.5, replace(load_envelope(), stall_load_n=None)))


def test_shipped_table9_campaign_passes_preflight_and_40kmh_does_not() -> None:
    """The demo's road plays; the same road at the paper's speed is refused on velocity."""
    from vbench_core.campaign import load_campaign

    repo = Path(__file__).resolve().parents[2]
    c = load_campaign(repo / "ros_ws/campaigns/paper_table9.yaml")
    env = load_envelope()
    kw = {"road_class": c["road_class"], "duration_s": c["duration_s"], "method": c["method"]}
    spec = make_spec(speed_kmh=c["speed_kmh"], highpass_hz=c["highpass_hz"] or None, **kw)
    res = check(generate(spec, 1000, int(c["seed"])), env)
    assert res.ok, res.violations
    assert res.peak_stroke_m < 0.1 and res.peak_velocity_mps < env.velocity_mps
    paper = make_spec(speed_kmh=40.0, highpass_hz=c["highpass_hz"] or None, **kw)
    refused = check(generate(paper, 1000, int(c["seed"])), env)
    assert any(v.startswith("peak velocity") for v in refused.violations)
