"""Benchmark: our NSGA-II and the paper's improved variant on ZDT1/2/3/6, beside pymoo.

    .venv/bin/python analysis/bench/bench_zdt.py [--seeds 10] [--generations 3000] [--jobs 1]
        [--problems zdt1,zdt2,zdt3,zdt6] [--algorithms ours-nsga2,...] [--results FILE]
    .venv/bin/python analysis/bench/bench_zdt.py --load a.json b.json   # one table of saved runs

Settings of the paper's Sect. 3.1: population 50, 3000 generations, crossover probability 0.9,
mutation probability 0.1 (here per variable), SBX and polynomial-mutation indices 20. Every
algorithm gets the same operators and settings and the same evaluation budget, N (G + 1);
pymoo's (0.6.2, a benchmark-only dependency) NSGA2 (default crowding, or ``"pcd"`` pruning) and
SMSEMOA run when pymoo is importable, with their other defaults (duplicate elimination), to
that budget (``("n_eval", N (G + 1))``). Ours: ``ours-nsga2`` and ``ours-improved`` with
the exact even cut of the last front (``survival="even"``), ``...-hv`` with pruning and its
hypervolume tie-break (``"pruning-hv"``), ``...-pcd`` with plain pruning (``"pruning"``,
pymoo's ``"pcd"``), ``...-crowding`` with the paper's one-pass crowding.

Metrics of the final population's distinct non-dominated points against the 10 000-point true
front: SP (pymoo's spacing, Table 6), GD (Eq. 18), IGD, HV at (1.1, 1.1); the number of those
points (n_front), the evaluations spent, and the wall time per run.
The table gives mean ± sample sd over the seeds, and the paper's Table 6 SP for reference.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from analysis.design import nsga2, zdt
from analysis.design.result import Result
from vbench_core.eta import fmt_duration, remaining_s
from vbench_core.grammar import OneLineParser, example

PROBLEMS = ("zdt1", "zdt2", "zdt3", "zdt6")
# ours-<algorithm>[-hv|-pcd|-crowding]: analysis.design.nsga2 with survival "even" (the exact even
# cut), "pruning-hv" (pruning with a hypervolume tie-break), "pruning" or the paper's one-pass
# "crowding"; pymoo-nsga2-pcd: pymoo's NSGA2 with RankAndCrowding(crowding_func="pcd").
OURS = (
    "ours-nsga2",
    "ours-improved",
    "ours-nsga2-hv",
    "ours-improved-hv",
    "ours-nsga2-pcd",
    "ours-improved-pcd",
    "ours-nsga2-crowding",
    "ours-improved-crowding",
)
OURS_SURVIVAL = {"-hv": "pruning-hv", "-pcd": "pruning", "-crowding": "crowding"}  # none: even
PYMOO = ("pymoo-nsga2", "pymoo-nsga2-pcd", "pymoo-smsemoa")
DEFAULT_ALGORITHMS = ("ours-nsga2", "ours-improved", "pymoo-nsga2", "pymoo-smsemoa")
EXAMPLE = "--seeds 2 --generations 200 --problems zdt1 --algorithms ours-improved --jobs 2"
METRICS = ("SP", "GD", "IGD", "HV", "n_front", "evaluations", "time_s")
# Table 6: SP mean and sigma over 10 runs, (NSGA-II, improved NSGA-II).
PAPER_SP = {
    "zdt1": ((0.01727, 0.00364), (0.01243, 0.00138)),
    "zdt2": ((0.02143, 0.00508), (0.01561, 0.00210)),
    "zdt3": ((0.01792, 0.00339), (0.01656, 0.00257)),
    "zdt6": ((0.02359, 0.00764), (0.01807, 0.00292)),
}


def pymoo_version() -> str | None:
    """pymoo's version, or None if it is not importable."""
    try:
        import pymoo
    except ImportError:
        return None
    return str(pymoo.__version__)


def evaluation_budget(cfg: dict[str, Any]) -> int:
    """Evaluations of one run: the initial population and N per generation (as ours spends)."""
    return int(cfg["pop_size"] * (cfg["generations"] + 1))


