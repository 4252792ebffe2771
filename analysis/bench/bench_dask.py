"""Benchmark: evaluation throughput of the suspension problem in-process and on local Dask
clusters of 1 and 2 workers, as ratios to in-process in the same run.

    .venv/bin/python analysis/bench/bench_dask.py [--pop-size 200] [--repeats 3] [--workers 1,2]
        [--config problem.yaml]

One batch is ``--pop-size`` random designs of Table 3's box (seed 0), the default problem (two 60 s
class D roads at 500 Hz) unless ``--config`` says otherwise. Each mode evaluates the batch once
to warm up (numba's cached kernels load in every new worker; timed apart as "start") and then
``--repeats`` times; the figure is the best repeat, in designs per second. Every mode's
objectives are checked equal, bit for bit, to in-process evaluation.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from analysis.design import dask_eval, problem_spec
from analysis.design import suspension_opt as so


def _timed(evaluate, X: np.ndarray, repeats: int) -> tuple[float, float, np.ndarray]:
    t0 = time.perf_counter()
    F, _ = evaluate(X)
    first = time.perf_counter() - t0
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        evaluate(X)
        best = min(best, time.perf_counter() - t0)
    return first, best, F


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pop-size", type=int, default=200, help="designs per batch")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workers", default="1,2", help="local cluster sizes to time")
    ap.add_argument("--config", help="problem YAML (suspension_opt.load_problem_spec)")
    args = ap.parse_args(argv)
    spec = (
        problem_spec.load_problem_spec(args.config) if args.config else problem_spec.ProblemSpec()
    )
    problem = so.SuspensionProblem(spec)
    rng = np.random.default_rng(0)
    X = problem.xl + rng.random((args.pop_size, problem.n_var)) * (problem.xu - problem.xl)
    rows = []
    t0 = time.perf_counter()
    first, best, F_ref = _timed(problem, X, args.repeats)
    rows.append(("in-process", 0.0, first, best))
    for n in (int(w) for w in args.workers.split(",") if w):
        t_up = time.perf_counter()
        with dask_eval.local_cluster(n) as client:
            up = time.perf_counter() - t_up
            ev = dask_eval.DaskEvaluator(client)
            first, best, F = _timed(lambda X, ev=ev: ev(problem, X), X, args.repeats)
        if not np.array_equal(F, F_ref):
            print(f"bench_dask: {n} worker(s) gave other objectives than in-process")
            return 1
        rows.append((f"{n} local worker(s)", up, first, best))
    base = args.pop_size / rows[0][3]
    r = spec.road
    print(
        f"Dask throughput: {args.pop_size} designs a batch, {len(r.seeds)} road(s) x "
        f"{len(r.speeds_kmh)} speed(s) of {r.duration_s:g} s at {r.fs_hz} Hz, best of "
        f"{args.repeats}; {time.perf_counter() - t0:.0f} s in all; objectives identical"
    )
    print(f"{'mode':20}{'cluster up s':>14}{'first batch s':>15}{'designs/s':>11}{'ratio':>8}")
    for name, up, first, best in rows:
        rate = args.pop_size / best
        print(f"{name:20}{up:14.1f}{first:15.2f}{rate:11.1f}{rate / base:8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
