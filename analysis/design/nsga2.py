"""NSGA-II (Deb et al. 2002) and the paper's improved variant (Sect. 2.4), in pure numpy.

``minimize(problem, algorithm="nsga2")`` is classic NSGA-II: fast non-dominated sort with
constraint domination, binary tournament on (rank, crowding), bounded SBX and polynomial
mutation. ``algorithm="improved"`` swaps SBX for the adaptive hybrid NDX/SBX crossover of
Eqs. 12-15 and adds the DE local search on the first front of Eqs. 16-17.

Beyond the paper (issue 11; none changes its operators), both algorithms:

* cut the last front by pruning (``survival="pruning"``, default; :mod:`analysis.design.pruning`)
  instead of one-pass crowding (``"crowding"``, Deb 2002 and the paper);
  ``"pruning-hv"`` adds, for two objectives, a convergence tie-break (below), and ``"even"``
  replaces, for two objectives, the greedy removal by the exact most even cut (below);
* replace offspring that duplicate each other or the population in decision space by mating
  again (as pymoo does), so that no evaluation is spent on a point already known;
* draw tournaments from two shuffled permutations of the population (Deb's code, pymoo);
* spend exactly N evaluations a generation: with k DE children, N - k come from crossover.

A problem is a vectorised function ``fn(X) -> (F, G)`` with ``X`` of shape (pop, n_var), ``F``
of shape (pop, n_obj) to be minimised and ``G`` of shape (pop, n_con) or None; a point is feasible
when every ``G <= 0``. Units are the problem's own; every operator works in decision space.

Readings of the paper where its text is ambiguous (Sect. 2.4):

* Eqs. 12-13 print the condition ``phi <= 0.5`` twice in Eq. 12 and ``phi > 0.5`` twice in
  Eq. 13. Read row by row, row 1 of both for ``phi <= 0.5`` and row 2 for ``phi > 0.5``, so the two
  children are mirror images about the parents' midpoint (as in NDX, Eqs. 10-11)::

      x1 = X/2 + Y/2 * (eta * beta + (1 - eta) * s * 1.481 |N(0,1)|),  s = +1 if phi <= 0.5 else -1
      x2 = X/2 - Y/2 * (eta * beta + (1 - eta) * s * 1.481 |N(0,1)|)

  with ``X = p1 + p2`` and ``Y = p1 - p2`` (Eq. 14), ``beta`` from Eq. 9 (the paper's gamma is
  ``eta_c``; truncated at the bounds, see below) and ``phi`` a uniform draw of its own,
  independent of Eq. 9's.
  ``eta = 1`` gives SBX (Eq. 8), ``eta = 0`` gives NDX.
* Eq. 15, ``eta = 1/5 + 1/(1 + e^|lg(G - g + 1)|)``: ``lg`` is the decimal logarithm and the
  iteration number ``g`` runs 1..G, so ``G - g + 1`` runs G..1 and ``eta`` rises monotonically from
  ``0.2 + 1/(1 + G**(1/ln 10))`` (0.230 for G = 3000) to 0.7 at the last generation: NDX weighs
  most early and SBX most late, as the text asks. (With the natural log ``eta`` would stay within
  0.001 of 0.2 until the last few generations.)
* The hybrid is applied where classic SBX is: to a pair with probability ``pc``, to each variable
  with probability 0.5, children exchanged per variable with probability 0.5 (Deb's code), then
  clipped to the bounds. The SBX part of the spread is bounded SBX's (the Eq. 9 distribution
  truncated at the bounds, a ``beta`` for each child, as in classic SBX), so only the NDX part
  can leave the box and be clipped. So the two algorithms differ only in the spread factor.
* DE local search (Sect. 2.4.2), after each environmental selection: on the first front F1 of the
  new parent population, for each objective i sort F1 by f_i; an adjacent pair (a, b) whose gap in
  f_i exceeds ``delta_i = 2 D_i / (|F1| - 1)`` (Eq. 17, ``D_i`` the extent of f_i over F1) and
  which differs in at least one other objective yields ``p' = r p_a + (1 - r) p_b`` with
  ``r ~ U(0, 1)`` (Eq. 16). ``p'`` is kept when neither parent (constraint-)dominates it. Here
  the DE children of generation g come from the first front of the population that generation g
  mates (the survivors of g - 1, the same population the paper searches after its selection),
  are evaluated with the crossover offspring as one batch, and the kept ones enter the one
  environmental selection of generation g with them.

Survival ``"pruning-hv"`` (two objectives; three or more: as ``"pruning"``). Crowding, one-pass
or pruned, scores a point by where its neighbours are, never by where the point itself is, so it
puts no pressure on the points of the first front to reach the true front once they are all
non-dominated: profiled per generation on ZDT1 (pop 50, seed 0;
``analysis/bench/profile_gd.py``), GD stays at 3.7-4.8e-4 from generation 500 to 1000 with
``"pruning"`` (1.5-4.4e-4 with ``"nsga2"``) while pymoo's SMS-EMOA, same operators, reaches
1.1e-5 (and ``"pruning-hv"`` 1.2e-5); points a little behind the front make the
nearest-neighbour distances, hence SP, uneven. SMS-EMOA's pressure comes from its survival: it
removes the point of least exclusive hypervolume contribution (Beume, Naumann & Emmerich 2007),
and of two points between the same neighbours the one behind contributes less. ``"pruning-hv"``
keeps pruning's choice of *where* to thin the front (the least crowded point) and lets the
hypervolume choose *which* point goes there: the least crowded point or its nearer neighbour,
whichever contributes less (:func:`.pruning.prune_pcd_hv`). It needs no parameter and no
evaluation; the spacing stays pruning's to within one neighbour. Measured with
``analysis/bench/bench_zdt.py`` (``ours-improved-hv`` against ``ours-improved-pcd``; saved under
``analysis/bench/results/``): at 1000 generations, ZDT1 seeds 0-5, GD 3e-5 against 3.7e-4, HV
0.8671 against 0.8650, SP 0.00531 against 0.00552; ZDT6 seeds 0-11, SP 0.00459 against 0.00486,
HV 0.5010 against 0.5007; at 3000 generations (seeds 0-9, ``docs/design.md``) SP is lower on
ZDT1 and ZDT3 and higher on ZDT2 and ZDT6, HV higher on all four. ``"even"`` supersedes it.

Survival ``"even"`` (two objectives; three or more: as ``"pruning"``). Greedy removal, with or
without the tie-break, cannot undo a removal, and the survivors' gaps along the front vary by
up to +-50 % (``"pruning-hv"`` on ZDT1, 1000 generations: 0.49-1.51 and 0.63-1.38 times the mean
gap at seeds 3 and 13; SP 0.0037-0.0065 over seeds 0-19, most at GD 1e-5: converged fronts,
unevenly cut). A two-objective front is a chain, so the most even subset of the wanted size
(both ends kept, least sum of squared normalised L1 gaps) is found exactly by dynamic
programming (:func:`.pruning.prune_even`), in about 1 ms for 100 -> 50 points
(``analysis/bench/bench_survival.py``). On ZDT1 at 1000 generations, seeds 0-13, SP
0.0015-0.0027 (SMS-EMOA 0.0049 at its seeds 0-1) with GD 0.8-2.9e-5 and HV 0.8673-0.8674
(SMS-EMOA's 0.8673): without any hypervolume term it converges as closely as ``"pruning-hv"``
(why was not examined).

``pm`` is a per-variable probability (``1 / n_var`` is Deb's usual choice); ``pc`` is per pair.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from analysis.design.pruning import (
    first_occurrence,
    prune_even,
    prune_mnn,
    prune_pcd,
    prune_pcd_hv,
)
from vbench_core.errors import VbenchError

ObjectiveFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray | None]]
Evaluator = Callable[[ObjectiveFn, np.ndarray], tuple[np.ndarray, np.ndarray | None]]
Callback = Callable[["Result"], bool | None]

ALGORITHMS = ("nsga2", "improved")
SURVIVALS = ("pruning", "crowding", "pruning-hv", "even")
MATING_TRIES = 10
"""Matings per generation (the first included) to replace offspring that duplicate another
offspring or a member of the population (pymoo's ``Mating`` tries up to 100)."""
DE_SHARE = 0.5
"""At most this share of a generation's N evaluations goes to DE children (the rest: crossover)."""
NDX_SCALE = 1.481  # Eqs. 10-13
SBX_VAR_PROB = 0.5  # Deb's SBX: chance that a variable of a crossing pair is recombined
SBX_EPS = 1e-14  # parents closer than this in a variable are copied, not recombined


class OptimisationError(VbenchError, ValueError):
    """A run cannot start or resume: unreadable checkpoint, or one from another problem/run."""


@dataclass(frozen=True)
class Problem:
    """A box-bounded problem: ``fn(X) -> (F, G)``, all objectives minimised, ``G <= 0`` feasible.

    Args:
        name: identifies the problem in checkpoints (resume refuses another name).
        fn: vectorised objectives and constraints; must be picklable for a process pool.
        xl, xu: lower and upper bounds, shape (n_var,), in the decision variables' units.
        n_obj: number of objectives (>= 2).
        n_con: number of constraint columns of ``G`` (0: ``fn`` may return None).
    """

    name: str
    fn: ObjectiveFn
    xl: np.ndarray
    xu: np.ndarray
    n_obj: int
    n_con: int = 0

    def __post_init__(self) -> None:
        xl = np.asarray(self.xl, dtype=float).ravel()
        xu = np.asarray(self.xu, dtype=float).ravel()
        if xl.shape != xu.shape or xl.size == 0:
            raise ValueError(f"problem {self.name!r}: bounds must be two equal non-empty vectors")
        if not np.all(np.isfinite(xl) & np.isfinite(xu) & (xl < xu)):
            raise ValueError(f"problem {self.name!r}: need finite bounds with xl < xu")
        if self.n_obj < 2 or self.n_con < 0:
            raise ValueError(f"problem {self.name!r}: need n_obj >= 2 and n_con >= 0")
        object.__setattr__(self, "xl", xl)
        object.__setattr__(self, "xu", xu)

    @property
    def n_var(self) -> int:
        """Number of decision variables."""
        return int(self.xl.size)


@dataclass(frozen=True)
class History:
    """Per-generation record; entry 0 is the initial population.

    Attributes:
        generation: completed generations (0..G).
        evaluations: cumulative objective-function evaluations (DE children included).
        hypervolume: hypervolume of the first front against ``ref_point`` (NaN if none given).
    """

    generation: np.ndarray
    evaluations: np.ndarray
    hypervolume: np.ndarray


@dataclass(frozen=True)
class Result:
    """Final (or checkpointed) population of a run, with everything needed to resume it.

    ``X`` (pop, n_var), ``F`` (pop, n_obj), ``G`` (pop, n_con) are the whole population; use
    :meth:`front` for its non-dominated feasible members. ``rank`` and ``crowding`` are the front
    index and crowding distance the next tournament uses; ``generation`` counts completed
    generations of the ``generations`` asked for.
    """

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    history: History
    problem: str
    algorithm: str
    generation: int
    generations: int
    pop_size: int
    rank: np.ndarray = field(repr=False)
    crowding: np.ndarray = field(repr=False)
    rng_state: dict[str, Any] = field(repr=False)
    survival: str = "pruning"

    @property
    def evaluations(self) -> int:
        """Objective-function evaluations spent so far (initial population included)."""
        return int(self.history.evaluations[-1])

    @property
    def n_front(self) -> int:
        """Number of distinct objective vectors on the feasible first front."""
        return len(np.unique(self.front()[1], axis=0))

    def front(self) -> tuple[np.ndarray, np.ndarray]:
        """Decision vectors and objectives of the population's first front (feasible only)."""
        sel = (self.rank == 0) & (violation(self.G) <= 0.0)
        return self.X[sel], self.F[sel]

    def save(self, path: str | Path) -> None:
        """Write the run to ``path`` (npz: population, RNG state, generation, problem name)."""
        h = self.history
        with open(path, "wb") as fh:
            np.savez(
                fh,
                X=self.X,
                F=self.F,
                G=self.G,
                problem=np.array(self.problem),
                algorithm=np.array(self.algorithm),
                generation=np.array(self.generation),
                generations=np.array(self.generations),
                pop_size=np.array(self.pop_size),
                rank=self.rank,
                crowding=self.crowding,
                rng_state=np.array(json.dumps(self.rng_state)),
                survival=np.array(self.survival),
                history_generation=h.generation,
                history_evaluations=h.evaluations,
                history_hypervolume=h.hypervolume,
            )

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Read a run written by :meth:`save`.

        Raises:
            OptimisationError: if the file is missing or is not such a checkpoint.
        """
        try:
            with np.load(path, allow_pickle=False) as z:
                return cls(
                    X=z["X"],
                    F=z["F"],
                    G=z["G"],
                    history=History(
                        z["history_generation"],
                        z["history_evaluations"],
                        z["history_hypervolume"],
                    ),
                    problem=str(z["problem"]),
                    algorithm=str(z["algorithm"]),
                    generation=int(z["generation"]),
                    generations=int(z["generations"]),
                    pop_size=int(z["pop_size"]),
                    rank=z["rank"],
                    crowding=z["crowding"],
                    rng_state=json.loads(str(z["rng_state"])),
                    survival=str(z["survival"]),
                )
        except (OSError, EOFError, KeyError, ValueError, zipfile.BadZipFile) as exc:
            raise OptimisationError(f"Could not read checkpoint '{path}': {exc}") from exc


# --- dominance, sorting, crowding -------------------------------------------------------------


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
    hypervolume (:func:`analysis.design.pruning.prune_pcd_hv`; the module docstring says why).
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


def tournament(rank: np.ndarray, crowd: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` winners of binary tournaments: lower rank wins, then larger crowding, then a coin.

    The competitors are consecutive entries of shuffled permutations of the population, as many
    as ``2 n`` draws need (Deb's code, pymoo's ``TournamentSelection``): with ``n`` equal to the
    population size every individual plays exactly twice, so the best one is picked twice and
    the worst never.
    """
    size = len(rank)
    perms = np.concatenate([rng.permutation(size) for _ in range(-(-2 * n // size))])
    a, b = perms[: 2 * n].reshape(n, 2).T
    a_wins = (rank[a] < rank[b]) | ((rank[a] == rank[b]) & (crowd[a] > crowd[b]))
    b_wins = (rank[b] < rank[a]) | ((rank[a] == rank[b]) & (crowd[b] > crowd[a]))
    coin = rng.random(n) < 0.5
    return np.where(a_wins | (~b_wins & coin), a, b)


# --- variation operators ----------------------------------------------------------------------


def sbx_beta(u: np.ndarray | float, eta_c: float) -> np.ndarray:
    """Spread factor of unbounded SBX (Eq. 9): ``(2u)^(1/(eta+1))`` for ``u <= 0.5``, else
    ``(2(1-u))^(-1/(eta+1))``; ``u`` uniform on (0, 1)."""
    u = np.asarray(u, dtype=float)
    e = 1.0 / (eta_c + 1.0)
    with np.errstate(divide="ignore"):
        return np.where(u <= 0.5, (2.0 * u) ** e, (2.0 * (1.0 - u)) ** -e)


def sbx_betaq(
    y1: np.ndarray,
    y2: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    u: np.ndarray,
    eta_c: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Spread factors of bounded SBX (Deb's NSGA-II code) for ``y1 < y2``, given the uniform draw
    ``u``: the Eq. 9 distribution truncated so that ``(y1 + y2)/2 - beta_lo (y2 - y1)/2 >= xl``
    and ``(y1 + y2)/2 + beta_hi (y2 - y1)/2 <= xu``. Returns ``(beta_lo, beta_hi)``; with far
    bounds both equal :func:`sbx_beta` of ``u``."""
    delta = y2 - y1
    e = 1.0 / (eta_c + 1.0)

    def betaq(beta: np.ndarray) -> np.ndarray:
        alpha = 2.0 - beta ** -(eta_c + 1.0)
        lo = u <= 1.0 / alpha
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(lo, (u * alpha) ** e, (1.0 / (2.0 - u * alpha)) ** e)

    with np.errstate(invalid="ignore", divide="ignore"):
        return betaq(1.0 + 2.0 * (y1 - xl) / delta), betaq(1.0 + 2.0 * (xu - y2) / delta)


def sbx_children(
    y1: np.ndarray,
    y2: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    u: np.ndarray,
    eta_c: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Bounded SBX (Deb's NSGA-II code) for ``y1 < y2``, given the uniform draw ``u``.

    The spread distribution is truncated so that children fall within ``[xl, xu]``; with far
    bounds the children are ``(y1 + y2)/2 -/+ beta (y2 - y1)/2`` with ``beta`` from Eq. 9.
    Returns the lower and the upper child, clipped to the bounds.
    """
    b_lo, b_hi = sbx_betaq(y1, y2, xl, xu, u, eta_c)
    delta = y2 - y1
    c1 = 0.5 * ((y1 + y2) - b_lo * delta)
    c2 = 0.5 * ((y1 + y2) + b_hi * delta)
    return np.clip(c1, xl, xu), np.clip(c2, xl, xu)


def ndx_children(
    p1: np.ndarray, p2: np.ndarray, n_abs: np.ndarray, phi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Normal distribution crossover (Eqs. 10-11), given ``|N(0,1)|`` draws and uniform ``phi``:
    ``(p1 + p2)/2 +/- 1.481 (p1 - p2) |N| / 2``, the sign of child 1 positive for ``phi <= 0.5``."""
    s = np.where(phi <= 0.5, 1.0, -1.0)
    half = 0.5 * NDX_SCALE * (p1 - p2) * n_abs * s
    mid = 0.5 * (p1 + p2)
    return mid + half, mid - half


def hybrid_children(
    p1: np.ndarray,
    p2: np.ndarray,
    eta: float,
    beta: np.ndarray,
    n_abs: np.ndarray,
    phi: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Adaptive hybrid crossover (Eqs. 12-14, read as in the module docstring), unclipped.

    ``x1,2 = X/2 +/- Y/2 (eta beta + (1 - eta) s 1.481 |N|)``, ``X = p1 + p2``, ``Y = p1 - p2``,
    ``s = +1`` for ``phi <= 0.5`` else -1; ``eta`` is the Eq. 15 weight of SBX.
    """
    s = np.where(phi <= 0.5, 1.0, -1.0)
    spread = eta * beta + (1.0 - eta) * s * NDX_SCALE * n_abs
    X, Y = p1 + p2, p1 - p2
    return 0.5 * (X + spread * Y), 0.5 * (X - spread * Y)


def adaptive_eta(g: int, G: int) -> float:
    """SBX weight of the hybrid crossover at iteration ``g`` of ``G`` (Eq. 15, lg = log10):
    ``0.2 + 1/(1 + exp(|log10(G - g + 1)|))``; g = 1 is the first generation, g = G the last (0.7).
    """
    if G < 1 or not 0 <= g <= G:
        raise ValueError(f"need 0 <= g <= G and G >= 1, got g={g}, G={G}")
    return 0.2 + 1.0 / (1.0 + np.exp(abs(np.log10(G - g + 1))))


def crossover(
    P1: np.ndarray,
    P2: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    pc: float,
    eta_c: float,
    rng: np.random.Generator,
    hybrid_eta: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Children of parent rows ``P1``, ``P2`` (pairs, n_var): bounded SBX, or the Eq. 12-13 hybrid
    with SBX weight ``hybrid_eta``. A pair crosses with probability ``pc``, each of its variables
    with probability 0.5, and the two children swap each variable with probability 0.5."""
    n, m = P1.shape
    cross = (rng.random(n) < pc)[:, None] & (rng.random((n, m)) < SBX_VAR_PROB)
    cross &= np.abs(P1 - P2) > SBX_EPS
    u = rng.random((n, m))
    swap = rng.random((n, m)) < 0.5
    y1, y2 = np.minimum(P1, P2), np.maximum(P1, P2)
    with np.errstate(invalid="ignore", divide="ignore"):
        b_lo, b_hi = sbx_betaq(y1, y2, xl, xu, u, eta_c)
    if hybrid_eta is None:
        mid, half = 0.5 * (y1 + y2), 0.5 * (y2 - y1)
        lo, hi = mid - b_lo * half, mid + b_hi * half
    else:
        # Eqs. 12-13 with the bounded SBX spread on each side: the SBX part never leaves the
        # box; only the NDX part can, and is clipped.
        n_abs = np.abs(rng.standard_normal((n, m)))
        phi = rng.random((n, m))
        lo, _ = hybrid_children(y1, y2, hybrid_eta, b_lo, n_abs, phi)
        _, hi = hybrid_children(y1, y2, hybrid_eta, b_hi, n_abs, phi)
    lo, hi = np.clip(lo, xl, xu), np.clip(hi, xl, xu)
    first_low = P1 <= P2  # child 1 is the one on parent 1's side before the swap
    c1, c2 = np.where(first_low, lo, hi), np.where(first_low, hi, lo)
    c1, c2 = np.where(swap, c2, c1), np.where(swap, c1, c2)
    return np.where(cross, c1, P1), np.where(cross, c2, P2)


def polynomial_mutation(
    X: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    pm: float,
    eta_m: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Bounded polynomial mutation (Deb's code) of each variable with probability ``pm``."""
    mutate = rng.random(X.shape) < pm
    u = rng.random(X.shape)
    span = xu - xl
    d1, d2 = (X - xl) / span, (xu - X) / span
    e = 1.0 / (eta_m + 1.0)
    lo = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1) ** (eta_m + 1.0)
    hi = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2) ** (eta_m + 1.0)
    with np.errstate(invalid="ignore"):
        dq = np.where(u <= 0.5, lo**e - 1.0, 1.0 - hi**e)
    return np.where(mutate, np.clip(X + dq * span, xl, xu), X)


# --- DE local search (Sect. 2.4.2) ------------------------------------------------------------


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


# --- hypervolume ------------------------------------------------------------------------------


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


# --- evaluation -------------------------------------------------------------------------------


def serial_evaluator(fn: ObjectiveFn, X: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Evaluate the whole population in this process."""
    return fn(X)


def pool_evaluator(executor: Executor, n_chunks: int) -> Evaluator:
    """An evaluator that splits the population into ``n_chunks`` row blocks and maps ``fn`` over
    them with ``executor`` (e.g. a ``ProcessPoolExecutor``; ``fn`` must then be picklable)."""
    if n_chunks < 1:
        raise ValueError(f"need n_chunks >= 1, got {n_chunks}")

    def evaluate(fn: ObjectiveFn, X: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        chunks = [c for c in np.array_split(X, n_chunks) if len(c)]
        parts = list(executor.map(fn, chunks))
        F = np.vstack([p[0] for p in parts])
        G = None if parts[0][1] is None else np.vstack([p[1] for p in parts])
        return F, G

    return evaluate


def _evaluate(
    problem: Problem, X: np.ndarray, evaluator: Evaluator
) -> tuple[np.ndarray, np.ndarray]:
    F, G = evaluator(problem.fn, X)
    F = np.asarray(F, dtype=float)
    G = np.zeros((len(X), 0)) if G is None else np.asarray(G, dtype=float)
    if F.shape != (len(X), problem.n_obj) or G.shape != (len(X), problem.n_con):
        raise ValueError(
            f"problem {problem.name!r}: fn returned F {F.shape} and G {G.shape}, expected "
            f"{(len(X), problem.n_obj)} and {(len(X), problem.n_con)}"
        )
    if not (np.all(np.isfinite(F)) and np.all(np.isfinite(G))):
        raise ValueError(f"problem {problem.name!r}: fn returned NaN or infinite values")
    return F, G


# --- the algorithm ----------------------------------------------------------------------------


def _front_hv(F: np.ndarray, cv: np.ndarray, rank: np.ndarray, ref: np.ndarray | None) -> float:
    if ref is None:
        return float("nan")
    return hypervolume(F[(rank == 0) & (cv <= 0.0)], ref)


def _de_children(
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


def _de_kept(
    Fc: np.ndarray, cvc: np.ndarray, F: np.ndarray, cv: np.ndarray, pairs: np.ndarray
) -> np.ndarray:
    """Mask of the DE children that neither of their two parents constraint-dominates."""
    if len(pairs) == 0:
        return np.zeros(0, dtype=bool)
    d = dominance_matrix(np.vstack([Fc, F]), np.concatenate([cvc, cv]))
    k = np.arange(len(pairs))
    off = len(pairs)
    return ~(d[off + pairs[:, 0], k] | d[off + pairs[:, 1], k])


def _offspring(
    X: np.ndarray,
    others: np.ndarray,
    n: int,
    rank: np.ndarray,
    crowd: np.ndarray,
    rng: np.random.Generator,
    mate: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> np.ndarray:
    """``n`` offspring of the population ``X`` by tournament and ``mate(P1, P2) -> children``,
    none an exact copy of another, of a member of ``X`` or of a row of ``others`` (the DE
    children): duplicates are replaced by mating again, up to :data:`MATING_TRIES` matings in
    all; if a converged population still gives too few, the last mating's duplicates fill the
    rest, so that the generation spends its ``n`` evaluations."""
    Q = np.zeros((0, X.shape[1]))
    dups = Q
    seen = np.vstack([X, others])
    for _ in range(MATING_TRIES):
        need = n - len(Q)
        if need <= 0:
            break
        n_pairs = (need + 1) // 2
        parents = tournament(rank, crowd, 2 * n_pairs, rng)
        children = mate(X[parents[0::2]], X[parents[1::2]])[:need]
        new = first_occurrence(np.vstack([seen, Q, children]))[len(seen) + len(Q) :]
        Q, dups = np.vstack([Q, children[new]]), children[~new]
    return np.vstack([Q, dups[: n - len(Q)]])


def minimize(
    problem: Problem,
    algorithm: str = "nsga2",
    pop_size: int = 100,
    generations: int = 250,
    seed: int = 0,
    pc: float = 0.9,
    pm: float = 0.1,
    eta_c: float = 20.0,
    eta_m: float = 20.0,
    ref_point: Sequence[float] | np.ndarray | None = None,
    callback: Callback | None = None,
    evaluator: Evaluator | None = None,
    resume: str | Path | None = None,
    survival: str = "pruning",
) -> Result:
    """Run NSGA-II (``"nsga2"``) or the paper's improved variant (``"improved"``).

    Args:
        problem: the problem to minimise.
        algorithm: ``"nsga2"`` or ``"improved"`` (hybrid crossover and DE local search).
        pop_size: population size N (evaluations per generation: N).
        generations: total number of generations G (also the G of Eq. 15).
        seed: seed of the numpy Generator (ignored on resume: the saved RNG state is used).
        pc: crossover probability per pair of parents.
        pm: mutation probability per variable.
        eta_c, eta_m: distribution indices of SBX (the paper's gamma) and polynomial mutation.
        ref_point: if given, the hypervolume of the first front is recorded every generation.
        callback: called with a :class:`Result` after every generation; returning True stops
            the run (the result can be saved and resumed later).
        evaluator: ``evaluator(fn, X) -> (F, G)``, e.g. :func:`pool_evaluator`; default serial.
        resume: checkpoint written by :meth:`Result.save`; the run continues to ``generations``.
        survival: how the last front is cut, ``"pruning"``, ``"pruning-hv"`` (pruning with a
            hypervolume tie-break, two objectives), ``"even"`` (the exact most even subset, two
            objectives) or ``"crowding"`` (Deb 2002, the paper), see :func:`survive`.

    Each generation makes N offspring, none a copy of another or of the population (decision
    space; see :func:`_offspring`), so it costs exactly N evaluations; with ``"improved"`` the
    DE children (at most ``DE_SHARE`` N) are part of the N.

    Returns:
        The final population and its history.

    Raises:
        ValueError: on bad arguments or objective values of the wrong shape.
        OptimisationError: if ``resume`` is unreadable or from another problem or set-up.
    """
    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {ALGORITHMS}, got {algorithm!r}")
    if pop_size < 4 or generations < 0:
        raise ValueError(f"need pop_size >= 4 and generations >= 0, got {pop_size}, {generations}")
    if not (0.0 <= pc <= 1.0 and 0.0 <= pm <= 1.0):
        raise ValueError(f"pc and pm are probabilities, got pc={pc}, pm={pm}")
    if survival not in SURVIVALS:
        raise ValueError(f"survival must be one of {SURVIVALS}, got {survival!r}")
    evaluator = evaluator or serial_evaluator
    ref = None if ref_point is None else np.asarray(ref_point, dtype=float)
    xl, xu = problem.xl, problem.xu

    if resume is not None:
        saved = Result.load(resume)
        _check_resume(saved, resume, problem, algorithm, pop_size, survival)
        X, F, G, rank, crowd = saved.X, saved.F, saved.G, saved.rank, saved.crowding
        rng = np.random.Generator(np.random.PCG64())
        rng.bit_generator.state = saved.rng_state
        gen = saved.generation
        hist = [list(a) for a in (saved.history.generation, saved.history.evaluations)]
        hv_hist = list(saved.history.hypervolume)
    else:
        rng = np.random.default_rng(seed)
        X = xl + rng.random((pop_size, problem.n_var)) * (xu - xl)
        F, G = _evaluate(problem, X, evaluator)
        gen = 0
        hist = [[0], [pop_size]]
        _, rank, crowd = survive(F, violation(G), pop_size, survival)
        hv_hist = [_front_hv(F, violation(G), rank, ref)]

    def snapshot() -> Result:
        history = History(
            np.asarray(hist[0], dtype=int),
            np.asarray(hist[1], dtype=int),
            np.asarray(hv_hist, dtype=float),
        )
        return Result(
            X=X,
            F=F,
            G=G,
            history=history,
            problem=problem.name,
            algorithm=algorithm,
            generation=gen,
            generations=generations,
            pop_size=pop_size,
            rank=rank,
            crowding=crowd,
            rng_state=rng.bit_generator.state,
            survival=survival,
        )

    def mate(P1: np.ndarray, P2: np.ndarray) -> np.ndarray:
        c1, c2 = crossover(P1, P2, xl, xu, pc, eta_c, rng, eta)
        return polynomial_mutation(np.vstack([c1, c2]), xl, xu, pm, eta_m, rng)

    n_de_max = int(DE_SHARE * pop_size)
    while gen < generations:
        g = gen + 1
        eta = adaptive_eta(g, generations) if algorithm == "improved" else None
        # A fixed budget of N evaluations a generation: k DE children, N - k by crossover,
        # evaluated as one batch.
        if algorithm == "improved":
            D, pairs = _de_children(X, F, rank, n_de_max, rng)
        else:
            D, pairs = np.zeros((0, problem.n_var)), np.zeros((0, 2), dtype=int)
        Q = _offspring(X, D, pop_size - len(D), rank, crowd, rng, mate)
        Fn, Gn = _evaluate(problem, np.vstack([D, Q]), evaluator)
        evals = hist[1][-1] + len(Fn)
        k = len(D)
        de_keep = _de_kept(Fn[:k], violation(Gn[:k]), F, violation(G), pairs)
        sel = np.concatenate([de_keep, np.ones(len(Q), dtype=bool)])
        X = np.vstack([X, D[de_keep], Q])
        F, G = np.vstack([F, Fn[sel]]), np.vstack([G, Gn[sel]])
        keep, rank, crowd = survive(F, violation(G), pop_size, survival)
        X, F, G = X[keep], F[keep], G[keep]
        gen = g
        hist[0].append(gen)
        hist[1].append(evals)
        hv_hist.append(_front_hv(F, violation(G), rank, ref))
        if callback is not None and callback(snapshot()) is True:
            break
    return snapshot()


def _check_resume(
    saved: Result,
    path: str | Path,
    problem: Problem,
    algorithm: str,
    pop_size: int,
    survival: str,
) -> None:
    def refuse(what: str) -> None:
        raise OptimisationError(f"Cannot resume from '{path}': {what}")

    if saved.problem != problem.name:
        refuse(f"it is a run of problem {saved.problem!r}, not {problem.name!r}")
    if saved.X.shape[1] != problem.n_var or saved.F.shape[1] != problem.n_obj:
        refuse(f"its population has shape {saved.X.shape} / {saved.F.shape}, the problem differs")
    if saved.algorithm != algorithm:
        refuse(f"it is a run of algorithm {saved.algorithm!r}, not {algorithm!r}")
    if saved.pop_size != pop_size:
        refuse(f"it has pop_size {saved.pop_size}, not {pop_size}")
    if saved.survival != survival:
        refuse(f"it is a run with survival {saved.survival!r}, not {survival!r}")
