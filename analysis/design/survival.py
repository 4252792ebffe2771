"""Environmental selection of NSGA-II: constraint domination, non-dominated sorting, crowding and
the cut of the last front (one-pass crowding, or pruning, :mod:`analysis.design.pruning`)."""

from __future__ import annotations

import numpy as np

from analysis.design.pruning import prune_even, prune_mnn, prune_pcd, prune_pcd_hv

SURVIVALS = ("pruning", "crowding", "pruning-hv", "even")


def violation(G: np.ndarray | None) -> np.ndarray:
    """Total constraint violation ``sum(max(G, 0))`` per row (0 for a feasible point)."""
    if G is None or G.shape[1] == 0:
        return np.zeros(0 if G is None else G.shape[0])
    return np.maximum(G, 0.0).sum(axis=1)


def dominance_matrix(F: np.ndarray, cv: np.ndarray | None = None) -> np.ndarray:
    """``D[i, j]`` is True when point i constraint-dominates point j (Deb 2002).

    A feasible point (``cv == 0``) dominates any infeasible one; of two infeasible points the one
    with the smaller total violation dominates; of two feasible ones, Pareto dominance decides.
    """
    F = np.asarray(F, dtype=float)
    le = np.ones((len(F), len(F)), dtype=bool)
    lt = np.zeros((len(F), len(F)), dtype=bool)
    for f in F.T:  # one objective at a time: faster than a 3-D reduction for few objectives
        le &= f[:, None] <= f[None, :]
        lt |= f[:, None] < f[None, :]
    pareto = le & lt
    if cv is None or cv.size == 0 or not np.any(cv > 0.0):
        return pareto
    feas = cv <= 0.0
    d = pareto & feas[:, None] & feas[None, :]
    d |= feas[:, None] & ~feas[None, :]
    d |= ~feas[:, None] & ~feas[None, :] & (cv[:, None] < cv[None, :])
    return d


def non_dominated_sort(F: np.ndarray, cv: np.ndarray | None = None) -> np.ndarray:
    """Front index of every point (0 = non-dominated), by constraint domination.

    Args:
        F: objectives, shape (n, n_obj).
        cv: total constraint violation per point, shape (n,), or None (all feasible).
    """
    d = dominance_matrix(F, cv)
    n_dominators = d.sum(axis=0)
    rank = np.full(len(F), -1, dtype=int)
    remaining = np.ones(len(F), dtype=bool)
    r = 0
    while remaining.any():
        front = remaining & (n_dominators == 0)
        rank[front] = r
        remaining &= ~front
        n_dominators = n_dominators - d[front].sum(axis=0)
        r += 1
    return rank


def crowding_distance(F: np.ndarray) -> np.ndarray:
    """Crowding distance of the points of one front (Deb 2002); boundary points get infinity.

    Each objective adds ``(f[next] - f[prev]) / (f_max - f_min)`` over the points sorted by it;
    an objective with zero extent adds nothing. Fronts of one or two points are all infinite.
    """
    F = np.asarray(F, dtype=float)
    n, m = F.shape
    if n <= 2:
        return np.full(n, np.inf)
    d = np.zeros(n)
    for k in range(m):
        order = np.argsort(F[:, k], kind="stable")
        f = F[order, k]
        d[order[0]] = d[order[-1]] = np.inf
        span = f[-1] - f[0]
        if span > 0.0:
            d[order[1:-1]] += (f[2:] - f[:-2]) / span
    return d


def rank_and_crowding(F: np.ndarray, cv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Front index and crowding distance (within its front) of every point."""
    rank = non_dominated_sort(F, cv)
    crowd = np.empty(len(F))
    for r in range(rank.max() + 1):
        idx = np.flatnonzero(rank == r)
        crowd[idx] = crowding_distance(F[idx])
    return rank, crowd


def survive(
    F: np.ndarray, cv: np.ndarray, n: int, survival: str = "pruning"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """NSGA-II's elitist selection of ``n`` points: whole fronts in order, then the last front
    that does not fit is cut.

    ``survival="crowding"`` (Deb 2002, the paper): the cut keeps the points of largest crowding
    distance computed once over the whole front. ``"pruning"`` (default): exact duplicates in
    objective space go first, then the least crowded point goes and its neighbours' crowding is
    recomputed, one point at a time (:mod:`.pruning`: pruning crowding distance for two
    objectives, M-nearest neighbours for three or more); every front is then scored with the
    same measure, duplicates 0. ``"pruning-hv"``: as ``"pruning"``, but for two objectives each
    step removes the least crowded point or its nearer neighbour, whichever contributes less
    hypervolume (:func:`analysis.design.pruning.prune_pcd_hv`; :mod:`.nsga2`'s docstring
    says why).
    ``"even"``: for two objectives the exact most even subset of the last front instead of
    greedy removal (:func:`analysis.design.pruning.prune_even`); three or more: as ``"pruning"``.

    Returns:
        The kept indices (ascending), and their front index and crowding (for the next
        tournament): with ``"crowding"`` computed over the whole front before the cut, as in
        Deb's code; with ``"pruning"`` the crowding among the survivors.
    """
    if survival not in SURVIVALS:
        raise ValueError(f"survival must be one of {SURVIVALS}, got {survival!r}")
    if survival == "crowding":
        rank, crowd = rank_and_crowding(F, cv)
        order = np.lexsort((-crowd, rank))  # rank ascending, then crowding descending
        keep = np.sort(order[:n])
        return keep, rank[keep], crowd[keep]
    by_survival = {"pruning": prune_pcd, "pruning-hv": prune_pcd_hv, "even": prune_even}
    prune = prune_mnn if F.shape[1] > 2 else by_survival[survival]
    rank = non_dominated_sort(F, cv)
    crowd = np.zeros(len(F))
    kept = np.zeros(len(F), dtype=bool)
    n_kept = 0
    for r in range(rank.max() + 1):
        idx = np.flatnonzero(rank == r)
        n_remove = max(0, n_kept + len(idx) - n)
        k, c = prune(F[idx], n_remove)
        kept[idx[k]] = True
        crowd[idx] = c
        n_kept += int(k.sum())
        if n_kept >= n:
            break
    keep = np.flatnonzero(kept)
    return keep, rank[keep], crowd[keep]
