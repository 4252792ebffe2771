"""``vbench optimise``: multi-objective design runs (analysis.design.nsga2).

``vbench optimise suspension`` optimises the hydro-pneumatic strut over Table 3 on class D at 40
km/h (analysis.design.suspension_opt), clusters the front, picks the section 3.2.2 compromise,
rounds it to standard sizes (ISO 3320 bore and rod) and writes, into ``--out``: ``front.csv``,
``front.png``, ``clusters.csv``, ``chosen.yaml`` (a suspension file for ``vbench simulate
--suspension``) and ``resume.npz`` (the checkpoint, rewritten after every generation; ``--resume``
continues it). Existing output files are never overwritten (the checkpoint being resumed is the one
exception).

``vbench optimise bench-zdt`` runs ``analysis/bench/bench_zdt.py`` (the ZDT benchmark), if present.
"""

from __future__ import annotations

import argparse
import importlib
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from analysis.design import dask_eval, design_files, nsga2, rounding
from analysis.design import suspension_opt as so
from analysis.design.compromise import TYRE_TOLERANCE, compromise, kmeans, normalise
from analysis.design.problem_spec import VARIABLES, ProblemSpec, check_spec, load_problem_spec
from analysis.design.result import OptimisationError, Result
from vbench_core.errors import ConfigError, VbenchError
from vbench_core.eta import fmt_duration, remaining_s
from vbench_core.grammar import example, renamed

OUTPUTS = ("front.csv", "front.png", "clusters.csv", "chosen.yaml")
CHECKPOINT = "resume.npz"
BENCH_ZDT = Path(__file__).resolve().parents[2] / "analysis" / "bench" / "bench_zdt.py"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``optimise`` command group (``suspension``, ``bench-zdt``)."""
    opt = sub.add_parser("optimise", help="multi-objective optimisation (NSGA-II)")
    osub = opt.add_subparsers(
        dest="problem", required=True, parser_class=type(opt), metavar="{suspension,bench-zdt}"
    )
    p = osub.add_parser(
        "suspension",
        help="hydro-pneumatic strut, Table 3 on class D, 40 km/h",
        epilog=example(
            "vbench optimise suspension --pop-size 40 --generations 20 --workers 2 --out study/"
        ),
    )
    p.add_argument("--pop-size", type=int, default=200, help="population size")
    renamed(p, "--pop", "--pop-size N")
    p.add_argument("--generations", type=int, default=200, help="generations")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--seed", type=int, default=1, help="optimiser seed")
    p.add_argument(
        "--algorithm",
        choices=("improved", "nsga2"),
        default="improved",
        help="improved NSGA-II of section 2.4 (default) or classic NSGA-II",
    )
    p.add_argument(
        "--survival",
        choices=("pruning", "crowding"),
        default="pruning",
        help="cut of the last front: pruning (default) or the paper's one-pass crowding",
    )
    p.add_argument(
        "--roads",
        type=int,
        metavar="N",
        help="road realisations per speed (seeds from the first configured one, "
        "default 101, upwards; default 2)",
    )
    p.add_argument(
        "--speeds-kmh",
        metavar="LIST",
        help="comma-separated speeds (km/h) every design drives at (default: the study's 40)",
    )
    p.add_argument(
        "--sprung-mass-kg",
        metavar="LIST",
        help="comma-separated sprung masses (kg) a wheel carries, full to empty "
        "tank (default: the vehicle's sprung_mass_kg and empty_sprung_mass_kg, 2400,1650)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="evaluate on a local Dask cluster of N worker processes",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="evaluate on a running Dask cluster (e.g. tcp://host:8786)",
    )
    p.add_argument("--resume", type=Path, metavar="FILE", help="continue from a resume.npz")
    p.add_argument(
        "--config",
        type=Path,
        metavar="YAML",
        help="problem overrides: bounds, wall_margin_mm, road (see "
        "analysis.design.suspension_opt.load_problem_spec)",
    )
    p.add_argument("--k", type=int, default=3, help="K-means clusters (default 3, section 3.2.2)")
    p.add_argument(
        "--priority",
        choices=("balanced", "comfort"),
        default="balanced",
        help="compromise rule: cluster nearest the ideal acceleration/deflection "
        "(default) or the lowest-acceleration cluster",
    )
    p.set_defaults(func=cmd_suspension)
    # prefix "+": every argument, --help included, is bench_zdt.py's own
    z = osub.add_parser(
        "bench-zdt",
        add_help=False,
        prefix_chars="+",
        help="ZDT benchmark of the optimiser (its own arguments)",
    )
    z.add_argument("args", nargs="*", help="passed to analysis/bench/bench_zdt.py")
    z.set_defaults(func=cmd_bench_zdt)


def cmd_bench_zdt(args: argparse.Namespace) -> int:
    """Run ``analysis/bench/bench_zdt.py``'s ``main`` with the remaining arguments."""
    if not BENCH_ZDT.exists():
        raise VbenchError(f"bench-zdt is not available ('{BENCH_ZDT}' does not exist)")
    try:  # by its package name, so that its process pool can pickle its functions
        mod = importlib.import_module("analysis.bench.bench_zdt")
    except ImportError as exc:
        raise VbenchError(f"bench-zdt is not available: {exc}") from None
    main = getattr(mod, "main", None)
    if main is None:
        raise VbenchError(f"bench-zdt is not available ('{BENCH_ZDT}' has no main())")
    return int(main(list(args.args), prog="vbench optimise bench-zdt") or 0)


