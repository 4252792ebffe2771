"""Compiled quarter-car kernel (numba): suspension forces, actuator, tyre, Runge-Kutta stepping.

Pure numerics, no ROS, no I/O. Every entry point here is used by the batch simulator *and*
by the bench node, so the lockstep ROS run and :func:`sim_nodes.model.simulate` run the same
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
N_PARAM = 24

# vehicle/actuator parameter vector
V_MS, V_MU, V_KT, V_CT, V_G, V_ACT, V_WA, V_ZA, V_STROKE, V_FMAX, V_MP, V_IMS, V_IMU, V_IMP = range(
    14
)
N_VEH = 14

# linear suspension parameters
L_K, L_C = 0, 1
# hydro-pneumatic parameters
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
    H_G6,
    H_G7,
    H_TAU,
    H_CMAX,
    H_KSTOP,
    H_MSG,
    H_ITAU,
    H_IG7,
) = range(17)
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
) = range(12)
N_OUT = 12


@njit(cache=True, inline="always")
def end_stop(c: float, c_max: float, k_stop: float) -> float:
    """End-stop force (N) beyond +/- c_max of compression (a stiff linear spring)."""
    if c > c_max:
        return k_stop * (c - c_max)
    if c < -c_max:
        return k_stop * (c + c_max)
    return 0.0


@njit(cache=True, inline="always")
def hp_gas_pressure(p: np.ndarray, c: float, q: float) -> float:
    """Eq. 3's polytropic gas: absolute pressure (Pa) at compression c (m), levelling oil q."""
    vg = p[H_VS] - p[H_AR] * c - q
    return p[H_PS] * (p[H_VS] / vg) ** p[H_R]


@njit(cache=True, inline="always")
def hp_orifice_dp(p: np.ndarray, flow: float) -> float:
    """Pressure drop (Pa) from the rodless chamber to the accumulator for a flow (m^3/s).

    Orifice 4 is thick-walled (turbulent, ``Q = K4 sqrt(dp)``, ``K4 = Cq Az sqrt(2/rho)``);
    orifice 6 is slender (laminar, ``Q = G6 dp``) behind check valve 5, which opens only in
    compression (flow > 0). In compression the two share the flow in parallel, so
    ``G6 s^2 + K4 s - Q = 0`` with ``s = sqrt(dp)``.
    """
    k4 = p[H_K4]
    if flow >= 0.0:
        g6 = p[H_G6]
        s = (-k4 + math.sqrt(k4 * k4 + 4.0 * g6 * flow)) / (2.0 * g6) if g6 > 0.0 else flow / k4
        return s * s
    s = flow / k4
    return -s * s


@njit(cache=True, inline="always")
def hp_force(p: np.ndarray, c: float, cd: float, q: float) -> float:
    """Total hydro-pneumatic strut force (N, compression-resisting) at c (m), c' (m/s).

    ``F = (P_gas - p_atm) A_r + A_2 dp_46(A_2 c') + A_1 (A_1 c' / G_7) + end stops``
    with A_2 the bore area, A_1 the annulus area and A_r = A_2 - A_1 the rod area.
    """
    pg = hp_gas_pressure(p, c, q)
    f = (pg - p[H_PATM]) * p[H_AR]
    f += p[H_A2] * hp_orifice_dp(p, p[H_A2] * cd)
    f += p[H_A1] * p[H_A1] * cd * p[H_IG7]
    return f + end_stop(c, p[H_CMAX], p[H_KSTOP])


@njit(cache=True, inline="always")
def air_pressures(p: np.ndarray, c: float, m1: float, m2: float) -> tuple[float, float]:
    """Absolute pressures (Pa) of the main and auxiliary chambers (polytropic per chamber)."""
    v1 = p[A_VM] - p[A_AE] * c
    p1 = p[A_PS] * ((m1 / v1) / p[A_RHOS]) ** p[A_N]
    p2 = p[A_PS] * ((m2 / p[A_VA]) / p[A_RHOS]) ** p[A_N]
    return p1, p2


@njit(cache=True, inline="always")
def air_orifice_flow(p: np.ndarray, c: float, m1: float, m2: float) -> float:
    """Mass flow (kg/s) main -> auxiliary through the throttle orifice.

    Turbulent orifice, ``mdot = Cd A sqrt(2 rho_up |dp|)``, regularised below ``p_eps`` so that
    the law is smooth (laminar-like) through dp = 0.
    """
    p1, p2 = air_pressures(p, c, m1, m2)
    dp = p1 - p2
    rho_up = m1 / (p[A_VM] - p[A_AE] * c) if dp > 0.0 else m2 / p[A_VA]
    return p[A_KO] * math.sqrt(2.0 * rho_up) * dp / (dp * dp + p[A_PEPS] ** 2) ** 0.25


