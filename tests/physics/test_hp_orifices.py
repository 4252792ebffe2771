"""Steady flow through the strut's orifices, against numbers worked by hand in the docstrings.

Orifices 6 and 7 of Table 1: d = 3 mm, L = 20 mm, oil rho = 870 kg/m^3, mu = 0.040 Pa s,
K = 1.5. A = pi d^2 / 4 = 7.0686e-6 m^2, L/d = 6.667, Re = rho v d / mu = 65.25 v (v in m/s).
``dp = (f L/d + K) rho v^2 / 2`` with Darcy f = 64/Re (Re <= 2300), Blasius 0.3164 Re^-0.25
(Re >= 4000), linear in Re between (f(2300) = 0.027826, f(4000) = 0.039785).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from vbench_core.playback import played
from vbench_core.road import generate, make_spec
from vbench_physics import hydropneumatic
from vbench_physics.kernel import air_chambers, hp_strut, layout
from vbench_physics.model import simulate
from vbench_physics.suspension import SuspensionConfig, load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle

RHO, MU, L, D, K = 870.0, 0.040, 0.020, 0.003, 1.5
A = math.pi * D * D / 4
CQ = 0.82
G = 9.80665


@pytest.fixture(scope="module")
def p() -> np.ndarray:
    return load_suspension("hp_original").bind(load_vehicle())[1]


def test_laminar_flow_is_hagen_poiseuille_plus_the_entry_and_exit_loss(p: np.ndarray) -> None:
    """Q = 1e-6 m^3/s: v = 0.14147 m/s, Re = 9.23 (laminar). Friction 128 mu L Q / (pi d^4)
    = 1.024e-7 / 2.5447e-10 = 402.40 Pa; minor 1.5 x 435 x 0.020014 = 13.06 Pa; 415.47 Pa."""
    q = 1e-6
    assert 128 * MU * L * q / (math.pi * D**4) == pytest.approx(402.40, rel=1e-4)
    assert hp_strut.slender_dp(p, q) == pytest.approx(415.47, rel=1e-4)


def test_turbulent_flow_uses_blasius_friction(p: np.ndarray) -> None:
    """Q = 5.4165e-4 m^3/s: v = 76.628 m/s, Re = 5000.0; f = 0.3164 / 5000^0.25 = 0.037627;
    (0.037627 x 6.667 + 1.5) x 435 x 5871.8 = 1.7508 x 2.5542e6 = 4.4721 MPa. The laminar
    friction term alone would give 0.6988 MPa (Re = 5000 is far outside its range)."""
    q = 5.4165e-4
    assert hp_strut.slender_dp(p, q) == pytest.approx(4.4721e6, rel=1e-4)
    assert 128 * MU * L * q / (math.pi * D**4) == pytest.approx(0.21797e6, rel=1e-3)


def test_transitional_flow_interpolates_the_friction_factor(p: np.ndarray) -> None:
    """Re = 3000 (Q = 3.2499e-4 m^3/s, v = 45.977 m/s): f = 0.027826 + 700 x 7.0348e-6
    = 0.032750; (0.032750 x 6.667 + 1.5) x 435 x 2113.9 = 1.7183 x 9.1955e5 = 1.5801 MPa."""
    q = 3000 * math.pi * D * MU / (4 * RHO)
    assert hp_strut.slender_dp(p, q) == pytest.approx(1.5801e6, rel=1e-4)


def test_no_law_falls_below_the_jets_dynamic_pressure(p: np.ndarray) -> None:
    """At every flow, every orifice drops at least rho v^2 / 2 of its own jet; the pressure drop
    is continuous through the regime bounds and increasing in the flow."""
    az = math.pi * 0.003**2 / 4
    qs = np.geomspace(1e-9, 2e-3, 4001)
    dp6 = np.array([hp_strut.slender_dp(p, q) for q in qs])
    assert np.all(dp6 >= 0.5 * RHO * (qs / A) ** 2)
    assert np.all(np.diff(dp6) > 0)
    for re in (2300.0, 4000.0):
        q = re * math.pi * D * MU / (4 * RHO)
        lo, hi = hp_strut.slender_dp(p, q * (1 - 1e-9)), hp_strut.slender_dp(p, q * (1 + 1e-9))
        assert hi == pytest.approx(lo, rel=1e-6)
    dp4 = np.array([hp_strut.hp_orifice_dp(p, -q)[0] for q in qs])  # extension: orifice 4 alone
    assert np.all(-dp4 >= 0.5 * RHO * (qs / az) ** 2)
    assert -dp4[-1] == pytest.approx(RHO / 2 * (qs[-1] / (CQ * az)) ** 2, rel=1e-12)


def test_compression_splits_the_flow_between_orifices_4_and_6(p: np.ndarray) -> None:
    """Compression at 0.1 m/s: Q = A_2 v = 3.1173e-4 m^3/s shared by orifice 4 (rho Q4^2 /
    (2 Cq^2 Az^2)) and orifice 6 at one pressure drop, found here by an independent root."""
    a2 = math.pi * 0.063**2 / 4
    az = math.pi * 0.003**2 / 4
    q = a2 * 0.1

    def dp6(q6: float) -> float:
        v = q6 / A
        re = RHO * v * D / MU
        if re <= 2300:
            f = 64 / re if re > 0 else 0.0
        elif re >= 4000:
            f = 0.3164 * re**-0.25
        else:
            f = 64 / 2300 + (re - 2300) * (0.3164 * 4000**-0.25 - 64 / 2300) / 1700
        return (f * L / D + K) * RHO * v * v / 2

    q6 = brentq(lambda x: dp6(x) - RHO / 2 * ((q - x) / (CQ * az)) ** 2, 0.0, q, xtol=1e-16)
    dp, q6_kernel = hp_strut.hp_orifice_dp(p, q)
    assert q6_kernel == pytest.approx(q6, rel=1e-9)
    assert dp == pytest.approx(dp6(q6), rel=1e-9)
    # hole 6 carries 47.5 % of the flow (q6 = 1.4817e-4 m^3/s, v = 20.96 m/s, Re 1368)
    assert q6 == pytest.approx(1.4817e-4, rel=1e-4)
    assert RHO * (q6 / A) * D / MU == pytest.approx(1368, rel=1e-3)


def test_strut_force_at_hand_computed_points(p: np.ndarray) -> None:
    """Extension at 0.1 m/s: orifice 4 alone takes Q = 3.1173e-4 m^3/s, v4 = 44.10 m/s,
    dp = 435 (44.10 / 0.82)^2 = 1.2581 MPa on A_2 = 3.1173e-3 m^2 (3.922 kN); the annulus
    Q7 = A_1 v = 2.1551e-4 m^3/s (v7 = 30.489 m/s, Re 1989, laminar) drops 0.1024 x 2.1551e-4 /
    2.5447e-10 = 86 724 Pa of friction + 1.5 x 435 x 929.58 = 606 551 Pa of entry and exit loss,
    0.69328 MPa on A_1 = 2.1551e-3 m^2 (1.494 kN): 5.416 kN of damping in extension."""
    static = 2400 * G
    a2 = math.pi * 0.063**2 / 4
    a1 = a2 - math.pi * 0.035**2 / 4
    f_ext = hp_strut.hp_force(p, 0.0, -0.1, 0.0) - static
    q7 = a1 * 0.1
    dp7 = 128 * MU * L * q7 / (math.pi * D**4) + K * RHO / 2 * (q7 / A) ** 2
    assert RHO * (q7 / A) * D / MU == pytest.approx(1989, rel=1e-3)
    assert dp7 == pytest.approx(0.69328e6, rel=1e-3)
    dp4 = RHO / 2 * (a2 * 0.1 / (CQ * math.pi * 0.003**2 / 4)) ** 2
    assert dp4 == pytest.approx(1.2581e6, rel=1e-3)
    assert f_ext == pytest.approx(-(a2 * dp4 + a1 * dp7), rel=1e-9)
    assert f_ext == pytest.approx(-5.416e3, rel=1e-3)
    # compression is softer (check valve 5 opens orifice 6) but of the same order: rebound /
    # compression about 2:1, as in a usual damper (the pure laminar reading gave about 10:1)
    f_comp = hp_strut.hp_force(p, 0.0, 0.1, 0.0) - static
    assert 1.5 < -f_ext / f_comp < 3.0


def test_reynolds_number_at_the_demo_roads_rms_strut_speed() -> None:
    """hp_original on class D at 40 km/h (the campaign road): the RMS strut speed, and the flow
    regime of orifices 6 and 7 there: near the end of the laminar range at the RMS speed,
    turbulent (Re > 4000, where the pure Hagen-Poiseuille law of the paper's Eq. 4 is far out of
    its range) at the peaks; the law used stays inside Blasius' range on the whole run."""
    veh = load_vehicle()
    cfg = load_suspension("hp_original")
    spec = make_spec(road_class="D", speed_kmh=40.0, duration_s=60.0, highpass_hz=0.1)
    w, wd, _ = played(generate(spec, 1000, 1), 2.0, 2.0)
    r = simulate(veh, cfg, w, wd, 1000.0, load_actuator(None, "ideal"))
    rate = np.gradient(r.deflection_m, 1e-3)[7000:62000]
    v_rms = float(np.sqrt(np.mean(rate**2)))
    _, p, _ = cfg.bind(veh)
    a2 = math.pi * 0.063**2 / 4
    a1 = a2 - math.pi * 0.035**2 / 4
    _, q6 = hp_strut.hp_orifice_dp(p, a2 * v_rms)
    re6 = RHO * (q6 / A) * D / MU
    re7 = RHO * (a1 * v_rms / A) * D / MU
    print(f"RMS strut speed {v_rms:.3f} m/s: Re orifice 6 {re6:.0f}, orifice 7 {re7:.0f}")
    assert 0.05 < v_rms < 0.5
    assert 1000 < max(re6, re7) < 4000
    re_max = float(r.aux[:, layout.AUX_REG].max())
    print(f"largest Reynolds number on the run {re_max:.0f}")
    assert 4000 < re_max < hydropneumatic.RE_VALID_MAX


