"""Benchmark: the cost of pruning survival against one-pass crowding, as ratios in one run.

    .venv/bin/python analysis/bench/bench_survival.py [--repeats 200]

Two cases, each a merged population of 2N points cut to N: N = 50 on a two-objective front
(ZDT-like: the whole merged population non-dominated, 50 points pruned) and N = 200 on a
three-objective front (the suspension problem's population: points of the unit sphere's
positive octant). Each is timed with ``survive(..., "crowding")``, ``survive(..., "pruning")``
(two objectives also ``"pruning-hv"`` and the exact ``"even"`` cut) and, for reference, pymoo's
non-incremental ``calc_pcd`` / ``calc_mnn`` (recomputing from scratch after every removal) on
the same front, if pymoo is importable. Best of ``--repeats``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from analysis.design.survival import survive


def _best(fn: Callable[[], object], repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    f1 = rng.random(100)
    cases = {
        "2 objectives, 100 -> 50": np.column_stack([f1, 1.0 - np.sqrt(f1)]),
        "3 objectives, 400 -> 200": np.abs(rng.standard_normal((400, 3))),
    }
    cases["3 objectives, 400 -> 200"] /= np.linalg.norm(
        cases["3 objectives, 400 -> 200"], axis=1, keepdims=True
    )
    try:
        from pymoo.functions.standard.mnn import calc_mnn
        from pymoo.functions.standard.pruning_cd import calc_pcd
    except ImportError:
        calc_pcd = calc_mnn = None
    print(f"survival of one cut, best of {args.repeats}; ratios to one-pass crowding")
    print(
        f"{'case':26}{'crowding ms':>13}{'pruning ms':>12}{'ratio':>7}{'pymoo ms':>10}{'ratio':>7}"
    )
    for name, F in cases.items():
        n = len(F) // 2
        cv = np.zeros(len(F))
        t_c = _best(lambda F=F, n=n, cv=cv: survive(F, cv, n, "crowding"), args.repeats)
        t_p = _best(lambda F=F, n=n, cv=cv: survive(F, cv, n, "pruning"), args.repeats)
        ref = calc_pcd if F.shape[1] == 2 else calc_mnn
        if ref is not None:
            reps = max(1, args.repeats // 20)
            t_r = _best(lambda F=F, n=n, ref=ref: ref(F.copy(), n_remove=n), reps)
            extra = f"{t_r * 1e3:10.2f}{t_r / t_c:7.1f}"
        else:
            extra = f"{'-':>10}{'-':>7}"
        print(f"{name:26}{t_c * 1e3:13.2f}{t_p * 1e3:12.2f}{t_p / t_c:7.1f}{extra}")
        if F.shape[1] == 2:  # the hypervolume tie-break: O(1) more per removed point
            t_h = _best(lambda F=F, n=n, cv=cv: survive(F, cv, n, "pruning-hv"), args.repeats)
            print(f"{'  with pruning-hv':26}{'':13}{t_h * 1e3:12.2f}{t_h / t_c:7.1f}")
            t_e = _best(lambda F=F, n=n, cv=cv: survive(F, cv, n, "even"), args.repeats)
            print(f"{'  even (exact cut)':26}{'':13}{t_e * 1e3:12.2f}{t_e / t_c:7.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
