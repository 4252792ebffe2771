"""Air spring (numba): the two chambers' polytropic pressures and the orifice's mass flow.

The parameter vector is packed by :func:`vbench_physics.air_spring.pack` (``A_*``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vbench_physics.kernel.layout import A_AE, A_KO, A_N, A_PEPS, A_PS, A_RHOS, A_VA, A_VM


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
