"""The quarter car's equations of motion (numba): suspension, tyre, actuator, derivatives.

Suspension compression ``c = x_u - x_s`` (m) and its rate; the suspension force returned is the
*dynamic* part (total minus the static ``m_s g``), acting up on the sprung mass.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vbench_physics.kernel.air_chambers import air_orifice_flow, air_pressures
from vbench_physics.kernel.end_stops import end_stop
from vbench_physics.kernel.hp_strut import hp_strut
from vbench_physics.kernel.layout import (
    A_AE,
    A_CMAX,
    A_KSTOP,
    A_MSG,
    A_PATM,
    H_AR,
    H_ITAU,
    H_MSG,
    H_RATIO,
    HYDROPNEUMATIC,
    L_C,
    L_K,
    LINEAR,
    V_ACT,
    V_CT,
    V_FMAX,
    V_G,
    V_IMP,
    V_IMS,
    V_IMU,
    V_KT,
    V_MP,
    V_MS,
    V_MU,
    V_STROKE,
    V_WA,
    V_ZA,
)


@njit(cache=True)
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


@njit(cache=True)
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
