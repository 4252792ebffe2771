"""Physics core: Eqs. 3 and 4 at hand-computed points, statics, convergence, the paper's result."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from bench_nodes.playback import played
from bench_nodes.road import generate, make_spec
from sim_nodes import hydropneumatic, kernel
from sim_nodes.model import simulate, simulate_batch
from sim_nodes.suspension import load_suspension, shipped
from sim_nodes.vehicle import load_actuator, load_vehicle

G = 9.80665
CAMPAIGN_KMH = 15.0


def test_shipped_suspensions() -> None:
    assert set(shipped()) >= {"air_spring", "hp_original", "hp_optimised", "linear"}
    for name in shipped():
        assert "Table" in load_suspension(name).source_text or name == "linear"


def test_eq3_gas_spring_at_hand_computed_points() -> None:
    """Table 1 strut: rod 35 mm -> A_r = 9.6211e-4 m^2; static P_s = 2400 g / A_r + p_atm
    = 24.563 MPa; V_s = 2.5 L x 12 / 24.563 = 1.2213 L; k(0) = 1.4 P_s A_r^2 / V_s = 26.05 kN/m."""
    veh = load_vehicle()
    cfg = load_suspension("hp_original")
    ar = math.pi * 0.035**2 / 4
    assert ar == pytest.approx(9.6211e-4, rel=1e-4)
    ps = 2400 * G / ar + 101_325
    assert ps == pytest.approx(24.563e6, rel=1e-4)
    vs = 2.5e-3 * 12e6 / ps
    assert vs == pytest.approx(1.2213e-3, rel=1e-4)
    k0 = 1.4 * ps * ar**2 / vs
    assert k0 == pytest.approx(26.05e3, rel=1e-3)
    assert hydropneumatic.stiffness_eq3(cfg.values, veh, 0.0) == pytest.approx(k0, rel=1e-9)
    # at 50 mm compression Eq. 3 by hand, and the kernel's gas force differentiated numerically
    x = 0.05
    k50 = 1.4 * ps * vs**1.4 * ar**2 / (vs - ar * x) ** 2.4
    assert hydropneumatic.stiffness_eq3(cfg.values, veh, x) == pytest.approx(k50, rel=1e-9)
    _, p, _ = cfg.bind(veh)
    h = 1e-6
    kn = (kernel.hp_force(p, x + h, 0.0, 0.0) - kernel.hp_force(p, x - h, 0.0, 0.0)) / (2 * h)
    # the laminar orifice 7 adds nothing at zero velocity; the gas term is Eq. 3
    assert kn == pytest.approx(k50, rel=1e-5)
    # the static force carries the load exactly
    assert kernel.hp_force(p, 0.0, 0.0, 0.0) == pytest.approx(2400 * G, rel=1e-12)


def test_eq4_damping_at_hand_computed_points() -> None:
    """Extension 0.1 m/s, orifice 4 only: dp = rho/2 (A2 v / (Cq Az))^2; compression splits the
    flow between orifices 4 (turbulent) and 6 (laminar), solved here by an independent root."""
    veh = load_vehicle()
    cfg = load_suspension("hp_original")
    _, p, _ = cfg.bind(veh)
    rho, cq, mu, length = 870.0, 0.82, 0.040, 0.020
    a2 = math.pi * 0.063**2 / 4
    a1 = a2 - math.pi * 0.035**2 / 4
    az = math.pi * 0.003**2 / 4
    g_lam = math.pi * 0.003**4 / (128 * mu * length)
    static = 2400 * G
    v = 0.1
    dp_ext = rho / 2 * (a2 * v / (cq * az)) ** 2
    f_ext = -(a2 * dp_ext + a1 * a1 * v / g_lam)
    assert f_ext == pytest.approx(-4.107e3, rel=1e-3)  # by hand: 3.920 kN + 0.187 kN
    assert kernel.hp_force(p, 0.0, -v, 0.0) - static == pytest.approx(f_ext, rel=1e-9)
    q = a2 * v

    def balance(dp: float) -> float:
        return cq * az * math.sqrt(2 * dp / rho) + g_lam * dp - q

    dp_c = brentq(balance, 0.0, 1e8, xtol=1e-9)
    f_comp = a2 * dp_c + a1 * a1 * v / g_lam
    assert kernel.hp_force(p, 0.0, v, 0.0) - static == pytest.approx(f_comp, rel=1e-9)
    # check valve 5: compression is softer than extension
    assert f_comp < 0.2 * -f_ext


def test_air_spring_stiffness_bounds() -> None:
    """Closed orifice: k = n p A_e^2 / V_m; slow (chambers equal): k = n p A_e^2 / (V_m + V_a)."""
    veh = load_vehicle()
    cfg = load_suspension("air_spring")
    _, p, z = cfg.bind(veh)
    ae = 2400 * G / 0.518e6
    pabs = 0.518e6 + 101_325
    h = 1e-6

    def force(c: float, m1: float, m2: float) -> float:
        return kernel.suspension(kernel.AIR_SPRING, p, 0.0, 0.0, c, 0.0, m1, m2)[0]

    k_closed = (force(h, z[0], z[1]) - force(-h, z[0], z[1])) / (2 * h)
    assert k_closed == pytest.approx(1.4 * pabs * ae**2 / 19.1e-3, rel=1e-5)
    assert force(0.0, z[0], z[1]) == pytest.approx(0.0, abs=1e-6)
    assert 1.4 * pabs * ae**2 / 38.2e-3 == pytest.approx(46.9e3, rel=2e-3)


@pytest.mark.parametrize("name", ["linear", "hp_original", "hp_optimised", "air_spring"])
def test_statics_no_drift_over_200s(name: str) -> None:
    veh = load_vehicle()
    n = 200_000
    r = simulate(veh, load_suspension(name), np.zeros(n), np.zeros(n), 1000, load_actuator())
    for x in (r.x_s, r.x_u, r.x_a):
        assert np.max(np.abs(x)) < 1e-4


def _road(kmh: float, fs: int, seed: int = 1, duration: float = 200.0):
    spec = make_spec(road_class="D", speed_kmh=kmh, duration_s=duration, highpass_hz=0.1)
    w, wd, _ = played(generate(spec, fs, seed), 2.0, 2.0)
    return w, wd


@pytest.mark.parametrize("name", ["linear", "hp_original", "hp_optimised", "air_spring"])
def test_halving_the_step_changes_rms_by_under_1_percent(name: str) -> None:
    veh, act = load_vehicle(), load_actuator()
    cfg = load_suspension(name).bind(veh)
    out = []
    for fs in (1000, 2000):
        w, wd = _road(CAMPAIGN_KMH, fs)
        m = simulate_batch(veh, [cfg], w, wd, fs, act, (7 * fs, 202 * fs))
        out.append((m.rms_accel_mps2[0], m.rms_deflection_m[0], m.rms_tire_load_n[0]))
    for a, b in zip(out[0], out[1], strict=True):
        assert a == pytest.approx(b, rel=0.01)


def test_the_papers_result_at_the_campaign_speed() -> None:
    """Class D, same road: optimised/original RMS acceleration in 0.68..0.78 (paper: 0.73 in
    simulation, 0.81 on the bench), tyre load no worse than 1.05x, air spring deflects more."""
    veh, act = load_vehicle(), load_actuator()
    cfgs = [load_suspension(n).bind(veh) for n in ("hp_original", "hp_optimised", "air_spring")]
    for seed in (1, 2, 3):
        w, wd = _road(CAMPAIGN_KMH, 1000, seed)
        m = simulate_batch(veh, cfgs, w, wd, 1000, act, (7000, 202_000))
        ratio = m.rms_accel_mps2[1] / m.rms_accel_mps2[0]
        print(
            f"seed {seed}: accel ratio {ratio:.3f}, tyre ratio "
            f"{m.rms_tire_load_n[1] / m.rms_tire_load_n[0]:.3f}"
        )
        assert 0.68 <= ratio <= 0.78
        assert m.rms_tire_load_n[1] <= 1.05 * m.rms_tire_load_n[0]
        assert m.rms_deflection_m[2] > m.rms_deflection_m[0]
        assert m.rms_deflection_m[2] > m.rms_deflection_m[1]
        # jacking held by the levelling valve: far inside the +/-300 mm stroke
        assert np.all(m.end_stop_samples == 0) and np.all(m.lift_off_samples == 0)


def test_levelling_holds_ride_height_against_jacking() -> None:
    veh, act = load_vehicle(), load_actuator()
    w, wd = _road(CAMPAIGN_KMH, 1000)
    cfg = load_suspension("hp_original")
    with_lev = simulate(veh, cfg, w, wd, 1000, act)
    vals = dict(cfg.values, levelling_time_constant_s=0.0)
    no_lev = simulate(veh, type(cfg)("x", cfg.type, vals, "x", ""), w, wd, 1000, act)
    sl = slice(100_000, 202_000)
    sink_with, sink_without = np.mean(with_lev.deflection_m[sl]), np.mean(no_lev.deflection_m[sl])
    print(
        f"mean deflection: with levelling {sink_with * 1e3:.1f} mm, "
        f"without {sink_without * 1e3:.1f} mm"
    )
    assert sink_without < -0.005  # asymmetric damping pumps the strut down
    assert abs(sink_with) < 0.5 * abs(sink_without)
    assert abs(sink_with) < 0.3 / 10