@njit(cache=True, inline="always")
def suspension(
    kind: int, p: np.ndarray, xs: float, vs: float, xu: float, vu: float, z0: float, z1: float
) -> tuple[float, float, float]:
    """Dynamic suspension force (N, up on the sprung mass) and the internal state rates."""
    c = xu - xs
    cd = vu - vs
    if kind == LINEAR:
        return p[L_K] * c + p[L_C] * cd, 0.0, 0.0
    if kind == HYDROPNEUMATIC:
        f = hp_force(p, c, cd, z0) - p[H_MSG]
        dq = p[H_AR] * c * p[H_ITAU]
        return f, dq, 0.0
    p1, _ = air_pressures(p, c, z0, z1)
    f = (p1 - p[A_PATM]) * p[A_AE] + end_stop(c, p[A_CMAX], p[A_KSTOP]) - p[A_MSG]
    mdot = air_orifice_flow(p, c, z0, z1)
    return f, -mdot, mdot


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
) -> tuple[float, float, float, float, float, float, float, float]:
    """State derivatives at reference position r (m) and velocity rd (m/s)."""
    fs, dz0, dz1 = suspension(kind, p, xs, vs, xu, vu, z0, z1)
    if v[V_ACT] == 0.0:  # ideal actuator: the platen is the reference
        ft, _ = tyre(v, r, rd, xu, vu)
        dxa, dva = rd, 0.0
    else:
        ft, _ = tyre(v, xa, va, xu, vu)
        dxa, dva = va, actuator_accel(v, r, xa, va, ft)
    return vs, fs * v[V_IMS], vu, (ft - fs) * v[V_IMU], dxa, dva, dz0, dz1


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
) -> None:
    """Advance ``y`` in place over one sample by the Bogacki-Shampine 3rd-order scheme.

    ``k`` holds the derivative at the start of the step (first same as last: on return it holds
    the derivative at the end, which the next step starts from and the outputs read, so a step
    costs three evaluations). The reference is the setpoint interpolated linearly.
    """
    y0, y1, y2, y3, y4, y5, y6, y7 = y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7]
    a0, a1, a2, a3, a4, a5, a6, a7 = k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7]
    h = 0.5 * dt
    b0, b1, b2, b3, b4, b5, b6, b7 = derivs(
        kind, p, v, y0 + h * a0, y1 + h * a1, y2 + h * a2, y3 + h * a3, y4 + h * a4,
        y5 + h * a5, y6 + h * a6, y7 + h * a7, r0 + 0.5 * (r1 - r0), rd0 + 0.5 * (rd1 - rd0),
    )  # fmt: skip
    h = 0.75 * dt
    c0, c1, c2, c3, c4, c5, c6, c7 = derivs(
        kind, p, v, y0 + h * b0, y1 + h * b1, y2 + h * b2, y3 + h * b3, y4 + h * b4,
        y5 + h * b5, y6 + h * b6, y7 + h * b7, r0 + 0.75 * (r1 - r0), rd0 + 0.75 * (rd1 - rd0),
    )  # fmt: skip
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
    d = derivs(kind, p, v, y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], r1, rd1)
    for i in range(N_STATE):
        k[i] = d[i]


@njit(cache=True, inline="always")
def start_derivative(kind: int, p: np.ndarray, v: np.ndarray, y: np.ndarray, k: np.ndarray) -> None:
    """The derivative at rest (setpoint 0) that the first step starts from."""
    d = derivs(kind, p, v, y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], 0.0, 0.0)
    for i in range(N_STATE):
        k[i] = d[i]


@njit(cache=True, inline="always")
def outputs(
    kind: int,
    p: np.ndarray,
    v: np.ndarray,
    y: np.ndarray,
    k: np.ndarray,
    acc_ref: float,
    out: np.ndarray,
) -> None:
    """Fill one row of trace outputs at the current state and its derivative ``k``."""
    ft, lift = tyre(v, y[4], y[5], y[2], y[3])
    out[O_XS], out[O_VS], out[O_AS] = y[0], y[1], k[1]
    out[O_XU], out[O_VU], out[O_XA], out[O_VA] = y[2], y[3], y[4], y[5]
    out[O_FS], out[O_FT] = k[1] * v[V_MS], ft
    acc = acc_ref if v[V_ACT] == 0.0 else k[5]
    out[O_FACT] = v[V_MP] * acc + ft + (v[V_MS] + v[V_MU]) * v[V_G]
    c = y[2] - y[0]
    if kind == HYDROPNEUMATIC:
        out[O_STOP] = 1.0 if abs(c) > p[H_CMAX] else 0.0
    elif kind == AIR_SPRING:
        out[O_STOP] = 1.0 if abs(c) > p[A_CMAX] else 0.0
    else:
        out[O_STOP] = 0.0
    out[O_LIFT] = lift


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
    bs3_step(kind, p, v, y, k, r0, r1, rd0, rd1, dt)
    outputs(kind, p, v, y, k, (rd1 - rd0) / dt, out)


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
    k = np.empty(N_STATE)
    start_derivative(kind, p, v, y, k)
    r0, rd0 = 0.0, 0.0
    for i in range(n):
        bs3_step(kind, p, v, y, k, r0, w[i], rd0, wd[i], dt)
        outputs(kind, p, v, y, k, (wd[i] - rd0) / dt, out[i])
        r0, rd0 = w[i], wd[i]
    return out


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
    """Run one configuration and accumulate window sums into ``res`` (see run_metrics)."""
    y = y0.copy()
    k = np.empty(N_STATE)
    start_derivative(kind, p, v, y, k)
    r0, rd0 = 0.0, 0.0
    dmin, dmax = 1e300, -1e300
    cmax = p[H_CMAX] if kind == HYDROPNEUMATIC else (p[A_CMAX] if kind == AIR_SPRING else 1e300)
    for i in range(w.size):
        bs3_step(kind, p, v, y, k, r0, w[i], rd0, wd[i], dt)
        r0, rd0 = w[i], wd[i]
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
    """Batch over configurations: per config, over samples [k0, k1), the sums needed for
    mean-removed RMS and peaks. Columns: n, sum/sumsq of a_s, deflection (x_s - x_u), F_t,
    min/max deflection, lift-off and end-stop sample counts."""
    m = kinds.size
    res = np.zeros((m, 12))
    for j in prange(m):
        metrics_one(kinds[j], ps[j], v, y0s[j], w, wd, dt, k0, k1, res[j])
    return res