def test_air_orifice_is_compressible_and_chokes() -> None:
    """Saint-Venant-Wantzel with Cd: at a ratio r = 0.9 the factor Y^2 = 3.5 (0.9^1.4286 -
    0.9^1.7143) / 0.1 = 3.5 x (0.860264 - 0.834755) / 0.1 = 0.8929; below 0.5283 the flow is
    choked (no further rise as the downstream pressure falls); at r -> 1 it is the
    incompressible law."""
    veh = load_vehicle()
    cfg = load_suspension("air_spring")
    _, p, z = cfg.bind(veh)
    r, k = 0.9, 1.4
    y2 = k / (k - 1) * (r ** (2 / k) - r ** ((k + 1) / k)) / (1 - r)
    assert y2 == pytest.approx(0.8929, rel=1e-3)
    rho_s = p[layout.A_RHOS]

    def flow(m2_scale: float) -> tuple[float, float]:
        return air_chambers.air_orifice_flow(p, 0.0, z[0], z[1] * m2_scale)

    # auxiliary chamber density scaled so that p2 / p1 = r (polytropic: rho ~ p^(1/n))
    mdot, ratio = flow(r ** (1 / 1.4))
    assert ratio == pytest.approx(r, rel=1e-12)
    ps = p[layout.A_PS]
    dp = ps * (1 - r)
    incompressible = p[layout.A_KO] * math.sqrt(2 * rho_s) * dp / (dp * dp + 50.0**2) ** 0.25
    assert mdot == pytest.approx(incompressible * math.sqrt(y2), rel=1e-9)
    choked = [flow(x ** (1 / 1.4))[0] for x in (0.5, 0.3, 0.1)]
    assert choked[0] == pytest.approx(choked[1], rel=1e-6)
    assert choked[1] == pytest.approx(choked[2], rel=1e-6)
    small = flow((1 - 1e-4) ** (1 / 1.4))[0]
    dps = ps * 1e-4
    inc = p[layout.A_KO] * math.sqrt(2 * rho_s) * dps / (dps * dps + 50.0**2) ** 0.25
    assert small == pytest.approx(inc, rel=1e-3)


