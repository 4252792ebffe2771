"""Evaluation on a real local Dask cluster (analysis.design.dask_eval): worker processes, real
scheduler, the same results as in-process evaluation bit for bit, a worker killed mid-run."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from analysis.design import dask_eval, nsga2, zdt
from analysis.design.problem import Problem
from analysis.design.result import Result
from vbench_cli.main import main

pytest.importorskip("distributed")


class DiesOnce:
    """ZDT1, except that the first process to evaluate a chunk after ``marker`` is created
    exits hard (as a worker killed by the OS would), once."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, None]:
        if not self.marker.exists():
            self.marker.write_text(str(os.getpid()))
            os._exit(1)
        return zdt.zdt1(X)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    with dask_eval.local_cluster(2) as c:
        yield c


def test_local_cluster_is_two_single_thread_processes(client: Any) -> None:
    threads = client.nthreads()
    assert sorted(threads.values()) == [1, 1]
    pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids
    numba = set(client.run(lambda: os.environ.get("NUMBA_NUM_THREADS")).values())
    assert numba == {str(max(1, (os.cpu_count() or 1) // 2))}


def test_same_run_as_in_process_and_a_dead_worker_is_retried(client: Any, tmp_path: Path) -> None:
    ev = dask_eval.DaskEvaluator(client)
    p = zdt.problem("zdt1")
    local = nsga2.minimize(p, "improved", pop_size=20, generations=6, seed=4)
    remote = nsga2.minimize(p, "improved", pop_size=20, generations=6, seed=4, evaluator=ev)
    np.testing.assert_array_equal(remote.X, local.X)
    np.testing.assert_array_equal(remote.F, local.F)
    # A worker exits while running its chunk: Dask re-runs the chunk, the run is unchanged.
    marker = tmp_path / "died"
    dying = Problem("zdt1", DiesOnce(marker), p.xl, p.xu, n_obj=2)
    again = nsga2.minimize(dying, "improved", pop_size=20, generations=6, seed=4, evaluator=ev)
    assert marker.exists()
    np.testing.assert_array_equal(again.X, local.X)
    assert int(marker.read_text()) not in set(client.run(os.getpid).values())  # it is gone


def test_chunks_follow_the_cluster_and_keep_the_row_order(client: Any) -> None:
    X = np.random.default_rng(1).random((7, 30))
    F, G = dask_eval.DaskEvaluator(client, n_chunks=5)(zdt.zdt1, X)
    np.testing.assert_array_equal(F, zdt.zdt1(X)[0])
    assert G is None
    client.wait_for_workers(2, timeout=60)  # the nanny restarts a worker that died
    assert dask_eval.DaskEvaluator(client)._chunks() == 2
    with pytest.raises(ValueError):
        dask_eval.DaskEvaluator(client, n_chunks=0)


def test_cli_workers_write_the_same_front_as_in_process(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = tmp_path / "problem.yaml"
    cfg.write_text("road:\n  duration_s: 8.0\n  seeds: [3]\n")
    common = [
        "optimise",
        "suspension",
        "--config",
        str(cfg),
        "--pop-size",
        "20",
        "--generations",
        "3",
    ]
    assert main([*common, "--out", str(tmp_path / "A")]) == 0
    assert main([*common, "--workers", "2", "--out", str(tmp_path / "B")]) == 0
    out = capsys.readouterr().out
    assert "2 local Dask worker(s)" in out
    a, b = (tmp_path / d / "front.csv" for d in "AB")
    assert a.read_bytes() == b.read_bytes()
    assert len(a.read_text().splitlines()) > 2


def test_cli_refuses_a_scheduler_that_does_not_answer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(dask_eval, "CONNECT_TIMEOUT_S", 2.0)
    cfg = tmp_path / "problem.yaml"
    cfg.write_text("road:\n  duration_s: 8.0\n  seeds: [3]\n")
    rc = main(
        [
            "optimise",
            "suspension",
            "--config",
            str(cfg),
            "--pop-size",
            "8",
            "--generations",
            "1",
            "--scheduler",
            "tcp://127.0.0.1:9",
            "--out",
            str(tmp_path / "o"),
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1
    assert "Could not connect to the Dask scheduler 'tcp://127.0.0.1:9'" in err
    rc = main(
        ["optimise", "suspension", "--pop-size", "8", "--workers", "0", "--out", str(tmp_path)]
    )
    assert rc == 2 and "--workers must be >= 1" in capsys.readouterr().err


def test_scheduler_death_raises_and_the_checkpoint_resumes(tmp_path: Path) -> None:
    import dask

    p = zdt.problem("zdt1")
    full = nsga2.minimize(p, "improved", pop_size=20, generations=5, seed=6)
    ckpt = tmp_path / "resume.npz"
    quick = dask.config.set({"distributed.comm.timeouts.connect": "3s"})
    with quick, dask_eval.local_cluster(1) as c:
        cluster = c.cluster

        def save_then_kill(res: Result) -> None:
            res.save(ckpt)  # as vbench optimise does after every generation
            if res.generation == 2:
                cluster.sync(cluster.scheduler.close)

        ev = dask_eval.DaskEvaluator(c)
        with pytest.raises(dask_eval.ClusterError, match="cluster lost"):
            nsga2.minimize(
                p,
                "improved",
                pop_size=20,
                generations=5,
                seed=6,
                evaluator=ev,
                callback=save_then_kill,
            )
    assert Result.load(ckpt).generation == 2
    rest = nsga2.minimize(p, "improved", pop_size=20, generations=5, resume=ckpt)
    np.testing.assert_array_equal(rest.X, full.X)
