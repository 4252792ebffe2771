"""Section 3.2.2's choice of one design on the front: K-means on the normalised front, then the
compromise rule (tyre load premise, nearest the ideal point, the member nearest the centre)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TYRE_TOLERANCE = 0.10
"""Section 3.2.2's "tyre dynamic load does not increase significantly": at most 10 % above the
reference strut (Sun et al. [34]: +10 % tyre dynamic load is +50 % road damage)."""


def normalise(F: np.ndarray) -> np.ndarray:
    """Min-max scaling of each objective over the front to [0, 1] (a constant column -> 0);
    section 3.2.2's "standardization of spatial distance" before clustering."""
    F = np.asarray(F, dtype=float)
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    return (F - lo) / span


@dataclass(frozen=True)
class Clusters:
    """K-means result: label per point, centres (k, n_obj) in the clustered space, inertia."""

    labels: np.ndarray
    centres: np.ndarray
    inertia: float


def kmeans(
    Fn: np.ndarray, k: int = 3, seed: int = 0, n_init: int = 10, max_iter: int = 300
) -> Clusters:
    """Lloyd's algorithm with k-means++ seeding, best of ``n_init`` starts (least inertia).

    Clusters are numbered by increasing first coordinate of their centre (for the front:
    acceleration), so the labels do not depend on the random starts.

    Raises:
        ValueError: if there are fewer points than clusters.
    """
    X = np.asarray(Fn, dtype=float)
    n = X.shape[0]
    if k < 1 or n < k:
        raise ValueError(f"k-means needs at least k = {k} points, got {n}")
    rng = np.random.default_rng(seed)
    best: Clusters | None = None
    for _ in range(n_init):
        c = _kmeanspp(X, k, rng)
        labels = np.zeros(n, dtype=np.int64)
        for it in range(max_iter):
            d2 = ((X[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)
            new = np.argmin(d2, axis=1)
            for j in range(k):
                members = new == j
                if not members.any():  # re-seed an empty cluster at the farthest point
                    far = int(np.argmax(d2[np.arange(n), new]))
                    new[far] = j
                    members = new == j
                c[j] = X[members].mean(axis=0)
            if it > 0 and np.array_equal(new, labels):
                break
            labels = new
        inertia = float(((X - c[labels]) ** 2).sum())
        if best is None or inertia < best.inertia - 1e-12:
            best = Clusters(labels.copy(), c.copy(), inertia)
    assert best is not None
    order = np.lexsort(best.centres.T[::-1])
    rank = np.empty(k, dtype=np.int64)
    rank[order] = np.arange(k)
    return Clusters(rank[best.labels], best.centres[order], best.inertia)


def _kmeanspp(X: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    c = [X[rng.integers(X.shape[0])]]
    for _ in range(1, k):
        d2 = np.min(((X[:, None, :] - np.array(c)[None]) ** 2).sum(axis=2), axis=1)
        total = d2.sum()
        i = rng.choice(X.shape[0], p=d2 / total) if total > 0 else rng.integers(X.shape[0])
        c.append(X[i])
    return np.array(c, dtype=float)


@dataclass(frozen=True)
class Compromise:
    """The chosen cluster, its members' mean objectives (SI units), and the chosen point."""

    cluster: int
    index: int
    centre_objectives: np.ndarray
    admissible: np.ndarray


PRIORITIES = ("balanced", "comfort")


def compromise(
    F: np.ndarray,
    labels: np.ndarray,
    centres_n: np.ndarray,
    Fn: np.ndarray,
    tyre_limit_n: float | None = None,
    priority: str = "balanced",
) -> Compromise:
    """Section 3.2.2's choice of a design on the clustered front.

    1. Premise, "the tyre dynamic load does not increase significantly": a cluster is admissible
       if its mean tyre load (objective 2, N) is at most ``tyre_limit_n`` (the CLI passes the
       original strut's value +10 %, :data:`TYRE_TOLERANCE`); with no limit, the cluster with
       the largest mean tyre load is excluded ("should not be too large"). If no cluster is
       admissible, the one with the least mean tyre load is taken.
    2. Of the admissible clusters, with ``priority="balanced"`` (default): the one whose centre
       is nearest the ideal point (0, 0) of the normalised acceleration and deflection (the
       paper clusters these two "to minimize the objective function of the two", and reads its
       radar chart as "farther from the intersection of the axes is worse"); ties go to the
       lower acceleration (ride comfort has the highest priority). With ``"comfort"``: the
       lowest mean acceleration, ties to the lower deflection (a strict reading of the
       priority order, which picks the softest cluster).
    3. "The centre point of the cluster was selected": the member nearest the cluster's centre
       in the normalised space ``Fn`` (a front point, so a real design).

    Args:
        F: front objectives (n, 3), SI units. labels: cluster of each point.
        centres_n: cluster centres in the normalised space. Fn: the normalised front.
        tyre_limit_n: largest admissible mean tyre dynamic load (N), or None.
        priority: "balanced" or "comfort".
    """
    if priority not in PRIORITIES:
        raise ValueError(f"priority must be one of {PRIORITIES}, got {priority!r}")
    F = np.asarray(F, dtype=float)
    k = centres_n.shape[0]
    centre_objectives = np.array([F[labels == j].mean(axis=0) for j in range(k)])
    tyre = centre_objectives[:, 2]
    if tyre_limit_n is not None:
        adm = tyre <= tyre_limit_n
    else:
        adm = np.ones(k, dtype=bool)
        if k > 1 and tyre.max() > tyre.min():
            adm[int(np.argmax(tyre))] = False
    if not adm.any():
        adm = tyre == tyre.min()
    cand = np.flatnonzero(adm)
    acc, defl = centre_objectives[cand, 0], centre_objectives[cand, 1]
    if priority == "balanced":
        dist = np.hypot(centres_n[cand, 0], centres_n[cand, 1])
        j = int(cand[np.lexsort((acc, dist))[0]])
    else:
        j = int(cand[np.lexsort((defl, acc))[0]])
    members = np.flatnonzero(labels == j)
    d = ((np.asarray(Fn)[members] - centres_n[j]) ** 2).sum(axis=1)
    return Compromise(j, int(members[np.argmin(d)]), centre_objectives, adm)
