"""The state of an NSGA-II run: its population and history, saved to and resumed from npz."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from analysis.design.problem import Problem
from analysis.design.survival import violation
from vbench_core.errors import VbenchError


class OptimisationError(VbenchError, ValueError):
    """A run cannot start or resume: unreadable checkpoint, or one from another problem/run."""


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


def check_resume(
    saved: Result,
    path: str | Path,
    problem: Problem,
    algorithm: str,
    pop_size: int,
    survival: str,
) -> None:
    """Refuse a checkpoint ``saved`` (read from ``path``) of another problem or set-up.

    Raises:
        OptimisationError: naming the file and what differs.
    """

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