def _run_pymoo(name: str, algo: str, seed: int, cfg: dict[str, Any]) -> tuple[np.ndarray, int]:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.algorithms.moo.sms import SMSEMOA
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.operators.survival.rank_and_crowding import RankAndCrowding
    from pymoo.optimize import minimize as pymoo_minimize

    ours = zdt.problem(name)

    class Wrapped(PymooProblem):
        def __init__(self) -> None:
            super().__init__(n_var=ours.n_var, n_obj=2, xl=ours.xl, xu=ours.xu)

        def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kw: Any) -> None:
            out["F"] = ours.fn(x)[0]

    kw: dict[str, Any] = {
        "pop_size": cfg["pop_size"],
        "crossover": SBX(prob=cfg["pc"], eta=cfg["eta_c"]),
        "mutation": PM(prob=1.0, prob_var=cfg["pm"], eta=cfg["eta_m"]),
    }
    if algo == "pymoo-nsga2-pcd":
        kw["survival"] = RankAndCrowding(crowding_func="pcd")
    algorithm = (SMSEMOA if algo == "pymoo-smsemoa" else NSGA2)(**kw)
    # The same evaluation count as ours: pymoo's ("n_gen", G) counts the initial population as
    # generation 1 and so spends N fewer; duplicates it drops are made up by later generations.
    res = pymoo_minimize(
        Wrapped(), algorithm, ("n_eval", evaluation_budget(cfg)), seed=seed, verbose=False
    )
    return np.atleast_2d(res.F), int(res.algorithm.evaluator.n_eval)


def run_ours(
    name: str, algo: str, cfg: dict, seed: int, callback: nsga2.Callback | None = None
) -> Result:
    """One run of one of ours (``OURS``) on ZDT ``name`` with the settings ``cfg``."""
    return nsga2.minimize(
        zdt.problem(name),
        "improved" if algo.startswith("ours-improved") else "nsga2",
        survival=next((v for k, v in OURS_SURVIVAL.items() if algo.endswith(k)), "even"),
        pop_size=cfg["pop_size"],
        generations=cfg["generations"],
        seed=seed,
        pc=cfg["pc"],
        pm=cfg["pm"],
        eta_c=cfg["eta_c"],
        eta_m=cfg["eta_m"],
        callback=callback,
    )


def run_one(name: str, algo: str, seed: int, cfg: dict[str, Any]) -> dict[str, Any]:
    """One run; returns its metrics (SP, GD, IGD, HV dimensionless, time_s in seconds), the
    evaluations it spent and the size of its distinct non-dominated front."""
    t0 = time.perf_counter()
    if algo in OURS:
        res = run_ours(name, algo, cfg, seed)
        F, evaluations = res.front()[1], res.evaluations
    else:
        F, evaluations = _run_pymoo(name, algo, seed, cfg)
    elapsed = time.perf_counter() - t0
    P = zdt.non_dominated(F)
    pf = zdt.true_front(name)
    return {
        "problem": name,
        "algorithm": algo,
        "seed": seed,
        "n_front": len(P),
        "SP": zdt.spacing(P) if len(P) > 1 else float("nan"),
        "GD": zdt.gd(P, pf),
        "IGD": zdt.igd(P, pf),
        "HV": zdt.hv(P),
        "evaluations": evaluations,
        "time_s": elapsed,
    }


def summarise(runs: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, tuple[float, float]]]]:
    """Mean and sample sd (0 for one seed) per problem, algorithm and metric."""
    out: dict[str, dict[str, dict[str, tuple[float, float]]]] = {}
    for r in runs:
        out.setdefault(r["problem"], {}).setdefault(r["algorithm"], {})
    for p, algos in out.items():
        for a in algos:
            rows = [r for r in runs if r["problem"] == p and r["algorithm"] == a]
            for m in METRICS:
                v = np.array([r[m] for r in rows], dtype=float)
                sd = float(np.std(v, ddof=1)) if len(v) > 1 else 0.0
                algos[a][m] = (float(np.mean(v)), sd)
    return out


