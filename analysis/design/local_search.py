"""The DE local search on the first front (Sect. 2.4.2, Eqs. 16-17) of the improved NSGA-II."""

from __future__ import annotations

import numpy as np

from analysis.design.survival import dominance_matrix


def de_threshold(F1: np.ndarray) -> np.ndarray:
    """Eq. 17: ``delta_i = 2 D_i / (|F1| - 1)``, ``D_i`` the extent of objective i over the first
    front ``F1`` (shape (n, n_obj), n >= 2)."""
    if len(F1) < 2:
        raise ValueError("the DE distance threshold needs a front of at least two points")
    return 2.0 * (F1.max(axis=0) - F1.min(axis=0)) / (len(F1) - 1)


def de_pairs(F1: np.ndarray) -> np.ndarray:
    """Index pairs (a, b) of first-front points that get a DE local search (Sect. 2.4.2).

    For each objective i, neighbours in the order of f_i whose gap in f_i exceeds ``delta_i``
    (Eq. 17) and which differ in at least one other objective. Each pair appears once.
    """
    n, m = F1.shape
    if n < 3:
        return np.zeros((0, 2), dtype=int)
    delta = de_threshold(F1)
    pairs = []
    for i in range(m):
        order = np.argsort(F1[:, i], kind="stable")
        a, b = order[:-1], order[1:]
        others = np.delete(np.arange(m), i)
        differ = np.any(F1[a][:, others] != F1[b][:, others], axis=1)
        sel = (F1[b, i] - F1[a, i] > delta[i]) & differ
        pairs.append(np.sort(np.column_stack([a[sel], b[sel]]), axis=1))
    found = np.concatenate(pairs)
    _, first = np.unique(found, axis=0, return_index=True)
    return found[np.sort(first)]


def de_children(
    X: np.ndarray, F: np.ndarray, rank: np.ndarray, n_max: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Sect. 2.4.2 on the population's first front (``rank == 0``): the Eq. 16 children of at
    most ``n_max`` of the :func:`de_pairs` (a random subset when there are more), and the
    pairs (population indices) they come from."""
    front = np.flatnonzero(rank == 0)
    pairs = front[de_pairs(F[front])] if len(front) >= 3 else np.zeros((0, 2), dtype=int)
    if len(pairs) > n_max:
        pairs = pairs[np.sort(rng.permutation(len(pairs))[:n_max])]
    if len(pairs) == 0:
        return np.zeros((0, X.shape[1])), pairs
    r = rng.random((len(pairs), 1))
    return r * X[pairs[:, 0]] + (1.0 - r) * X[pairs[:, 1]], pairs  # Eq. 16


def de_kept(
    Fc: np.ndarray, cvc: np.ndarray, F: np.ndarray, cv: np.ndarray, pairs: np.ndarray
) -> np.ndarray:
    """Mask of the DE children that neither of their two parents constraint-dominates."""
    if len(pairs) == 0:
        return np.zeros(0, dtype=bool)
    d = dominance_matrix(np.vstack([Fc, F]), np.concatenate([cvc, cv]))
    k = np.arange(len(pairs))
    off = len(pairs)
    return ~(d[off + pairs[:, 0], k] | d[off + pairs[:, 1], k])
