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

This module is the generation loop, :func:`minimize`; its parts have their own modules, as in
pymoo: :mod:`.problem` (the problem and its evaluators), :mod:`.operators` (tournament, crossover,
mutation), :mod:`.local_search` (the DE step), :mod:`.survival` (sorting, crowding, the cut of the
last front), :mod:`.hypervolume` and :mod:`.result` (the run's state and its checkpoints).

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

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from analysis.design.hypervolume import hypervolume
from analysis.design.local_search import de_children, de_kept
from analysis.design.operators import adaptive_eta, crossover, polynomial_mutation, tournament
from analysis.design.problem import Evaluator, Problem, evaluate, serial_evaluator
from analysis.design.pruning import first_occurrence
from analysis.design.result import History, Result, check_resume
from analysis.design.survival import SURVIVALS, survive, violation

Callback = Callable[[Result], bool | None]

ALGORITHMS = ("nsga2", "improved")
MATING_TRIES = 10
"""Matings per generation (the first included) to replace offspring that duplicate another
offspring or a member of the population (pymoo's ``Mating`` tries up to 100)."""
DE_SHARE = 0.5
"""At most this share of a generation's N evaluations goes to DE children (the rest: crossover)."""


def _front_hv(F: np.ndarray, cv: np.ndarray, rank: np.ndarray, ref: np.ndarray | None) -> float:
    if ref is None:
        return float("nan")
    return hypervolume(F[(rank == 0) & (cv <= 0.0)], ref)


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
        evaluator: ``evaluator(fn, X) -> (F, G)``, e.g. :func:`.problem.pool_evaluator`;
            default serial.
        resume: checkpoint written by :meth:`.result.Result.save`; the run continues to
            ``generations``.
        survival: how the last front is cut, ``"pruning"``, ``"pruning-hv"`` (pruning with a
            hypervolume tie-break, two objectives), ``"even"`` (the exact most even subset, two
            objectives) or ``"crowding"`` (Deb 2002, the paper), see :func:`.survival.survive`.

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
        check_resume(saved, resume, problem, algorithm, pop_size, survival)
        X, F, G, rank, crowd = saved.X, saved.F, saved.G, saved.rank, saved.crowding
        rng = np.random.Generator(np.random.PCG64())
        rng.bit_generator.state = saved.rng_state
        gen = saved.generation
        hist = [list(a) for a in (saved.history.generation, saved.history.evaluations)]
        hv_hist = list(saved.history.hypervolume)
    else:
        rng = np.random.default_rng(seed)
        X = xl + rng.random((pop_size, problem.n_var)) * (xu - xl)
        F, G = evaluate(problem, X, evaluator)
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
            D, pairs = de_children(X, F, rank, n_de_max, rng)
        else:
            D, pairs = np.zeros((0, problem.n_var)), np.zeros((0, 2), dtype=int)
        Q = _offspring(X, D, pop_size - len(D), rank, crowd, rng, mate)
        Fn, Gn = evaluate(problem, np.vstack([D, Q]), evaluator)
        evals = hist[1][-1] + len(Fn)
        k = len(D)
        de_keep = de_kept(Fn[:k], violation(Gn[:k]), F, violation(G), pairs)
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
