"""Compiled quarter-car kernel (numba): suspension forces, actuator, tyre, Runge-Kutta stepping.

Pure numerics, no ROS, no I/O. Every entry point here is used by the batch simulator *and*
by the bench node, so the lockstep ROS run and :func:`vbench_physics.model.simulate` run the same
machine code sample for sample.

State vector ``y`` (SI units, deviations from static equilibrium, up positive):
``[x_s, v_s, x_u, v_u, x_a, v_a, z0, z1]``, sprung mass, unsprung mass, actuator platen, and
two internal states of the suspension (HP: levelling oil volume z0 in m^3; air spring: gas
masses z0, z1 in kg of the main and auxiliary chamber).

Suspension compression ``c = x_u - x_s`` (m) and its rate; the suspension force returned is the
*dynamic* part (total minus the static ``m_s g``), acting up on the sprung mass.

One step integrates ``[t_{k-1}, t_k]`` by the Bogacki-Shampine 3rd-order Runge-Kutta scheme
with first-same-as-last reuse (three derivative evaluations per sample). The actuator reference
is the setpoint interpolated linearly between samples ``k-1`` and ``k`` (first-order hold), so
the state at ``t_k`` is the bench's response to every setpoint up to and including ``k``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# suspension kinds
LINEAR, HYDROPNEUMATIC, AIR_SPRING = 0, 1, 2
N_STATE = 8
N_K = N_STATE + 1
"""Length of the FSAL derivative array: the state derivatives and the damping decay rate."""
N_PARAM = 24
N_AUX = 5

# vehicle/actuator parameter vector
V_MS, V_MU, V_KT, V_CT, V_G, V_ACT, V_WA, V_ZA, V_STROKE, V_FMAX, V_MP, V_IMS, V_IMU, V_IMP = range(
    14
)
N_VEH = 14

# linear suspension parameters
L_K, L_C = 0, 1
# hydro-pneumatic parameters (see vbench_physics.hydropneumatic.pack)
(
    H_A2,
    H_A1,
    H_AR,
    H_PS,
    H_VS,
    H_R,
    H_PATM,
    H_RHO,
    H_K4,
    H_JLAM,
    H_JTURB,
    H_JMINOR,
    H_JRE,
    H_JFRIC,
    H_CMAX,
    H_KSTOP,
    H_MSG,
    H_ITAU,
    H_RATIO,
    H_O6,
) = range(20)
# air-spring parameters
(
    A_AE,
    A_VM,
    A_VA,
    A_PS,
    A_RHOS,
    A_N,
    A_PATM,
    A_KO,
    A_PEPS,
    A_CMAX,
    A_KSTOP,
    A_MSG,
) = range(12)

# trace outputs per sample
(
    O_XS,
    O_VS,
    O_AS,
    O_XU,
    O_VU,
    O_XA,
    O_VA,
    O_FS,
    O_FT,
    O_FACT,
    O_LIFT,
    O_STOP,
    O_PMAX,
    O_PMIN,
    O_PGAS,
    O_FROD,
    O_REG,
) = range(17)
N_OUT = 17
"""Trace columns: states, forces, flags, then the auxiliaries of the suspension at the sample
(AUX_*): highest and lowest absolute chamber pressure (Pa), gas pressure (Pa), the force in the
strut's rod (N, compression positive, static included) and the flow regime figure (HP: the
largest Reynolds number of orifices 6 and 7; air spring: the downstream/upstream pressure
ratio across the orifice)."""
AUX_PMAX, AUX_PMIN, AUX_PGAS, AUX_FROD, AUX_REG = range(5)


@njit(cache=True, inline="always")
def end_stop(c: float, c_max: float, k_stop: float) -> float:
    """End-stop force (N) beyond +/- c_max of compression (a stiff linear spring)."""
    if c > c_max:
        return k_stop * (c - c_max)
    if c < -c_max:
        return k_stop * (c + c_max)
    return 0.0


# Friction factor regimes of the slender orifices (Darcy f): developed laminar below RE_LAM,
# Blasius (smooth tube, 4e3 < Re < 1e5) above RE_TURB, linear in Re between (the transitional
# range; continuous, so the pressure drop stays monotone in the flow).
RE_LAM = 2300.0
RE_TURB = 4000.0
F_LAM_END = 64.0 / RE_LAM
F_TURB_START = 0.3164 * RE_TURB**-0.25
F_SLOPE = (F_TURB_START - F_LAM_END) / (RE_TURB - RE_LAM)


@njit(cache=True, inline="always")
def hp_gas_pressure(p: np.ndarray, c: float, q: float) -> float:
    """Eq. 3's polytropic gas: absolute pressure (Pa) at strut compression c (m), levelling
    oil q (m^3)."""
    vg = p[H_VS] - p[H_AR] * c - q
    return p[H_PS] * (p[H_VS] / vg) ** p[H_R]


@njit(cache=True, inline="always")
def friction_factor(re: float) -> float:
    """Darcy friction factor of the slender orifices at Reynolds number re (see RE_LAM)."""
    if re <= RE_LAM:
        return 64.0 / re if re > 0.0 else 0.0
    if re >= RE_TURB:
        return 0.3164 / math.sqrt(math.sqrt(re))
    return F_LAM_END + (re - RE_LAM) * F_SLOPE


@njit(cache=True, inline="always")
def slender_dp(p: np.ndarray, q: float) -> float:
    """Pressure drop (Pa) of a slender orifice (6 or 7) at flow q >= 0 (m^3/s).

    ``dp = f(Re) (L/d) rho v^2 / 2 + K rho v^2 / 2``: wall friction (Hagen-Poiseuille
    ``128 mu L Q / (pi d^4)`` while laminar) plus the entry and exit loss K.
    """
    re = p[H_JRE] * q
    if re <= RE_LAM:
        fr = p[H_JLAM] * q
    elif re >= RE_TURB:
        fr = p[H_JTURB] * q * math.sqrt(q * math.sqrt(q))  # q^1.75
    else:
        fr = p[H_JFRIC] * q * q * (F_LAM_END + (re - RE_LAM) * F_SLOPE)
    return fr + p[H_JMINOR] * q * q


@njit(cache=True, inline="always")
def slender_ddp(p: np.ndarray, q: float) -> float:
    """d(slender_dp)/dq (Pa s/m^3) at q >= 0."""
    re = p[H_JRE] * q
    if re <= RE_LAM:
        d = p[H_JLAM]
    elif re >= RE_TURB:
        d = 1.75 * p[H_JTURB] * math.sqrt(q * math.sqrt(q))  # q^0.75
    else:
        f = F_LAM_END + (re - RE_LAM) * F_SLOPE
        d = p[H_JFRIC] * (2.0 * q * f + q * q * F_SLOPE * p[H_JRE])
    return d + 2.0 * p[H_JMINOR] * q


@njit(cache=True, inline="always")
def _split_closed_form(k4: float, a: float, b: float, flow: float) -> float:
    """Flow (m^3/s) through a hole with ``dp = a q + b q^2`` in parallel with orifice 4
    (``dp = k4 (Q - q)^2``): the root in [0, Q] of ``(b - k4) q^2 + (a + 2 k4 Q) q - k4 Q^2``,
    in the form that stays accurate when b is near k4."""
    disc = a * a + 4.0 * a * k4 * flow + 4.0 * b * k4 * flow * flow
    return 2.0 * k4 * flow * flow / (a + 2.0 * k4 * flow + math.sqrt(disc))


@njit(cache=True, inline="always")
def hp_orifice_dp(p: np.ndarray, flow: float) -> tuple[float, float]:
    """Pressure drop (Pa) from the rodless chamber to the accumulator, and the flow (m^3/s)
    through orifice 6, for a rodless-chamber flow ``flow`` (m^3/s, compression positive).

    Orifice 4 (sharp-edged, thick-walled): ``dp = K4 Q|Q|`` with ``K4 = rho / (2 Cq^2 Az^2)``.
    In compression check valve 5 opens and slender orifice 6 takes a share ``q6`` of the flow
    at the same pressure drop: ``slender_dp(q6) = K4 (Q - q6)^2``. While hole 6 is laminar the
    split is a quadratic's root (exact); otherwise Newton's method from the quadratic with the
    friction factor frozen at the first guess, safeguarded by bisection on ``[0, Q]`` (the
    residual is strictly increasing in q6). In extension only orifice 4 flows.
    """
    k4 = p[H_K4]
    if flow <= 0.0 or p[H_O6] == 0.0:
        return k4 * flow * abs(flow), 0.0
    q = _split_closed_form(k4, p[H_JLAM], p[H_JMINOR], flow)
    if p[H_JRE] * q <= RE_LAM:
        r = flow - q
        return k4 * r * r, q
    f = friction_factor(p[H_JRE] * q)
    q = _split_closed_form(k4, 0.0, p[H_JMINOR] + p[H_JFRIC] * f, flow)
    lo, hi = 0.0, flow
    for _ in range(40):
        r = flow - q
        h = slender_dp(p, q) - k4 * r * r
        if h > 0.0:
            hi = q
        else:
            lo = q
        qn = q - h / (slender_ddp(p, q) + 2.0 * k4 * r)
        if not lo < qn < hi:
            qn = 0.5 * (lo + hi)
        if abs(qn - q) <= 1e-12 * flow:
            q = qn
            break
        q = qn
    r = flow - q
    return k4 * r * r, q


@njit(cache=True, inline="always")
def hp_strut(
    p: np.ndarray, c: float, cd: float, q: float
) -> tuple[float, float, float, float, float, float, float]:
    """The strut at compression c (m), rate cd (m/s), levelling oil q (m^3).

    Returns the total force (N, compression-resisting, static included)
    ``F = (P_gas - p_atm) A_r + A_2 dp_46 + A_1 dp_7 + end stops``, the highest and lowest
    absolute chamber pressure (Pa: rodless ``P_gas + dp_46``, annulus ``P_gas - dp_7``, gas),
    the gas pressure (Pa), the largest Reynolds number of orifices 6 and 7, and the local
    damping coefficient dF/dc' (N s/m; orifices 4 and 6 in parallel add their conductances).
    """
    pg = hp_gas_pressure(p, c, q)
    flow = p[H_A2] * cd
    dp46, q6 = hp_orifice_dp(p, flow)
    q7 = p[H_A1] * cd
    dp7 = slender_dp(p, q7) if q7 >= 0.0 else -slender_dp(p, -q7)
    f = (pg - p[H_PATM]) * p[H_AR] + p[H_A2] * dp46 + p[H_A1] * dp7
    f += end_stop(c, p[H_CMAX], p[H_KSTOP])
    p2, p1 = pg + dp46, pg - dp7
    re = p[H_JRE] * max(q6, abs(q7))
    d4 = 2.0 * p[H_K4] * abs(flow - q6)
    if q6 > 0.0:
        d6 = slender_ddp(p, q6)
        d46 = d4 * d6 / (d4 + d6) if d4 + d6 > 0.0 else 0.0
    else:
        d46 = d4
    ceff = p[H_A2] * p[H_A2] * d46 + p[H_A1] * p[H_A1] * slender_ddp(p, abs(q7))
    return f, max(pg, max(p1, p2)), min(pg, min(p1, p2)), pg, f, re, ceff


@njit(cache=True, inline="always")
def hp_force(p: np.ndarray, c: float, cd: float, q: float) -> float:
    """Total strut force (N) at the wheel: compression c (m) and rate cd (m/s) of the wheel
    travel, the strut moving ``ratio`` times as far (1 under load-levelled statics)."""
    i = p[H_RATIO]
    return i * hp_strut(p, i * c, i * cd, q)[0]


@njit(cache=True, inline="always")
def air_pressures(p: np.ndarray, c: float, m1: float, m2: float) -> tuple[float, float]:
    """Absolute pressures (Pa) of the main and auxiliary chambers (polytropic per chamber)."""
    v1 = p[A_VM] - p[A_AE] * c
    p1 = p[A_PS] * ((m1 / v1) / p[A_RHOS]) ** p[A_N]
    p2 = p[A_PS] * ((m2 / p[A_VA]) / p[A_RHOS]) ** p[A_N]
    return p1, p2


@njit(cache=True, inline="always")
def air_orifice_flow(p: np.ndarray, c: float, m1: float, m2: float) -> tuple[float, float]:
    """Mass flow (kg/s) main -> auxiliary through the throttle orifice, and the pressure ratio
    r (downstream / upstream) across it.

    Isentropic nozzle flow times a discharge coefficient (Saint-Venant-Wantzel, the law of
    ISO 6358 and of every pneumatics text), written as the incompressible law times a factor:
    ``mdot = Cd A sqrt(2 rho_up dp) Y(r)``, ``Y^2 = kappa/(kappa-1) (r^(2/kappa) -
    r^((kappa+1)/kappa)) / (1 - r)``, choked below the critical ratio
    ``(2/(kappa+1))^(kappa/(kappa-1))`` (0.528 for air). ``Y -> 1`` as ``r -> 1``. Regularised
    below ``p_eps`` so that the law is smooth through dp = 0. Valid at every pressure ratio.
    """
    p1, p2 = air_pressures(p, c, m1, m2)
    dp = p1 - p2
    if dp > 0.0:
        rho_up, ratio = m1 / (p[A_VM] - p[A_AE] * c), p2 / p1
    else:
        rho_up, ratio = m2 / p[A_VA], p1 / p2
    kap = p[A_N]
    r = max(ratio, (2.0 / (kap + 1.0)) ** (kap / (kap - 1.0)))
    if 1.0 - ratio > 1e-6:
        y2 = kap / (kap - 1.0) * (r ** (2.0 / kap) - r ** ((kap + 1.0) / kap)) / (1.0 - ratio)
    else:
        y2 = 1.0
    mdot = p[A_KO] * math.sqrt(2.0 * rho_up * y2) * dp / (dp * dp + p[A_PEPS] ** 2) ** 0.25
    return mdot, ratio


@njit(cache=True, inline="always")
def suspension(
    kind: int, p: np.ndarray, xs: float, vs: float, xu: float, vu: float, z0: float, z1: float
) -> tuple[tuple[float, float, float], tuple[float, float, float, float, float], float]:
    """Dynamic suspension force (N, up on the sprung mass) and the internal state rates, the
    auxiliaries (see AUX_*) and the local damping coefficient at the wheel (N s/m)."""
    c = xu - xs
    cd = vu - vs
    if kind == LINEAR:
        f = p[L_K] * c + p[L_C] * cd
        return (f, 0.0, 0.0), (0.0, 0.0, 0.0, f, 0.0), p[L_C]
    if kind == HYDROPNEUMATIC:
        i = p[H_RATIO]
        fs, pmax, pmin, pg, frod, re, ceff = hp_strut(p, i * c, i * cd, z0)
        dq = p[H_AR] * i * c * p[H_ITAU]
        return (i * fs - p[H_MSG], dq, 0.0), (pmax, pmin, pg, frod, re), i * i * ceff
    p1, p2 = air_pressures(p, c, z0, z1)
    f = (p1 - p[A_PATM]) * p[A_AE] + end_stop(c, p[A_CMAX], p[A_KSTOP])
    mdot, ratio = air_orifice_flow(p, c, z0, z1)
    return (f - p[A_MSG], -mdot, mdot), (max(p1, p2), min(p1, p2), p1, f, ratio), 0.0


@njit(cache=True, inline="always")
def tyre(v: np.ndarray, xa: float, va: float, xu: float, vu: float) -> tuple[float, float]:
    """Dynamic tyre force (N, compression positive) and 1.0 if the wheel has lifted off."""
    f = v[V_KT] * (xa - xu) + v[V_CT] * (va - vu)
    static = (v[V_MS] + v[V_MU]) * v[V_G]
    if f < -static:
        return -static, 1.0
    return f, 0.0


@njit(cache=True, inline="always")
def actuator_accel(v: np.ndarray, r: float, xa: float, va: float, ft: float) -> float:
    """Servo platen acceleration (m/s^2): 2nd-order tracking, reference clamped to the
    stroke, acceleration cut back where the actuator force would exceed its limit."""
    ref = min(max(r, -v[V_STROKE]), v[V_STROKE])
    wa = v[V_WA]
    acc = wa * wa * (ref - xa) - 2.0 * v[V_ZA] * wa * va
    static = (v[V_MS] + v[V_MU]) * v[V_G]
    f_act = v[V_MP] * acc + ft + static
    if f_act > v[V_FMAX]:
        acc = (v[V_FMAX] - ft - static) * v[V_IMP]
    elif f_act < -v[V_FMAX]:
        acc = (-v[V_FMAX] - ft - static) * v[V_IMP]
    return acc


@njit(cache=True, inline="always")
def derivs(
    kind: int,
    p: np.ndarray,
    v: np.ndarray,
    xs: float,
    vs: float,
    xu: float,
    vu: float,
    xa: float,
    va: float,
    z0: float,
    z1: float,
    r: float,
    rd: float,
) -> tuple[
    tuple[float, float, float, float, float, float, float, float],
    tuple[float, float, float, float, float],
    float,
]:
    """State derivatives at reference position r (m) and velocity rd (m/s), and the
    suspension's auxiliaries there, and the decay rate (1/s) of the suspension's damping on
    the two masses, ``c (1/m_s + 1/m_u)``, which sets the stable step."""
    (fs, dz0, dz1), aux, ceff = suspension(kind, p, xs, vs, xu, vu, z0, z1)
    if v[V_ACT] == 0.0:  # ideal actuator: the platen is the reference
        ft, _ = tyre(v, r, rd, xu, vu)
        dxa, dva = rd, 0.0
    else:
        ft, _ = tyre(v, xa, va, xu, vu)
        dxa, dva = va, actuator_accel(v, r, xa, va, ft)
    rate = ceff * (v[V_IMS] + v[V_IMU])
    return (vs, fs * v[V_IMS], vu, (ft - fs) * v[V_IMU], dxa, dva, dz0, dz1), aux, rate


@njit(cache=True, inline="always")
def _bs3_substep(
    kind: int,
    p: np.ndarray,
    v: np.ndarray,
    y: np.ndarray,
    k: np.ndarray,
    r0: float,
    r1: float,
    rd0: float,
    rd1: float,
    dt: float,
    aux: np.ndarray,
) -> None:
    """Advance ``y`` in place over ``dt`` by the Bogacki-Shampine 3rd-order scheme.

    ``k`` holds the derivative at the start of the step (first same as last: on return it holds
    the derivative at the end, which the next step starts from and the outputs read, so a step
    costs three evaluations), and in ``k[N_STATE]`` the damping decay rate there; ``aux`` gets
    the suspension's auxiliaries at the end of the step. The reference moves linearly from
    (r0, rd0) to (r1, rd1).
    """
    y0, y1, y2, y3, y4, y5, y6, y7 = y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7]
    a0, a1, a2, a3, a4, a5, a6, a7 = k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7]
    h = 0.5 * dt
    (b0, b1, b2, b3, b4, b5, b6, b7), _, _ = derivs(
        kind,
        p,
        v,
        y0 + h * a0,
        y1 + h * a1,
        y2 + h * a2,
        y3 + h * a3,
        y4 + h * a4,
        y5 + h * a5,
        y6 + h * a6,
        y7 + h * a7,
        r0 + 0.5 * (r1 - r0),
        rd0 + 0.5 * (rd1 - rd0),
    )
    h = 0.75 * dt
    (c0, c1, c2, c3, c4, c5, c6, c7), _, _ = derivs(
        kind,
        p,
        v,
        y0 + h * b0,
        y1 + h * b1,
        y2 + h * b2,
        y3 + h * b3,
        y4 + h * b4,
        y5 + h * b5,
        y6 + h * b6,
        y7 + h * b7,
        r0 + 0.75 * (r1 - r0),
        rd0 + 0.75 * (rd1 - rd0),
    )
    q1, q2, q3 = dt * (2.0 / 9.0), dt * (1.0 / 3.0), dt * (4.0 / 9.0)
    y[0] = y0 + q1 * a0 + q2 * b0 + q3 * c0
    y[1] = y1 + q1 * a1 + q2 * b1 + q3 * c1
    y[2] = y2 + q1 * a2 + q2 * b2 + q3 * c2
    y[3] = y3 + q1 * a3 + q2 * b3 + q3 * c3
    y[4] = y4 + q1 * a4 + q2 * b4 + q3 * c4
    y[5] = y5 + q1 * a5 + q2 * b5 + q3 * c5
    y[6] = y6 + q1 * a6 + q2 * b6 + q3 * c6
    y[7] = y7 + q1 * a7 + q2 * b7 + q3 * c7
    if v[V_ACT] == 0.0:
        y[4], y[5] = r1, rd1
    d, x, rate = derivs(kind, p, v, y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], r1, rd1)
    for i in range(N_STATE):
        k[i] = d[i]
    k[N_STATE] = rate
    for i in range(N_AUX):
        aux[i] = x[i]


STABLE_RATE_STEP = 1.25
"""Largest damping decay rate times step kept per substep: Bogacki-Shampine is stable on the
negative real axis to about 2.5; half of it leaves room for the rate to rise within a step."""
MAX_SUBSTEPS = 256


@njit(cache=True, inline="always")
def bs3_step(
    kind: int,
    p: np.ndarray,
    v: np.ndarray,
    y: np.ndarray,
    k: np.ndarray,
    r0: float,
    r1: float,
    rd0: float,
    rd1: float,
    dt: float,
    aux: np.ndarray,
) -> None:
    """Advance ``y`` in place over one sample (see _bs3_substep), split into equal substeps
    when the damping at the start of the sample is too stiff for one: strong orifice damping
    on the light unsprung mass decays at ``c (1/m_s + 1/m_u)``, up to thousands per second, and
    an explicit step beyond its stability limit diverges. The setpoint is interpolated linearly
    across the substeps, so the sample's result is the same integration, only finer."""
    n = 1
    lam_dt = k[N_STATE] * dt
    if lam_dt > STABLE_RATE_STEP:
        n = min(int(lam_dt / STABLE_RATE_STEP) + 1, MAX_SUBSTEPS)
    h = dt / n
    for j in range(n):  # one call site: the substep's code is inlined once, not twice
        s0, s1, sd0, sd1 = r0, r1, rd0, rd1
        if n > 1:
            a0, a1 = j / n, (j + 1) / n
            s0, s1 = r0 + a0 * (r1 - r0), r0 + a1 * (r1 - r0)
            sd0, sd1 = rd0 + a0 * (rd1 - rd0), rd0 + a1 * (rd1 - rd0)
        _bs3_substep(kind, p, v, y, k, s0, s1, sd0, sd1, h, aux)