def test_turbulent_blasius_coefficient_is_consistent() -> None:
    """The packed Blasius coefficient equals 0.3164 Re^-0.25 (L/d) rho v^2 / 2 at one flow."""
    v = load_suspension("hp_original").values
    c = hydropneumatic.slender_coefficients(v)
    q = 1e-3
    vel = q / A
    re = RHO * vel * D / MU
    assert c["turb"] * q**1.75 == pytest.approx(
        0.3164 * re**-0.25 * (L / D) * RHO * vel**2 / 2, rel=1e-12
    )
    assert c["re"] * q == pytest.approx(re, rel=1e-12)


def test_two_orifice_variant_has_no_orifice_6(p: np.ndarray) -> None:
    """Fig. 9's traditional circuit (no check valve 5, no orifice 6): compression drop is
    orifice 4's alone."""
    p2 = p.copy()
    p2[layout.H_O6] = 0.0
    q = 2e-4
    assert hp_strut.hp_orifice_dp(p2, q)[0] == pytest.approx(p[layout.H_K4] * q * q, rel=1e-12)
    assert hp_strut.hp_orifice_dp(p, q)[0] < hp_strut.hp_orifice_dp(p2, q)[0]


def test_minor_loss_coefficient_is_a_key() -> None:
    base = load_suspension("hp_original")
    vals = dict(base.values, orifice_minor_loss_coefficient=2.0)
    _, p2, _ = SuspensionConfig("k2", base.type, vals, "x", "").bind(load_vehicle())
    q = 1e-6
    v = q / A
    lam = 128 * MU * L * q / (math.pi * D**4)
    assert hp_strut.slender_dp(p2, q) == pytest.approx(lam + 2.0 * RHO * v * v / 2, rel=1e-12)
