"""Rounding a design to manufacturable sizes (Table 7's last column): the grid, the rounded point
and the best of the grid corners around it by the compromise rule's own terms."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from analysis.design.problem_spec import TABLE3_BOUNDS, VARIABLES, WALL_MARGIN_MM

ROUNDING_GRID = (0.5, 5.0, 5.0, 0.5, 0.5)
"""Manufacturable steps (Table 7, last column): accumulator 0.5 L, bore and rod 5 mm, orifices
0.5 mm (drill sizes). Rounding Table 7's "improved NSGA-II" column to this grid gives its
"final design" column exactly (3.98 -> 4.0 L, 79.37 -> 80, 43.27 -> 45, 5.56 -> 5.5,
4.49 -> 4.5 mm)."""


def round_design(
    x: Sequence[float],
    bounds: Sequence[tuple[float, float]] = TABLE3_BOUNDS,
    wall_margin_mm: float = WALL_MARGIN_MM,
    grid: Sequence[float] = ROUNDING_GRID,
) -> np.ndarray:
    """Round each variable to the nearest step of ``grid`` (Table 3 units) inside its bounds
    (the nearest in-bound step if the nearest is outside); if that breaks the wall margin, the
    rod goes down by steps (and the bore up, if the rod cannot) until it holds.

    Raises:
        ValueError: if no grid point satisfies the bounds or the margin.
    """
    x = np.asarray(x, dtype=float)
    out = np.empty_like(x)
    for i, (xi, (lo, hi), g) in enumerate(zip(x, bounds, grid, strict=True)):
        lo_g, hi_g = math.ceil(lo / g - 1e-9) * g, math.floor(hi / g + 1e-9) * g
        if lo_g > hi_g + 1e-12:
            raise ValueError(f"no {g:g} step of '{VARIABLES[i]}' lies in {lo:g}..{hi:g}")
        out[i] = min(max(round(xi / g) * g, lo_g), hi_g)
    i1, i2 = VARIABLES.index("d1_mm"), VARIABLES.index("d2_mm")
    g1, g2 = grid[i1], grid[i2]
    d1_lo = math.ceil(bounds[i1][0] / g1 - 1e-9) * g1
    d2_hi = math.floor(bounds[i2][1] / g2 + 1e-9) * g2
    while out[i1] > out[i2] - wall_margin_mm + 1e-9:
        if out[i1] - g1 >= d1_lo - 1e-9:
            out[i1] -= g1
        elif out[i2] + g2 <= d2_hi + 1e-9:
            out[i2] += g2
        else:
            raise ValueError("no grid design satisfies the bounds and the wall margin")
    return np.round(out, 9)


def grid_corners(
    x: Sequence[float],
    bounds: Sequence[tuple[float, float]] = TABLE3_BOUNDS,
    grid: Sequence[float] = ROUNDING_GRID,
) -> np.ndarray:
    """The grid points around ``x``: each variable at its grid step below and above (inside its
    bounds; one point where ``x`` is on the grid), all combinations (up to 2^5 = 32 rows)."""
    axes = []
    for xi, (lo, hi), g in zip(np.asarray(x, dtype=float), bounds, grid, strict=True):
        lo_g, hi_g = math.ceil(lo / g - 1e-9) * g, math.floor(hi / g + 1e-9) * g
        below = min(max(math.floor(xi / g + 1e-9) * g, lo_g), hi_g)
        above = min(max(math.ceil(xi / g - 1e-9) * g, lo_g), hi_g)
        axes.append(sorted({round(below, 9), round(above, 9)}))
    return np.array(list(itertools.product(*axes)), dtype=float)


def best_grid_corner(
    X: np.ndarray,
    F: np.ndarray,
    G: np.ndarray,
    front_F: np.ndarray,
    tyre_limit_n: float | None,
) -> int | None:
    """Index of the corner kept by the compromise rule's own terms: among the feasible corners
    (every ``G <= 0``) whose tyre load is admissible, the one nearest the ideal point of the
    front's normalised acceleration and deflection (ties: lower acceleration); if no corner's
    tyre load is admissible, the feasible one with the least tyre load; None if none is
    feasible."""
    feas = np.all(np.asarray(G) <= 0.0, axis=1)
    if not feas.any():
        return None
    F = np.asarray(F, dtype=float)
    lo, hi = front_F.min(axis=0), front_F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    Fn = (F - lo) / span
    adm = feas & (F[:, 2] <= tyre_limit_n if tyre_limit_n is not None else True)
    if not adm.any():
        cand = np.flatnonzero(feas)
        return int(cand[np.argmin(F[cand, 2])])
    cand = np.flatnonzero(adm)
    dist = np.hypot(Fn[cand, 0], Fn[cand, 1])
    return int(cand[np.lexsort((F[cand, 0], dist))[0]])