@njit(cache=True, inline="always")
def start_derivative(kind: int, p: np.ndarray, v: np.ndarray, y: np.ndarray, k: np.ndarray) -> None:
    """The derivative at rest (setpoint 0) that the first step starts from."""
    d, _, rate = derivs(kind, p, v, y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], 0.0, 0.0)
    for i in range(N_STATE):
        k[i] = d[i]
    k[N_STATE] = rate


@njit(cache=True, inline="always")
def outputs(
    kind: int,
    p: np.ndarray,
    v: np.ndarray,
    y: np.ndarray,
    k: np.ndarray,
    aux: np.ndarray,
    acc_ref: float,
    out: np.ndarray,
) -> None:
    """Fill one row of trace outputs at the current state, its derivative ``k`` and the
    suspension's auxiliaries ``aux``."""
    ft, lift = tyre(v, y[4], y[5], y[2], y[3])
    out[O_XS], out[O_VS], out[O_AS] = y[0], y[1], k[1]
    out[O_XU], out[O_VU], out[O_XA], out[O_VA] = y[2], y[3], y[4], y[5]
    out[O_FS], out[O_FT] = k[1] * v[V_MS], ft
    acc = acc_ref if v[V_ACT] == 0.0 else k[5]
    out[O_FACT] = v[V_MP] * acc + ft + (v[V_MS] + v[V_MU]) * v[V_G]
    out[O_STOP] = 1.0 if abs(y[2] - y[0]) > travel_limit(kind, p) else 0.0
    out[O_LIFT] = lift
    for i in range(N_AUX):
        out[O_PMAX + i] = aux[i]


