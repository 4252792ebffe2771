"""ZDT test problems (Zitzler, Deb & Thiele 2000), their true fronts, and front-quality metrics.

The paper tests its improved NSGA-II on ZDT1, ZDT2, ZDT3 and ZDT6 (Sect. 3.1, Table 6) by the
spacing SP and, for ZDT1, the generational distance GD of Eq. 18. All quantities are
dimensionless; every variable lies in [0, 1].
"""

from __future__ import annotations

import numpy as np

from analysis.design.hypervolume import hypervolume
from analysis.design.problem import Problem
from analysis.design.survival import non_dominated_sort

N_VAR = {"zdt1": 30, "zdt2": 30, "zdt3": 30, "zdt6": 10}
HV_REF = (1.1, 1.1)
# Smallest f1 of ZDT6, at x1 = atan(9 pi) / (6 pi): the left end of its front (as in pymoo).
ZDT6_F1_MIN = 0.2807753191


def _g_linear(X: np.ndarray) -> np.ndarray:
    return 1.0 + 9.0 * X[:, 1:].sum(axis=1) / (X.shape[1] - 1)


def zdt1(X: np.ndarray) -> tuple[np.ndarray, None]:
    """ZDT1: convex front ``f2 = 1 - sqrt(f1)``."""
    f1, g = X[:, 0], _g_linear(X)
    return np.column_stack([f1, g * (1.0 - np.sqrt(f1 / g))]), None


def zdt2(X: np.ndarray) -> tuple[np.ndarray, None]:
    """ZDT2: concave front ``f2 = 1 - f1^2``."""
    f1, g = X[:, 0], _g_linear(X)
    return np.column_stack([f1, g * (1.0 - (f1 / g) ** 2)]), None


def zdt3(X: np.ndarray) -> tuple[np.ndarray, None]:
    """ZDT3: disconnected front, five pieces of ``f2 = 1 - sqrt(f1) - f1 sin(10 pi f1)``."""
    f1, g = X[:, 0], _g_linear(X)
    h = 1.0 - np.sqrt(f1 / g) - (f1 / g) * np.sin(10.0 * np.pi * f1)
    return np.column_stack([f1, g * h]), None


def zdt6(X: np.ndarray) -> tuple[np.ndarray, None]:
    """ZDT6: non-uniform concave front ``f2 = 1 - f1^2``, ``f1`` in [0.2808, 1]."""
    x1 = X[:, 0]
    f1 = 1.0 - np.exp(-4.0 * x1) * np.sin(6.0 * np.pi * x1) ** 6
    g = 1.0 + 9.0 * (X[:, 1:].sum(axis=1) / (X.shape[1] - 1)) ** 0.25
    return np.column_stack([f1, g * (1.0 - (f1 / g) ** 2)]), None


_FUNCTIONS = {"zdt1": zdt1, "zdt2": zdt2, "zdt3": zdt3, "zdt6": zdt6}


def problem(name: str) -> Problem:
    """The named ZDT problem (``"zdt1"``, ``"zdt2"``, ``"zdt3"``, ``"zdt6"``) on [0, 1]^n_var."""
    if name not in _FUNCTIONS:
        raise ValueError(f"unknown ZDT problem {name!r}; choose from {sorted(_FUNCTIONS)}")
    n = N_VAR[name]
    return Problem(name, _FUNCTIONS[name], np.zeros(n), np.ones(n), n_obj=2)


def true_front(name: str, n_points: int = 10_000) -> np.ndarray:
    """``n_points`` points of the true Pareto front, shape (n_points, 2), sorted by f1.

    ZDT3's front is the non-dominated part of its analytic curve: the curve is sampled 8 times
    denser, filtered, and ``n_points`` of the survivors are taken evenly by index.
    """
    if name in ("zdt1", "zdt2"):
        f1 = np.linspace(0.0, 1.0, n_points)
        f2 = 1.0 - np.sqrt(f1) if name == "zdt1" else 1.0 - f1**2
        return np.column_stack([f1, f2])
    if name == "zdt6":
        f1 = np.linspace(ZDT6_F1_MIN, 1.0, n_points)
        return np.column_stack([f1, 1.0 - f1**2])
    if name == "zdt3":
        f1 = np.linspace(0.0, 1.0, 8 * n_points)
        curve = np.column_stack([f1, 1.0 - np.sqrt(f1) - f1 * np.sin(10.0 * np.pi * f1)])
        front = curve[_non_dominated_2d(curve)]
        return front[np.linspace(0, len(front) - 1, n_points).round().astype(int)]
    raise ValueError(f"unknown ZDT problem {name!r}; choose from {sorted(_FUNCTIONS)}")


def _non_dominated_2d(F: np.ndarray) -> np.ndarray:
    """Mask of the non-dominated rows of a 2-objective set sorted by f1 ascending (no ties)."""
    prev_best = np.concatenate([[np.inf], np.minimum.accumulate(F[:-1, 1])])
    return F[:, 1] < prev_best


def non_dominated(F: np.ndarray) -> np.ndarray:
    """The distinct non-dominated rows of ``F`` (duplicates removed)."""
    U = np.unique(np.asarray(F, dtype=float), axis=0)
    return U[non_dominated_sort(U) == 0]


def spacing(F: np.ndarray) -> float:
    """Spacing SP as pymoo's ``SpacingIndicator``: standard deviation (ddof = 0) of every point's
    L1 distance to its nearest other point, in raw objective space. 0 for an evenly spaced set."""
    F = np.asarray(F, dtype=float)
    if len(F) < 2:
        raise ValueError("spacing needs at least two points")
    d = np.abs(F[:, None, :] - F[None, :, :]).sum(axis=2)
    np.fill_diagonal(d, np.inf)
    return float(np.std(d.min(axis=1)))


def _nearest_euclidean(A: np.ndarray, B: np.ndarray, block: int = 2048) -> np.ndarray:
    """Euclidean distance from each row of ``A`` to its nearest row of ``B``."""
    out = np.empty(len(A))
    for s in range(0, len(A), block):
        a = A[s : s + block]
        d2 = (a * a).sum(1)[:, None] - 2.0 * a @ B.T + (B * B).sum(1)[None, :]
        out[s : s + block] = np.sqrt(np.maximum(d2.min(axis=1), 0.0))
    return out


def gd(F: np.ndarray, reference: np.ndarray) -> float:
    """Generational distance, Eq. 18: ``sqrt(sum_y min_x dis(x, y)^2) / |P|`` over the solution
    set ``F`` (the paper's P) against the reference front (P*), Euclidean."""
    F = np.asarray(F, dtype=float)
    return float(np.sqrt(np.sum(_nearest_euclidean(F, reference) ** 2)) / len(F))


def igd(F: np.ndarray, reference: np.ndarray) -> float:
    """Inverted generational distance: mean Euclidean distance from each reference point to its
    nearest point of ``F`` (as pymoo's IGD)."""
    return float(np.mean(_nearest_euclidean(np.asarray(reference, float), np.asarray(F, float))))


def hv(F: np.ndarray, ref: tuple[float, float] = HV_REF) -> float:
    """Exact 2-D hypervolume of ``F`` at the reference point (1.1, 1.1) unless given."""
    return hypervolume(F, ref)
