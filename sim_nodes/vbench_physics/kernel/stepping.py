"""Runge-Kutta stepping of the quarter car (numba): one sample, split into stable substeps.

One step integrates ``[t_{k-1}, t_k]`` by the Bogacki-Shampine 3rd-order Runge-Kutta scheme
with first-same-as-last reuse (three derivative evaluations per sample). The actuator reference
is the setpoint interpolated linearly between samples ``k-1`` and ``k`` (first-order hold), so
the state at ``t_k`` is the bench's response to every setpoint up to and including ``k``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vbench_physics.kernel.layout import N_AUX, N_STATE, V_ACT
from vbench_physics.kernel.quarter_car import derivs


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def start_derivative(kind: int, p: np.ndarray, v: np.ndarray, y: np.ndarray, k: np.ndarray) -> None:
    """The derivative at rest (setpoint 0) that the first step starts from."""
    d, _, rate = derivs(kind, p, v, y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], 0.0, 0.0)
    for i in range(N_STATE):
        k[i] = d[i]
    k[N_STATE] = rate