@njit(cache=True, inline="always")
def travel_limit(kind: int, p: np.ndarray) -> float:
    """Wheel travel (m) from the static position to an end stop (inf for the linear model)."""
    if kind == HYDROPNEUMATIC:
        return p[H_CMAX] / p[H_RATIO]
    if kind == AIR_SPRING:
        return p[A_CMAX]
    return 1e300


@njit(cache=True)
def step_once(
    kind: int,
    p: np.ndarray,
    v: np.ndarray,
    y: np.ndarray,
    k: np.ndarray,
    r0: float,
    r1: float,
    rd0: float,
    rd1: float,
    dt: float,
    out: np.ndarray,
) -> None:
    """One lockstep sample: integrate to t_k and fill ``out`` (the bench node's call)."""
    aux = np.empty(N_AUX)
    bs3_step(kind, p, v, y, k, r0, r1, rd0, rd1, dt, aux)
    outputs(kind, p, v, y, k, aux, (rd1 - rd0) / dt, out)


@njit(cache=True)
def run_trace(
    kind: int,
    p: np.ndarray,
    v: np.ndarray,
    y0: np.ndarray,
    w: np.ndarray,
    wd: np.ndarray,
    dt: float,
) -> np.ndarray:
    """Full trace (n, N_OUT) for setpoints w, wd (the previous setpoint of sample 0 is rest)."""
    n = w.size
    out = np.empty((n, N_OUT))
    y = y0.copy()
    k = np.empty(N_K)
    aux = np.empty(N_AUX)
    start_derivative(kind, p, v, y, k)
    r0, rd0 = 0.0, 0.0
    for i in range(n):
        bs3_step(kind, p, v, y, k, r0, w[i], rd0, wd[i], dt, aux)
        outputs(kind, p, v, y, k, aux, (wd[i] - rd0) / dt, out[i])
        r0, rd0 = w[i], wd[i]
    return out


