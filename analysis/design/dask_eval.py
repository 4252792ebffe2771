"""Evaluating a population on a Dask cluster (``dask.distributed``).

:class:`DaskEvaluator` is an :data:`analysis.design.problem.Evaluator`: it splits a generation's
batch into row chunks, one task per chunk, runs the problem's function on each in the workers (for
the suspension problem: ``simulate_batch`` over the chunk), and stacks the results in order. The
function is sent to the cluster once (``Client.scatter``, broadcast to every worker) rather than
with every task, so a worker holds one copy of the problem and its roads.

Results equal in-process evaluation bit for bit when the function evaluates each row on its own
(as :class:`.suspension_opt.SuspensionProblem` and the ZDT functions do): the chunking
changes which process computes a row, not the arithmetic. On a heterogeneous cluster, numba's
compiled code may differ between CPU models; the workers of one run should then be alike.

Failure handling is Dask's: a task whose worker dies is re-run on another worker (up to
``distributed.scheduler.allowed-failures`` times, default 3, then ``KilledWorker``). If the
scheduler itself goes, the evaluation raises :class:`ClusterError`; ``vbench optimise`` has by
then written the last completed generation to its resume file.

:func:`local_cluster` starts a ``LocalCluster`` of worker processes (one thread each, numba
limited to its share of the cores); :func:`connect` joins a running scheduler, e.g. one started
by ``dask-jobqueue``'s ``SLURMCluster`` or by ``dask scheduler`` / ``dask worker`` by hand.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from concurrent.futures import CancelledError
from contextlib import contextmanager
from typing import Any

import numpy as np

from analysis.design.problem import ObjectiveFn
from vbench_core.errors import VbenchError

CONNECT_TIMEOUT_S = 20.0
CHUNKS_PER_THREAD = 1
"""Tasks per worker thread and generation: one keeps the batches per worker as large as
possible (``simulate_batch`` runs a batch in one numba kernel call)."""


class ClusterError(VbenchError):
    """The Dask cluster cannot be reached, or was lost during an evaluation."""


def _apply(fn: ObjectiveFn, X: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    return fn(X)


class DaskEvaluator:
    """``evaluator(fn, X) -> (F, G)`` that maps ``fn`` over row chunks of ``X`` on a cluster.

    Args:
        client: a connected ``distributed.Client``.
        n_chunks: tasks per evaluation; default: the cluster's worker threads at the time of
            each call (times :data:`CHUNKS_PER_THREAD`), so a cluster that grows is used.
    """

    def __init__(self, client: Any, n_chunks: int | None = None) -> None:
        if n_chunks is not None and n_chunks < 1:
            raise ValueError(f"need n_chunks >= 1, got {n_chunks}")
        self.client = client
        self.n_chunks = n_chunks
        self._fn: ObjectiveFn | None = None
        self._fn_future: Any = None

    def _chunks(self) -> int:
        if self.n_chunks is not None:
            return self.n_chunks
        threads = self.client.nthreads()
        return max(1, CHUNKS_PER_THREAD * sum(threads.values()))

    def __call__(self, fn: ObjectiveFn, X: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        try:
            parts = self._gather(fn, X)
        except CancelledError:
            # the scattered objective lost with a worker that died (Dask then cancels the tasks
            # that need it, "already forgotten", as a CI run saw): scatter it again, run again
            self._fn = None
            parts = self._gather(fn, X)
        F = np.vstack([p[0] for p in parts])
        G = None if parts[0][1] is None else np.vstack([p[1] for p in parts])
        return F, G

    def _gather(self, fn: ObjectiveFn, X: np.ndarray) -> list[Any]:
        try:
            if fn is not self._fn:
                self._fn_future = self.client.scatter(fn, broadcast=True, hash=False)
                self._fn = fn
            chunks = [c for c in np.array_split(X, min(self._chunks(), len(X))) if len(c)]
            futures = self.client.map(_apply, [self._fn_future] * len(chunks), chunks, pure=False)
            return list(self.client.gather(futures))
        except (OSError, TimeoutError) as exc:  # CommClosedError is an OSError
            raise ClusterError(f"Dask cluster lost during an evaluation: {exc}") from exc
        except Exception as exc:
            if type(exc).__name__ == "KilledWorker":
                raise ClusterError(f"Dask gave up on a chunk, its workers died: {exc}") from exc
            raise


@contextmanager
def local_cluster(n_workers: int) -> Iterator[Any]:
    """A ``Client`` of a new local cluster of ``n_workers`` processes, one thread each; numba
    in each worker gets ``cores // n_workers`` threads (at least 1). Closed on exit."""
    # dask's distributed is heavy and optional: imported only for a cluster run
    from distributed import Client, LocalCluster

    if n_workers < 1:
        raise ValueError(f"need n_workers >= 1, got {n_workers}")
    numba_threads = max(1, (os.cpu_count() or 1) // n_workers)
    cluster = LocalCluster(
        n_workers=n_workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        # no dashboard; its HTTP endpoints on a free port (several runs share a machine)
        scheduler_kwargs={"dashboard_address": ":0"},
        env={"NUMBA_NUM_THREADS": str(numba_threads)},
    )
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


@contextmanager
def connect(address: str, timeout_s: float | None = None) -> Iterator[Any]:
    """A ``Client`` of the running scheduler at ``address`` (e.g. ``tcp://host:8786``).

    Raises:
        ClusterError: if no scheduler answers there within ``timeout_s`` (default
            :data:`CONNECT_TIMEOUT_S`).
    """
    # dask's distributed is heavy and optional: imported only for a cluster run
    from distributed import Client

    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S if timeout_s is None else timeout_s)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ClusterError(f"Could not connect to the Dask scheduler '{address}': {exc}") from None
    try:
        yield client
    finally:
        client.close()