def table(summary: dict[str, dict[str, dict[str, tuple[float, float]]]], algos: list[str]) -> str:
    """Side-by-side text table; the last column is the paper's Table 6 SP (NSGA-II / improved)."""
    w = 24
    head = f"{'problem':8}{'metric':8}" + "".join(f"{a:>{w}}" for a in algos)
    lines = [head + "   paper SP: NSGA-II / improved", "-" * (len(head) + 36)]
    for p, by_algo in summary.items():
        for i, m in enumerate(METRICS):
            fmt = {"time_s": "{:.3f}", "HV": "{:.4f}", "n_front": "{:.1f}"}.get(m, "{:.5f}")
            if m == "evaluations":
                fmt = "{:.0f}"
            cells = ""
            for a in algos:
                mean, sd = by_algo.get(a, {}).get(m, (float("nan"), float("nan")))
                cells += f"{fmt.format(mean) + ' ± ' + fmt.format(sd):>{w}}"
            extra = ""
            if m == "SP" and p in PAPER_SP:
                (c, cs), (im, ims) = PAPER_SP[p]
                extra = f"{c:.5f}±{cs:.5f} / {im:.5f}±{ims:.5f}"
            lines.append(f"{p if i == 0 else '':8}{m:8}{cells}   {extra}".rstrip())
        lines.append("")
    return "\n".join(lines)


def markdown(runs: list[dict[str, Any]], algos: list[str]) -> str:
    """One row per problem and metric (SP, HV, IGD, evaluations, n_front, time_s): mean ± sd
    and the number of seeds of every algorithm."""
    summary = summarise(runs)
    n = {(r["problem"], r["algorithm"]) for r in runs}
    counts = {k: sum(1 for r in runs if (r["problem"], r["algorithm"]) == k) for k in n}
    lines = ["| problem | metric | " + " | ".join(algos) + " |", "|---|---|" + "---|" * len(algos)]
    fmts = {
        "SP": "{:.5f}",
        "HV": "{:.4f}",
        "IGD": "{:.5f}",
        "evaluations": "{:.0f}",
        "n_front": "{:.1f}",
        "time_s": "{:.1f}",
    }
    for p, by_algo in summary.items():
        for m, fmt in fmts.items():
            cells = []
            for a in algos:
                if a not in by_algo:
                    cells.append("–")
                    continue
                mean, sd = by_algo[a][m]
                sd_text = "" if m == "evaluations" else " ± " + fmt.format(sd)
                cells.append(fmt.format(mean) + sd_text)
            lines.append(f"| {p.upper() if m == 'SP' else ''} | {m} | " + " | ".join(cells) + " |")
        seeds = [str(counts.get((p, a), 0)) for a in algos]
        lines.append("| | seeds | " + " | ".join(seeds) + " |")
    return "\n".join(lines)


def _print_saved(paths: list[str], as_markdown: bool = False) -> int:
    runs: list[dict[str, Any]] = []
    for path in paths:
        try:
            with open(path) as fh:
                doc = json.load(fh)
            runs.extend(doc["runs"])
        except (OSError, ValueError, KeyError) as exc:
            print(f"bench_zdt: cannot read runs from '{path}': {exc}", file=sys.stderr)
            return 2
        s = doc["settings"]
        print(
            f"{path}: pop {s['pop_size']}, {s['generations']} generations, pc {s['pc']}, "
            f"pm {s['pm']}/variable, seeds {doc['seeds']}, pymoo {doc['pymoo'] or 'absent'}"
        )
    unique: dict[tuple[str, str, int], dict[str, Any]] = {}
    for r in runs:  # a (problem, algorithm, seed) saved twice counts once
        unique.setdefault((r["problem"], r["algorithm"], r["seed"]), r)
    runs = list(unique.values())
    order = {a: i for i, a in enumerate(OURS + PYMOO)}
    algos = sorted(dict.fromkeys(r["algorithm"] for r in runs), key=lambda a: order.get(a, 99))
    print(markdown(runs, algos) if as_markdown else table(summarise(runs), algos))
    return 0