def _check_args(args: argparse.Namespace) -> None:
    if args.pop_size < 4:
        raise ConfigError(
            f"--pop-size must be >= 4 (a population to sort and select), got {args.pop_size}"
        )
    if args.generations < (0 if args.resume is not None else 1):
        raise ConfigError(
            f"--generations must be >= 1 (0 only with --resume: no generation would choose "
            f"from the random first population), got {args.generations}"
        )
    if args.seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    if args.k < 1:
        raise ConfigError(f"--k must be >= 1, got {args.k}")
    if args.roads is not None and args.roads < 1:
        raise ConfigError(f"--roads must be >= 1, got {args.roads}")
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {args.workers}")
    if args.resume is not None and not args.resume.is_file():
        raise ConfigError(f"resume file '{args.resume}' not found")
    out: Path = args.out
    if out.exists() and not out.is_dir():
        raise VbenchError(f"'{out}' exists and is not a folder")
    taken = [n for n in OUTPUTS if (out / n).exists()]
    ckpt = out / CHECKPOINT
    if ckpt.exists() and not (args.resume is not None and _same(args.resume, ckpt)):
        taken.append(CHECKPOINT)
    if taken:
        raise VbenchError(f"'{out / taken[0]}' exists; refusing to overwrite it")


def _number_list(text: str, flag: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if not values or not all(np.isfinite(v) and v > 0 for v in values):
        raise ConfigError(f"{flag} must be a comma-separated list of numbers > 0, got '{text}'")
    return values


def problem_spec(args: argparse.Namespace) -> Any:
    """The problem of ``--config`` (or the default), with ``--roads``, ``--speeds-kmh`` and
    ``--sprung-mass-kg`` applied."""
    spec = load_problem_spec(args.config) if args.config else ProblemSpec()
    road = spec.road
    if args.roads is not None:
        road = replace(road, seeds=tuple(range(road.seeds[0], road.seeds[0] + args.roads)))
    if args.speeds_kmh is not None:
        road = replace(road, speeds_kmh=_number_list(args.speeds_kmh, "--speeds-kmh"))
    spec = replace(spec, road=road)
    if args.sprung_mass_kg is not None:
        spec = replace(spec, sprung_masses_kg=_number_list(args.sprung_mass_kg, "--sprung-mass-kg"))
    check_spec(spec, "command line")
    return spec


@contextmanager
def _evaluator(args: argparse.Namespace) -> Iterator[Any]:
    """In-process evaluation (None), or a Dask evaluator for --workers / --scheduler."""
    if args.workers is None and args.scheduler is None:
        yield None
        return
    if args.workers is not None:
        cluster = dask_eval.local_cluster(args.workers)
    else:
        cluster = dask_eval.connect(args.scheduler)
    with cluster as client:
        yield dask_eval.DaskEvaluator(client)


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def cmd_suspension(args: argparse.Namespace) -> int:
    """Optimise, cluster, choose, round, write; one progress line per generation."""
    _check_args(args)
    spec = problem_spec(args)
    t0 = time.perf_counter()
    problem = so.SuspensionProblem(spec)
    nproblem = so.as_nsga2_problem(problem)
    if args.resume is not None:  # refuse a foreign checkpoint before creating the folder
        saved = Result.load(args.resume)
        why = None
        if saved.problem != nproblem.name:
            why = f"it is a run of problem {saved.problem!r}, not {nproblem.name!r} (this set-up)"
        elif saved.algorithm != args.algorithm:
            why = f"it is a run of algorithm {saved.algorithm!r}, not {args.algorithm!r}"
        elif saved.pop_size != args.pop_size:
            why = f"it has population {saved.pop_size}, not --pop-size {args.pop_size}"
        elif saved.survival != args.survival:
            why = f"it is a run with survival {saved.survival!r}, not {args.survival!r}"
        if why:
            raise OptimisationError(f"Cannot resume from '{args.resume}': {why}")
    args.out.mkdir(parents=True, exist_ok=True)
    ckpt = args.out / CHECKPOINT
    ref_f = problem.reference_F
    r = spec.road
    masses = [v.sprung_mass_kg for v in problem.vehicles]
    where = (
        f"{args.workers} local Dask worker(s)"
        if args.workers
        else f"Dask at {args.scheduler}"
        if args.scheduler
        else "in-process"
    )
    print(
        f"suspension: {len(r.seeds)} road(s) {r.road_class} at "
        f"{', '.join(f'{v:g}' for v in r.speeds_kmh)} km/h, sprung mass "
        f"{', '.join(f'{m:g}' for m in masses)} kg, {r.duration_s:g} s at {r.fs_hz} Hz "
        f"(seeds {', '.join(map(str, r.seeds))}), {args.algorithm} ({args.survival}), "
        f"pop {args.pop_size}, {args.generations} generations, {where}; "
        f"hp_original: {_fmt_f(ref_f)}",
        flush=True,
    )

    first: list[tuple[float, float]] = []  # (wall time, generation) of the first line: the pace

    def progress(res: Result) -> None:
        _save_atomic(res, ckpt)
        hv = so.normalised_hypervolume(res.F, res.G, ref_f)
        n_feas = int(np.sum(np.all(res.G <= 0.0, axis=1)))
        evals = int(res.history.evaluations[-1])
        now = time.perf_counter()
        if not first:
            first.append((now, res.generation))
        left = remaining_s(first[0], res.generation, res.generations, now)
        eta = f"  ETA {fmt_duration(left)}" if left is not None and left > 0 else ""
        print(
            f"gen {res.generation:4d}/{res.generations}  evals {evals:6d}  HV {hv:.5f}"
            f"  front {res.n_front:3d}  feasible {n_feas}/{len(res.F)}"
            f"  {now - t0:7.1f} s{eta}",
            flush=True,
        )

    try:
        with _evaluator(args) as evaluator:
            res = nsga2.minimize(
                nproblem,
                algorithm=args.algorithm,
                pop_size=args.pop_size,
                generations=args.generations,
                seed=args.seed,
                pc=0.9,
                pm=0.1,
                callback=progress,
                evaluator=evaluator,
                resume=args.resume,
                survival=args.survival,
            )
    except ValueError as exc:
        if isinstance(exc, VbenchError):
            raise
        raise ConfigError(str(exc)) from None
    _save_atomic(res, ckpt)  # also when no generation ran (0, or resumed at its end)
    summary = finish(problem, res, args.out, args.k, args.seed, args.priority)
    print(summary)
    print(
        f"wrote {', '.join(OUTPUTS)} and {CHECKPOINT} to {args.out}/ "
        f"({time.perf_counter() - t0:.1f} s)"
    )
    return 0


def _save_atomic(res: Any, path: Path) -> None:
    tmp = path.with_name(path.name + ".part")
    res.save(tmp)
    tmp.replace(path)


def _fmt_f(f: np.ndarray) -> str:
    return f"a {f[0]:.4f} m/s^2, defl {f[1] * 1e3:.2f} mm, tyre {f[2]:.1f} N"


def finish(problem: Any, res: Any, out: Path, k: int, seed: int, priority: str = "balanced") -> str:
    """Cluster the final front, choose, round, write the four outputs; returns a summary."""
    feas = np.all(res.G <= 0.0, axis=1)
    if not feas.any():
        raise VbenchError("no feasible design in the final population; nothing to choose")
    X, _ = res.front()
    X = np.unique(rounding.standard_sizes(X, problem.spec.bounds), axis=0)  # as evaluated
    ev = problem.evaluate(X)  # common random numbers: the same F as in the run
    F = ev.F
    ref_f = problem.reference_F
    k_eff = min(k, len(F))
    Fn = normalise(F)
    cl = kmeans(Fn, k_eff, seed)
    tyre_limit = (1.0 + TYRE_TOLERANCE) * ref_f[2]
    comp = compromise(F, cl.labels, cl.centres, Fn, tyre_limit, priority)
    x_best = X[comp.index]
    corners = rounding.grid_corners(x_best, problem.spec.bounds)
    ev_c = problem.evaluate(corners)
    pick = rounding.nearest_standard(ev_c.F, ev_c.G, F[comp.index], F)
    if pick is None:  # no feasible standard design: the nearest one, reported as infeasible
        x_round = rounding.round_design(x_best, problem.spec.bounds, problem.spec.wall_margin_mm)
    else:
        x_round = corners[pick]
    ev_r = problem.evaluate(x_round[None, :])
    design_files.write_front_csv(out / "front.csv", X, F, ev.peak_deflection_m, cl.labels)
    design_files.write_clusters_csv(out / "clusters.csv", cl, comp, X, F, ref_f)
    design_files.plot_front(out / "front.png", F, cl.labels, ref_f, comp.index, ev_r.F[0])
    rel, rel_r = F[comp.index] / ref_f, ev_r.F[0] / ref_f
    shift = rounding.ratio_shift(ev_r.F[0], F[comp.index], ref_f)
    honest = shift <= rounding.RATIO_SHIFT_MAX
    feasible = bool(np.all(ev_r.G <= 0.0))
    masses = ", ".join(f"{v.sprung_mass_kg:g}" for v in problem.vehicles)
    header = "\n".join(
        [
            "Hydro-pneumatic strut chosen by `vbench optimise suspension` "
            "(analysis.design.suspension_opt):",
            f"cluster {comp.cluster} of {k_eff} (K-means on the normalised front, '{priority}' "
            "compromise), the member nearest its centre,",
            "rounded to standard sizes (ISO 3320 bore and rod, V0 0.5 L, dz and dj 0.5 mm): of "
            f"its {len(corners)} neighbouring standard designs, the feasible one nearest it in "
            "the normalised objective space.",
            "Front point: "
            + ", ".join(f"{n} {v:.4g}" for n, v in zip(VARIABLES, x_best, strict=True)),
            f"On the optimisation roads (sprung mass {masses} kg), relative to hp_original: "
            "front point "
            + "/".join(f"{v:.3f}" for v in rel)
            + ", rounded "
            + "/".join(f"{v:.3f}" for v in rel_r)
            + " (accel/deflection/tyre load);",
            f"largest ratio shift {shift:.3f} ("
            + ("within" if honest else "NOT within")
            + f" {rounding.RATIO_SHIFT_MAX:g}); rounded design feasible: "
            + ("yes" if feasible else "NO")
            + f"; peak deflection {ev_r.peak_deflection_m[0] * 1e3:.1f} mm.",
            f"Problem {so.as_nsga2_problem(problem).name}, {res.algorithm}, pop {res.pop_size}, "
            f"{res.generation} generations.",
        ]
    )
    text = design_files.design_yaml(x_round, problem.base, header)
    with (out / "chosen.yaml").open("x") as fh:
        fh.write(text)
    lines = [f"front: {len(F)} designs; clusters (mean objectives / hp_original):"]
    for j in range(k_eff):
        mark = "  <- chosen" if j == comp.cluster else ("" if comp.admissible[j] else "  (tyre)")
        lines.append(
            f"  {j}: {int((cl.labels == j).sum()):3d} designs  "
            + "/".join(f"{v:.3f}" for v in comp.centre_objectives[j] / ref_f)
            + mark
        )
    lines.append(
        "chosen: "
        + ", ".join(f"{n} {v:.4g}" for n, v in zip(VARIABLES, x_best, strict=True))
        + " -> rounded "
        + ", ".join(f"{v:g}" for v in x_round)
    )
    lines.append(
        "relative to hp_original (accel/deflection/tyre): front point "
        + "/".join(f"{v:.3f}" for v in rel)
        + ", rounded "
        + "/".join(f"{v:.3f}" for v in rel_r)
        + f" (largest shift {shift:.3f}"
        + ("" if honest else f", NOT within {rounding.RATIO_SHIFT_MAX:g}")
        + ("" if feasible else "; the rounded design is NOT feasible")
        + ")"
    )
    return "\n".join(lines)
