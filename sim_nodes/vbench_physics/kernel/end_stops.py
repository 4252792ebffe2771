"""End stops (numba): the stiff spring beyond the travel, and the travel of each kind (m)."""

from __future__ import annotations

import numpy as np
from numba import njit

from vbench_physics.kernel.layout import A_CMAX, AIR_SPRING, H_CMAX, H_RATIO, HYDROPNEUMATIC


@njit(cache=True, inline="always")
def end_stop(c: float, c_max: float, k_stop: float) -> float:
    """End-stop force (N) beyond +/- c_max of compression (a stiff linear spring)."""
    if c > c_max:
        return k_stop * (c - c_max)
    if c < -c_max:
        return k_stop * (c + c_max)
    return 0.0


@njit(cache=True, inline="always")
def travel_limit(kind: int, p: np.ndarray) -> float:
    """Wheel travel (m) from the static position to an end stop (inf for the linear model)."""
    if kind == HYDROPNEUMATIC:
        return p[H_CMAX] / p[H_RATIO]
    if kind == AIR_SPRING:
        return p[A_CMAX]
    return 1e300
