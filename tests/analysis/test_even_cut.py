"""The exact even cut of a two-objective front (analysis/design/pruning.py, ``"even"`` survival):
against brute force over every subset, a closed-form optimum, and on ZDT1."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest

from analysis.design import nsga2, pruning, zdt


def _cost(s: np.ndarray, idx: tuple[int, ...] | np.ndarray) -> float:
    return float(np.sum(np.diff(s[list(idx)]) ** 2))


def test_even_subset_is_the_least_sum_of_squared_gaps() -> None:
    """Every k of 11 random positions: the programme's subset keeps both ends and its cost is
    the minimum over all C(9, k - 2) subsets, found by enumeration."""
    rng = np.random.default_rng(7)
    for trial in range(5):
        s = np.sort(rng.random(11)) * (trial + 1)
        for k in range(2, 12):
            sel = pruning.even_subset(s, k)
            assert sel[0] == 0 and sel[-1] == 10 and len(sel) == k
            assert np.all(np.diff(sel) > 0)
            best = min(_cost(s, (0, *c, 10)) for c in combinations(range(1, 10), k - 2))
            assert _cost(s, sel) == pytest.approx(best, rel=1e-12, abs=1e-15)


def test_even_subset_finds_the_even_grid() -> None:
    """2k - 1 evenly spaced positions: the unique optimum is every other one (cost 4 (k - 1));
    a grid with clusters of extra candidates: the grid (any other choice has unequal gaps)."""
    sel = pruning.even_subset(np.arange(9.0), 5)
    np.testing.assert_array_equal(sel, [0, 2, 4, 6, 8])
    grid = np.arange(6.0)
    s = np.sort(np.concatenate([grid, [0.1, 0.2, 2.45, 2.55, 4.9]]))
    sel = pruning.even_subset(s, 6)
    np.testing.assert_array_equal(s[sel], grid)
    with pytest.raises(ValueError, match="2 <= k <= n"):
        pruning.even_subset(s, 1)


def test_prune_even_keeps_the_evenest_subset_of_a_front() -> None:
    """A shuffled convex front of 10 points, 4 removed: the survivors are the subset, both
    extremes kept, whose normalised L1 gaps (from the points themselves, sorted by f1) have the
    least sum of squares over all 70 subsets; their crowding is the normalised L1 distance
    between their kept neighbours, the extremes infinite."""
    rng = np.random.default_rng(3)
    x = np.sort(rng.random(10))
    x[0], x[-1] = 0.0, 1.0
    F = np.c_[2.0 * x, 3.0 * (1.0 - np.sqrt(x))]  # spans 2 and 3: the normalisation matters
    perm = rng.permutation(10)
    Fs = F[perm]
    keep, crowd = pruning.prune_even(Fs, 4)
    Fn = F / [2.0, 3.0]

    def cost(idx: tuple[int, ...]) -> float:
        return float(np.sum(np.abs(np.diff(Fn[list(idx)], axis=0)).sum(axis=1) ** 2))

    best = min(((0, *c, 9) for c in combinations(range(1, 9), 4)), key=cost)
    kept_sorted = np.sort(np.flatnonzero(keep[np.argsort(perm)]))  # back to F's order
    np.testing.assert_array_equal(kept_sorted, best)
    c = crowd[np.argsort(perm)][kept_sorted]
    assert np.isinf(c[0]) and np.isinf(c[-1])
    inner = np.abs(Fn[kept_sorted[2:]] - Fn[kept_sorted[:-2]]).sum(axis=1)
    np.testing.assert_allclose(c[1:-1], inner, rtol=1e-12)
    assert np.all(crowd[~keep] == 0.0)


def test_prune_even_drops_duplicates_first() -> None:
    F = np.array([[0.0, 1.0], [0.3, 0.6], [0.5, 0.4], [1.0, 0.0], [0.3, 0.6]])
    keep, crowd = pruning.prune_even(F, 1)
    np.testing.assert_array_equal(keep, [True, True, True, True, False])
    np.testing.assert_allclose(crowd, [np.inf, 0.5 + 0.6, 0.7 + 0.6, np.inf, 0.0])
    # The copy, then of the two inner points the one of evener gaps: keeping (0.5, 0.4) leaves
    # L1 gaps 1.1 and 0.9 (squares 2.02), keeping (0.3, 0.6) 0.7 and 1.3 (2.18).
    keep, _ = pruning.prune_even(F, 2)
    np.testing.assert_array_equal(keep, [True, False, True, True, False])
    assert pruning.prune_even(F[:1], 0)[0].tolist() == [True]
    assert pruning.prune_even(F[:4], 3)[0].tolist() == [True, False, False, False]
    # three objectives: tests/analysis/test_nsga2.py::test_two_objective_cuts_are_for_two_objectives


def test_even_survival_spaces_zdt1_evener_than_pruning() -> None:
    """Population 50, 300 generations, seed 0, same evaluations: SP 0.0035 against pruning's
    0.0069 (1000 generations, seeds 0-13: 0.0015-0.0027 against 0.0037-0.0065, and pymoo's
    SMS-EMOA 0.0049 at seeds 0-1); the assertion asks for a factor 1.5."""
    out = {}
    for survival in ("pruning", "even"):
        r = nsga2.minimize(
            zdt.problem("zdt1"), "improved", pop_size=50, generations=300, seed=0, survival=survival
        )
        P = zdt.non_dominated(r.front()[1])
        out[survival] = (zdt.spacing(P), len(P), r.evaluations)
    print(out)
    assert out["even"][0] < out["pruning"][0] / 1.5
    assert out["even"][1] == out["pruning"][1] == 50
    assert out["even"][2] == out["pruning"][2] == 50 * 301