def parser(prog: str | None = None) -> OneLineParser:
    """The benchmark's arguments."""
    ap = OneLineParser(
        prog=prog,
        description=__doc__.split("\n\n")[0],
        epilog=example(f"{prog or 'bench_zdt.py'} {EXAMPLE}"),
    )
    ap.add_argument("--seeds", type=int, default=10, help="runs per algorithm (seeds s..s+n-1)")
    ap.add_argument("--first-seed", type=int, default=0, help="s, the first seed")
    ap.add_argument("--generations", type=int, default=3000, help="generations per run")
    ap.add_argument("--pop-size", type=int, default=50, help="population size")
    ap.add_argument("--pc", type=float, default=0.9, help="crossover probability per pair")
    ap.add_argument("--pm", type=float, default=0.1, help="mutation probability per variable")
    ap.add_argument("--eta-c", type=float, default=20.0, help="SBX distribution index")
    ap.add_argument("--eta-m", type=float, default=20.0, help="polynomial-mutation index")
    ap.add_argument("--problems", default=",".join(PROBLEMS), help="comma-separated")
    ap.add_argument(
        "--algorithms",
        default=",".join(DEFAULT_ALGORITHMS),
        help=f"comma-separated, of {', '.join(OURS + PYMOO)}",
    )
    ap.add_argument("--jobs", type=int, default=1, help="runs in parallel processes")
    ap.add_argument(
        "--json", action="store_true", help="print every run and the summary as JSON on stdout"
    )
    ap.add_argument(
        "--results", metavar="FILE", help="also write every run and the summary to this JSON file"
    )
    ap.add_argument(
        "--load",
        nargs="+",
        metavar="FILE",
        help="print one table of runs saved by --results; runs nothing",
    )
    ap.add_argument("--markdown", action="store_true", help="with --load: a Markdown table")
    return ap


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """Run the benchmark (or print saved runs); returns the exit code."""
    ap = parser(prog)
    argv = sys.argv[1:] if argv is None else argv
    i = argv.index("--json") if "--json" in argv else -1
    if 0 <= i < len(argv) - 1 and not argv[i + 1].startswith("-"):
        ap.error(f"--json is a flag (JSON on stdout): write '{argv[i + 1]}' with --results FILE")
    args = ap.parse_args(argv)
    if args.load:
        return _print_saved(args.load, args.markdown)

    version = pymoo_version()
    algos = [a for a in args.algorithms.split(",") if a]
    unknown = [a for a in algos if a not in OURS + PYMOO]
    problems = [p for p in args.problems.split(",") if p]
    if unknown or any(p not in PROBLEMS for p in problems):
        print(f"bench_zdt: unknown algorithm or problem in {algos} / {problems}", file=sys.stderr)
        return 2
    if version is None and any(a in PYMOO for a in algos):
        print("bench_zdt: pymoo not importable, skipping its algorithms", file=sys.stderr)
        algos = [a for a in algos if a not in PYMOO]
    cfg = {
        "pop_size": args.pop_size,
        "generations": args.generations,
        "pc": args.pc,
        "pm": args.pm,
        "eta_c": args.eta_c,
        "eta_m": args.eta_m,
    }
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [(p, a, s) for p in problems for a in algos for s in seeds]
    t0 = time.perf_counter()
    runs = []
    with contextlib.ExitStack() as stack:
        if args.jobs > 1:
            ex = stack.enter_context(ProcessPoolExecutor(args.jobs))
            done = ex.map(run_one, *zip(*jobs, strict=True), [cfg] * len(jobs))
        else:
            done = (run_one(p, a, s, cfg) for p, a, s in jobs)
        for k, run in enumerate(done, 1):
            runs.append(run)
            left = remaining_s((t0, 0), k, len(jobs), time.perf_counter())
            eta = f", ETA {fmt_duration(left)}" if left is not None and k < len(jobs) else ""
            print(
                f"run {k}/{len(jobs)}: {run['problem']} {run['algorithm']} seed {run['seed']}"
                f" ({fmt_duration(time.perf_counter() - t0)}{eta})",
                file=sys.stderr,
                flush=True,
            )
    summary = summarise(runs)
    doc = {"settings": cfg, "seeds": list(seeds), "pymoo": version, "runs": runs}
    doc["summary"] = summary
    text = json.dumps(doc, indent=1)
    if args.results:
        with open(args.results, "w") as fh:
            fh.write(text + "\n")
    if args.json:
        print(text)
        return 0
    print(
        f"ZDT benchmark: pop {args.pop_size}, {args.generations} generations, pc {args.pc}, "
        f"pm {args.pm}/variable, eta_c {args.eta_c}, eta_m {args.eta_m}, seeds {args.first_seed}"
        f"-{args.first_seed + args.seeds - 1}, "
        f"pymoo {version or 'absent'}; {time.perf_counter() - t0:.0f} s total, "
        f"{args.jobs} job(s)"
    )
    print(table(summary, algos))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
