"""The kernel's entry points (numba): one lockstep sample, a full trace, batch metrics.

Every entry point is used by the batch simulator *and* by the bench node, so the lockstep ROS
run and :func:`vbench_physics.model.simulate` run the same machine code sample for sample.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from vbench_physics.kernel.end_stops import travel_limit
from vbench_physics.kernel.layout import (
    AIR_SPRING,
    AUX_FROD,
    AUX_PGAS,
    AUX_PMAX,
    AUX_PMIN,
    AUX_REG,
    N_AUX,
    N_K,
    N_OUT,
    N_RES,
    O_AS,
    O_FACT,
    O_FS,
    O_FT,
    O_LIFT,
    O_PMAX,
    O_STOP,
    O_VA,
    O_VS,
    O_VU,
    O_XA,
    O_XS,
    O_XU,
    V_ACT,
    V_G,
    V_MP,
    V_MS,
    V_MU,
)
from vbench_physics.kernel.quarter_car import tyre
from vbench_physics.kernel.stepping import bs3_step, start_derivative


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
