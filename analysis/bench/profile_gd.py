"""Profile: how close the first front is to the true ZDT front, generation by generation.

    .venv/bin/python analysis/bench/profile_gd.py [--problem zdt1] [--generations 1000]
        [--seed 0] [--every 100] [--algorithms ours-improved,ours-improved-pcd,pymoo-smsemoa]

Prints GD (Eq. 18), SP, IGD and HV of the distinct non-dominated points of the population every
``--every`` generations, for each algorithm of :mod:`analysis.bench.bench_zdt` (the same settings:
pop 50, pc 0.9, pm 0.1 per variable, eta 20). This is what showed that pruning alone stalls a
little behind ZDT1's front (the ``"pruning-hv"`` survival of :mod:`analysis.design.nsga2`). pymoo
counts the initial population as generation 1, so its rows are at ``n_gen - 1``.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from analysis.bench import bench_zdt
from analysis.design import zdt
from analysis.design.result import Result


def _row(algo: str, gen: int, F: np.ndarray, pf: np.ndarray) -> str:
    P = zdt.non_dominated(F)
    sp = zdt.spacing(P) if len(P) > 1 else float("nan")
    return (
        f"{algo:24}{gen:6d}{len(P):5d}  GD {zdt.gd(P, pf):.2e}  SP {sp:.5f}  "
        f"IGD {zdt.igd(P, pf):.5f}  HV {zdt.hv(P):.5f}"
    )


def profile_ours(algo: str, name: str, cfg: dict[str, Any], seed: int, every: int) -> list[str]:
    """Rows of one run of ours (``ours-<algorithm>[-pcd|-crowding]``)."""
    pf = zdt.true_front(name)
    rows: list[str] = []

    def record(res: Result) -> None:
        if res.generation % every == 0:
            rows.append(_row(algo, res.generation, res.front()[1], pf))

    bench_zdt.run_ours(name, algo, cfg, seed, callback=record)
    return rows


def profile_smsemoa(name: str, cfg: dict[str, Any], seed: int, every: int) -> list[str]:
    """Rows of one run of pymoo's SMS-EMOA with the benchmark's operators and budget."""
    from pymoo.algorithms.moo.sms import SMSEMOA
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.optimize import minimize as pymoo_minimize

    ours = zdt.problem(name)
    pf = zdt.true_front(name)
    rows: list[str] = []

    class Wrapped(PymooProblem):
        def __init__(self) -> None:
            super().__init__(n_var=ours.n_var, n_obj=2, xl=ours.xl, xu=ours.xu)

        def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kw: Any) -> None:
            out["F"] = ours.fn(x)[0]

    class Record(Callback):
        def notify(self, algorithm: Any) -> None:
            gen = algorithm.n_gen - 1
            if gen % every == 0:
                rows.append(_row("pymoo-smsemoa", gen, algorithm.pop.get("F"), pf))

    algorithm = SMSEMOA(
        pop_size=cfg["pop_size"],
        crossover=SBX(prob=cfg["pc"], eta=cfg["eta_c"]),
        mutation=PM(prob=1.0, prob_var=cfg["pm"], eta=cfg["eta_m"]),
    )
    budget = ("n_eval", bench_zdt.evaluation_budget(cfg))
    pymoo_minimize(Wrapped(), algorithm, budget, seed=seed, callback=Record(), verbose=False)
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problem", default="zdt1", choices=bench_zdt.PROBLEMS)
    ap.add_argument("--generations", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--every", type=int, default=100, help="print every this many generations")
    ap.add_argument("--algorithms", default="ours-improved,ours-improved-pcd,pymoo-smsemoa")
    args = ap.parse_args(argv)
    algos = [a for a in args.algorithms.split(",") if a]
    unknown = [a for a in algos if a not in (*bench_zdt.OURS, "pymoo-smsemoa")]
    if unknown or args.every < 1 or args.generations < 1:
        print(
            f"profile_gd: unknown algorithm {unknown} or bad --every/--generations", file=sys.stderr
        )
        return 2
    cfg = {
        "pop_size": 50,
        "generations": args.generations,
        "pc": 0.9,
        "pm": 0.1,
        "eta_c": 20.0,
        "eta_m": 20.0,
    }
    print(f"{args.problem}, seed {args.seed}: algorithm, generation, points, GD, SP, IGD, HV")
    for algo in algos:
        if algo == "pymoo-smsemoa":
            rows = profile_smsemoa(args.problem, cfg, args.seed, args.every)
        else:
            rows = profile_ours(algo, args.problem, cfg, args.seed, args.every)
        print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
