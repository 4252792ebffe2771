"""A box-bounded multi-objective problem and how a batch of it is evaluated.

A problem is a vectorised function ``fn(X) -> (F, G)`` with ``X`` of shape (pop, n_var), ``F``
of shape (pop, n_obj) to be minimised and ``G`` of shape (pop, n_con) or None; a point is feasible
when every ``G <= 0``. Units are the problem's own. An :data:`Evaluator` runs ``fn`` over a batch:
in this process (:func:`serial_evaluator`), on a pool (:func:`pool_evaluator`) or on a Dask cluster
(:mod:`analysis.design.dask_eval`).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np

ObjectiveFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray | None]]
Evaluator = Callable[[ObjectiveFn, np.ndarray], tuple[np.ndarray, np.ndarray | None]]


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


def evaluate(
    problem: Problem, X: np.ndarray, evaluator: Evaluator
) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate ``X`` with ``evaluator`` and check the shapes and finiteness of ``F`` and ``G``.

    Returns:
        ``F`` (pop, n_obj) and ``G`` (pop, n_con; an empty column block if ``fn`` gave None).

    Raises:
        ValueError: naming the problem, on a wrong shape or a NaN/infinite value.
    """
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
