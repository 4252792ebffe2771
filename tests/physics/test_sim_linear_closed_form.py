"""The simulator against closed forms: a linear quarter-car on a road of known spectrum."""

from __future__ import annotations

import numpy as np
import pytest

from vbench_core.road import generate, make_spec
from vbench_physics.model import simulate
from vbench_physics.suspension import SuspensionConfig
from vbench_physics.vehicle import Actuator, load_actuator, load_vehicle

FS = 1000


def _linear(k: float, c: float) -> SuspensionConfig:
    vals = {"type": "linear", "stiffness_n_per_m": k, "damping_n_s_per_m": c}
    return SuspensionConfig("lin", "linear", vals, "<test>", "")


def _closed_form(veh, k: float, c: float, act: Actuator, f: np.ndarray) -> tuple[np.ndarray, ...]:
    """|H|^2 from actuator setpoint to a_s, deflection x_s - x_u and tyre force (per Hz line)."""
    s = 2j * np.pi * f
    ms, mu = veh.sprung_mass_kg, veh.unsprung_mass_kg
    kt, ct = veh.tyre_stiffness_n_per_m, veh.tyre_damping_n_s_per_m
    if act.mode == "ideal":
        ha = np.ones_like(s)
    else:
        wa = 2 * np.pi * act.bandwidth_hz
        ha = wa**2 / (s**2 + 2 * act.damping_ratio * wa * s + wa**2)
    zs, zt = k + c * s, kt + ct * s
    a11, a12, a22 = ms * s**2 + zs, -zs, mu * s**2 + zs + zt
    det = a11 * a22 - a12 * a12
    xs = (-a12 * zt * ha) / det
    xu = (a11 * zt * ha) / det
    return np.abs(s**2 * xs) ** 2, np.abs(xs - xu) ** 2, np.abs(zt * (ha - xu)) ** 2


@pytest.mark.parametrize(("k", "c"), [(26_000.0, 8_000.0), (90_000.0, 3_000.0)])
@pytest.mark.parametrize("mode", ["servo", "ideal"])
def test_rms_matches_the_analytic_integral(k: float, c: float, mode: str) -> None:
    """Periodic spectral road, steady state: RMS^2 = sum over lines of |H(f)|^2 P(f)."""
    veh = load_vehicle()
    act = load_actuator(mode=mode)
    spec = make_spec(road_class="D", speed_kmh=15, duration_s=100, highpass_hz=0.1)
    prof = generate(spec, FS, 3)
    n = prof.n_samples
    # two periods: the first lets the start transient die out; the second is steady state
    w, wd = np.tile(prof.w_m, 2), np.tile(prof.w_dot_mps, 2)
    r = simulate(veh, _linear(k, c), w, wd, FS, act)
    second = slice(n, 2 * n)
    # the road's own line spectrum (variance per line), read from the record itself
    x = np.fft.rfft(prof.w_m)
    p = 2 * np.abs(x) ** 2 / n**2
    p[0] = 0.0
    f = np.fft.rfftfreq(n, 1 / FS)
    h_a, h_d, h_f = _closed_form(veh, k, c, act, f)
    for sim, h in (
        (r.a_s[second], h_a),
        (r.deflection_m[second], h_d),
        (r.f_tyre_n[second], h_f),
    ):
        # the figure in docs/physics.md: within 0.2 % for all three indicators
        assert np.std(sim) == pytest.approx(np.sqrt(np.sum(h * p)), rel=2e-3)
