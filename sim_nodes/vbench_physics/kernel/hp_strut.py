"""Hydro-pneumatic strut (numba): Eq. 3's gas, orifices 4, 6 and 7, the strut's force.

The parameter vector is packed by :func:`vbench_physics.hydropneumatic.pack` (``H_*``); the
reading of the paper is documented there.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vbench_physics.kernel.end_stops import end_stop
from vbench_physics.kernel.layout import (
    H_A1,
    H_A2,
    H_AR,
    H_CMAX,
    H_JFRIC,
    H_JLAM,
    H_JMINOR,
    H_JRE,
    H_JTURB,
    H_K4,
    H_KSTOP,
    H_O6,
    H_PATM,
    H_PS,
    H_R,
    H_RATIO,
    H_VS,
)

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