N_RES = 16
"""Columns of :func:`run_metrics`: n, sum/sumsq of a_s, deflection (x_s - x_u), F_t,
min/max deflection, lift-off and end-stop sample counts, then over the whole run (ramps
included) the highest and lowest chamber pressure, the highest gas pressure (Pa), the highest
rod force (N) and the extreme flow-regime figure (HP: max Reynolds; air: min pressure ratio)."""


@njit(cache=True)
def metrics_one(
    kind: int,
    p: np.ndarray,
    v: np.ndarray,
    y0: np.ndarray,
    w: np.ndarray,
    wd: np.ndarray,
    dt: float,
    k0: int,
    k1: int,
    res: np.ndarray,
) -> None:
    """Run one configuration and accumulate window sums into ``res`` (see N_RES)."""
    y = y0.copy()
    k = np.empty(N_K)
    aux = np.empty(N_AUX)
    start_derivative(kind, p, v, y, k)
    r0, rd0 = 0.0, 0.0
    dmin, dmax = 1e300, -1e300
    pmax, pmin, pgmax, fmax = -1e300, 1e300, -1e300, -1e300
    reg = 1e300 if kind == AIR_SPRING else 0.0
    cmax = travel_limit(kind, p)
    for i in range(w.size):
        bs3_step(kind, p, v, y, k, r0, w[i], rd0, wd[i], dt, aux)
        r0, rd0 = w[i], wd[i]
        pmax = max(pmax, aux[AUX_PMAX])
        pmin = min(pmin, aux[AUX_PMIN])
        pgmax = max(pgmax, aux[AUX_PGAS])
        fmax = max(fmax, aux[AUX_FROD])
        reg = min(reg, aux[AUX_REG]) if kind == AIR_SPRING else max(reg, aux[AUX_REG])
        if k0 <= i < k1:
            ft, lift = tyre(v, y[4], y[5], y[2], y[3])
            a, d = k[1], y[0] - y[2]
            res[0] += 1.0
            res[1] += a
            res[2] += a * a
            res[3] += d
            res[4] += d * d
            res[5] += ft
            res[6] += ft * ft
            dmin = min(dmin, d)
            dmax = max(dmax, d)
            res[9] += lift
            if abs(d) > cmax:
                res[10] += 1.0
    res[7], res[8] = dmin, dmax
    res[11], res[12], res[13], res[14], res[15] = pmax, pmin, pgmax, fmax, reg


@njit(cache=True, parallel=True)
def run_metrics(
    kinds: np.ndarray,
    ps: np.ndarray,
    v: np.ndarray,
    y0s: np.ndarray,
    w: np.ndarray,
    wd: np.ndarray,
    dt: float,
    k0: int,
    k1: int,
) -> np.ndarray:
    """Batch over configurations: per config, the sums of :data:`N_RES` over the window."""
    m = kinds.size
    res = np.zeros((m, N_RES))
    for j in prange(m):
        metrics_one(kinds[j], ps[j], v, y0s[j], w, wd, dt, k0, k1, res[j])
    return res
