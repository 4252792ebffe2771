"""Physics core: Eqs. 3 and 4 at hand-computed points, statics, convergence, the paper's result."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vbench_core.playback import played
from vbench_core.road import generate, make_spec
from vbench_physics import hydropneumatic
from vbench_physics.kernel import hp_strut, layout, quarter_car, runs
from vbench_physics.model import simulate, simulate_batch
from vbench_physics.suspension import load_suspension, shipped
from vbench_physics.vehicle import load_actuator, load_vehicle

G = 9.80665
CAMPAIGN_KMH = 15.0
PAPER_KMH = 40.0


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
    kn = (hp_strut.hp_force(p, x + h, 0.0, 0.0) - hp_strut.hp_force(p, x - h, 0.0, 0.0)) / (2 * h)
    # the orifices add nothing at zero velocity; the gas term is Eq. 3
    assert kn == pytest.approx(k50, rel=1e-5)
    # the static force carries the load exactly
    assert hp_strut.hp_force(p, 0.0, 0.0, 0.0) == pytest.approx(2400 * G, rel=1e-12)


def test_air_spring_stiffness_bounds() -> None:
    """Closed orifice: k = n p A_e^2 / V_m; slow (chambers equal): k = n p A_e^2 / (V_m + V_a)."""
    veh = load_vehicle()
    cfg = load_suspension("air_spring")
    _, p, z = cfg.bind(veh)
    ae = 2400 * G / 0.518e6
    pabs = 0.518e6 + 101_325
    h = 1e-6

    def force(c: float, m1: float, m2: float) -> float:
        return quarter_car.suspension(layout.AIR_SPRING, p, 0.0, 0.0, c, 0.0, m1, m2)[0][0]

    k_closed = (force(h, z[0], z[1]) - force(-h, z[0], z[1])) / (2 * h)
    assert k_closed == pytest.approx(1.4 * pabs * ae**2 / 19.1e-3, rel=1e-5)
    assert force(0.0, z[0], z[1]) == pytest.approx(0.0, abs=1e-6)
    # slow: the gas has time to spread over both chambers at one density (total mass kept)
    vm, va, rho_s = 19.1e-3, 19.1e-3, p[layout.A_RHOS]

    def slow(c: float) -> float:
        rho = rho_s * (vm + va) / (vm + va - ae * c)
        return force(c, rho * (vm - ae * c), rho * va)

    k_slow = (slow(h) - slow(-h)) / (2 * h)
    assert k_slow == pytest.approx(1.4 * pabs * ae**2 / 38.2e-3, rel=1e-5)
    assert k_slow == pytest.approx(46.9e3, rel=2e-3)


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


def test_the_papers_result_at_the_papers_speed() -> None:
    """Class D at the study's 40 km/h, same road: optimised/original RMS acceleration in
    0.70..0.90 (the study: 0.73 in simulation, 0.81 on the bench), tyre load no worse, no end
    stop on either strut and lift-off under 0.1 % of the samples; the air spring deflects more
    than either strut (and reaches its +/-100 mm end stops: its travel, not the strut's 600 mm
    stroke, is the limit)."""
    veh, act = load_vehicle(), load_actuator(None, "ideal")
    cfgs = [load_suspension(n).bind(veh) for n in ("hp_original", "hp_optimised", "air_spring")]
    for seed in (1, 2, 3):
        w, wd = _road(PAPER_KMH, 1000, seed)
        m = simulate_batch(veh, cfgs, w, wd, 1000, act, (7000, 202_000))
        ratio = m.rms_accel_mps2[1] / m.rms_accel_mps2[0]
        print(
            f"seed {seed}: accel ratio {ratio:.3f}, tyre ratio "
            f"{m.rms_tire_load_n[1] / m.rms_tire_load_n[0]:.3f}"
        )
        assert 0.70 <= ratio <= 0.90
        assert m.rms_tire_load_n[1] <= m.rms_tire_load_n[0]
        assert m.rms_deflection_m[2] > m.rms_deflection_m[0]
        assert m.rms_deflection_m[2] > m.rms_deflection_m[1]
        # the original strut's wheel leaves the ground for a few ms now and then at 40 km/h
        assert np.all(m.end_stop_samples[:2] == 0) and np.all(m.lift_off_samples[:2] < 200)


def test_jacking_settles_without_levelling() -> None:
    """Rebound damping about twice the compression damping pumps the strut down to a steady
    offset, far inside the +/-300 mm stroke: no levelling is needed during a run (height valve
    8 stays closed). physics doc: -18.3 mm mean over the 200 s run (hp_original, D, 15 km/h, seed
    1); the bounds here are that figure +/- 25 % (a regression guard), and no drift between the
    last two 50 s blocks beyond 4 mm. The levelling option, when set, removes most of it."""
    veh, act = load_vehicle(), load_actuator()
    w, wd = _road(CAMPAIGN_KMH, 1000)
    cfg = load_suspension("hp_original")
    assert cfg.values["levelling_time_constant_s"] == 0.0
    no_lev = simulate(veh, cfg, w, wd, 1000, act)
    d = no_lev.deflection_m
    mean = float(np.mean(d[7000:202_000]))
    late = [float(np.mean(d[i : i + 50_000])) for i in (102_000, 152_000)]
    print(f"mean deflection {mean * 1e3:.1f} mm; last 50 s blocks {np.round(late, 4)} m")
    assert -0.0229 < mean < -0.0137
    assert abs(late[1] - late[0]) < 0.004
    vals = dict(cfg.values, levelling_time_constant_s=20.0)
    with_lev = simulate(veh, type(cfg)("x", cfg.type, vals, "x", ""), w, wd, 1000, act)
    assert abs(np.mean(with_lev.deflection_m[100_000:202_000])) < 0.3 * abs(np.mean(late))


def test_every_kernel_entry_point_compiles_once_whatever_the_callers_arrays() -> None:
    """Read-only (a bag's), strided and float32 setpoints reach the kernel as one array type:
    numba compiles a version per type, a minute or more each (a CI run compiled run_trace and
    run_metrics twice, for read-only roads). The session's warm-up compiled the first."""
    from vbench_physics.model import Bench
    from vbench_physics.sensors import load_sensors

    veh, act = load_vehicle(), load_actuator()
    base = np.zeros(400)
    ro = base[:200].copy()
    ro.setflags(write=False)
    for w in (ro, base[::2], base[:200].astype(np.float32)):
        for name in ("hp_original", "air_spring"):
            cfg = load_suspension(name)
            simulate(veh, cfg, w, w, 1000.0, act)
            simulate_batch(veh, [cfg.bind(veh)], w, w, 1000.0, act, (0, 200))
            Bench(veh, cfg, 1000.0, act, load_sensors()).step(0.0, 0.0)
    for fn in (runs.run_trace, runs.run_metrics, runs.step_once):
        assert len(fn.signatures) == 1, (fn.__name__, fn.signatures)
