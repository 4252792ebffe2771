"""Exact hypervolume of a set of objective vectors (all minimised) against a reference point."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def hypervolume(F: np.ndarray, ref: Sequence[float] | np.ndarray) -> float:
    """Exact hypervolume dominated by ``F`` (n, n_obj) and bounded by the reference point ``ref``.

    Points not strictly better than ``ref`` in every objective add nothing. Two objectives: one
    sweep; more: slicing along the last objective (fine for a few hundred points in 3-D).
    """
    F = np.asarray(F, dtype=float)
    ref = np.asarray(ref, dtype=float)
    if F.ndim != 2 or F.shape[1] != ref.size:
        raise ValueError(f"need F of shape (n, {ref.size}) for this reference point")
    return _hv(F[np.all(ref > F, axis=1)], ref)


def _hv(F: np.ndarray, ref: np.ndarray) -> float:
    if len(F) == 0:
        return 0.0
    if F.shape[1] == 2:
        F = F[np.lexsort((F[:, 1], F[:, 0]))]
        best_f2 = np.minimum.accumulate(F[:, 1])
        widths = np.diff(np.append(F[:, 0], ref[0]))
        return float(np.sum(widths * (ref[1] - best_f2)))
    F = F[np.argsort(F[:, -1], kind="stable")]
    bounds = np.append(F[:, -1], ref[-1])
    total = 0.0
    for k in range(len(F)):
        depth = bounds[k + 1] - bounds[k]
        if depth > 0.0:
            total += depth * _hv(F[: k + 1, :-1], ref[:-1])
    return total
