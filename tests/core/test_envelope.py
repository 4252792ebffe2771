"""Envelope config validation and pre-flight."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vbench_core.envelope import (
    DEFAULT_ENVELOPE,
    G_MPS2,
    actuator_force,
    check,
    load_envelope,
    require,
)
from vbench_core.errors import ConfigError, PreflightError
from vbench_core.iso8608 import GD_N0_M3
from vbench_core.playback import played
from vbench_core.road import generate, make_spec


def test_d_at_40kmh_is_refused_with_a_fix_named() -> None:
    prof = generate(make_spec(road_class="D", speed_kmh=40, duration_s=200), 1000, 1)
    with pytest.raises(PreflightError) as exc:
        require(prof, load_envelope())
    msg = str(exc.value)
    assert "peak stroke" in msg and "exceeds +/-100 mm by" in msg and " at t=" in msg
    assert "would fit:" in msg and ("--speed-kmh" in msg or "--class" in msg)
    assert "\n" not in msg
    # every suggestion, parsed back and applied to the same road and seed, passes require()
    fixes = msg.split("; would fit: ")[1].split(", or ")
    assert len(fixes) >= 2
    for fix in fixes:
        spec = prof.spec
        if m := re.search(r"--speed-kmh ([0-9.]+)", fix):
            spec = replace(spec, speed_mps=float(m.group(1)) / 3.6)
        if m := re.search(r"--highpass-hz ([0-9.]+)", fix):
            spec = replace(spec, highpass_hz=float(m.group(1)))
        if m := re.search(r"--class ([A-H])", fix):
            spec = replace(spec, road_class=m.group(1), gd_n0_m3=GD_N0_M3[m.group(1)])
        assert spec != prof.spec, fix
        assert require(generate(spec, 1000, 1), load_envelope()).ok, fix


@pytest.mark.parametrize("method", ["spectral", "filtered"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_d_at_10kmh_with_01hz_highpass_fits(method: str, seed: int) -> None:
    spec = make_spec(road_class="D", speed_kmh=10, duration_s=200, method=method, highpass_hz=0.1)
    res = require(generate(spec, 1000, seed), load_envelope())
    assert res.ok and res.peak_stroke_m < 0.1


def test_peaks_are_those_of_the_played_profile() -> None:
    """The peaks are those of the whole played schedule (ramps included), exactly, and at the
    played time of their sample."""
    spec = make_spec(road_class="C", speed_kmh=10, duration_s=50)
    prof = generate(spec, 1000, 1)
    res = check(prof, load_envelope(), 1.0, 1.0)
    w, wd, _ = played(prof, 1.0, 1.0)
    assert res.peak_stroke_m == np.max(np.abs(w))
    assert res.peak_velocity_mps == np.max(np.abs(wd))
    assert res.peak_stroke_t_s == int(np.argmax(np.abs(w))) / 1000
    assert res.peak_velocity_t_s == int(np.argmax(np.abs(wd))) / 1000
    assert res.peak_accel_mps2 == np.max(np.abs(np.gradient(wd, 1e-3)))


def test_force_model_against_a_time_domain_integration() -> None:
    """The frequency-domain quarter-car force equals a direct ODE integration (solve_ivp)."""
    env = load_envelope()
    fs, n = 1000, 20_000
    t = np.arange(n) / fs
    # a smooth pulse that starts and ends at rest
    w = 0.02 * np.exp(-(((t - 8.0) / 0.4) ** 2)) * np.sin(2 * np.pi * 1.5 * t)
    wd = np.gradient(w, 1 / fs)
    ms, mu, mp = env.sprung_mass_kg, env.unsprung_mass_kg, env.platen_mass_kg
    ks, cs = env.nominal_suspension_stiffness_n_per_m, env.nominal_suspension_damping_n_s_per_m
    kt, ct = env.tyre_stiffness_n_per_m, env.tyre_damping_n_s_per_m

    def rhs(ti: float, y: np.ndarray) -> list[float]:
        xs, vs, xu, vu = y
        wi, wdi = np.interp(ti, t, w), np.interp(ti, t, wd)
        fsus = ks * (xs - xu) + cs * (vs - vu)
        ftyre = kt * (wi - xu) + ct * (wdi - vu)
        return [vs, -fsus / ms, vu, (fsus + ftyre) / mu]

    sol = solve_ivp(rhs, (0, t[-1]), [0, 0, 0, 0], t_eval=t, max_step=1e-3, rtol=1e-8, atol=1e-10)
    xu, vu = sol.y[2], sol.y[3]
    wdd = np.gradient(wd, 1 / fs)
    f_ref = (ms + mu + mp) * G_MPS2 + mp * wdd + kt * (w - xu) + ct * (wd - vu)
    f = actuator_force(w, fs, env)
    assert np.max(np.abs(f - f_ref)) < 0.01 * np.max(np.abs(f_ref - f_ref[0]))
    assert f[0] == pytest.approx((ms + mu + mp) * G_MPS2, rel=1e-3)


def _write(tmp: Path, text: str) -> Path:
    p = tmp / "env.yaml"
    p.write_text(text)
    return p


def test_envelope_errors_name_file_and_key(tmp_path: Path) -> None:
    base = DEFAULT_ENVELOPE.read_text()
    with pytest.raises(ConfigError, match="not found"):
        load_envelope(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="YAML syntax error"):
        load_envelope(_write(tmp_path, "stroke_m: [0.1\n"))
    with pytest.raises(ConfigError, match="missing key 'force_n'"):
        load_envelope(_write(tmp_path, base.replace("force_n:", "#force_n:")))
    with pytest.raises(ConfigError, match="'stroke_m' = 5 is outside"):
        load_envelope(_write(tmp_path, base.replace("stroke_m: 0.100", "stroke_m: 5")))
    with pytest.raises(ConfigError, match="unknown key 'strok_m'"):
        load_envelope(_write(tmp_path, base + "strok_m: 0.1\n"))
    with pytest.raises(ConfigError, match="must be a finite number"):
        load_envelope(_write(tmp_path, base.replace("stroke_m: 0.100", "stroke_m: .nan")))
    with pytest.raises(ConfigError, match="expected a mapping"):
        load_envelope(_write(tmp_path, "- 1\n- 2\n"))
