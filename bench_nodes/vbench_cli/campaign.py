"""``vbench campaign``: every run of a campaign YAML in turn, each as ``vbench run`` plays
it, the suspensions of one repeat on that repeat's seed (common random numbers); run k of n
with the campaign's ETA, a closing table, ``campaign.json``. A Ctrl-C tapers the run under way
and no further run starts."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from vbench_cli.run import (
    add_run_args,
    configure_network,
    prepare,
    print_summary,
    refuse_out_file,
    run_one,
    warn_network,
)
from vbench_core import iso8608
from vbench_core.campaign import campaign_runs, load_campaign
from vbench_core.errors import VbenchError
from vbench_core.eta import fmt_duration
from vbench_core.exitcodes import EXIT_INTERRUPTED, outcome_exit
from vbench_core.grammar import example
from vbench_core.road import make_spec


def register(sub: Any) -> None:
    """Add the ``campaign`` command."""
    c = sub.add_parser(
        "campaign",
        help="run every run of a campaign YAML in turn",
        epilog=example("vbench campaign ros_ws/campaigns/paper_table9.yaml --out bags/"),
    )
    c.add_argument("campaign", type=Path, help="campaign YAML (see ros_ws/campaigns/)")
    c.add_argument("--out", type=Path, default=Path("bags"), help="folder for the campaign")
    add_run_args(c)
    c.set_defaults(func=cmd_campaign)


def cmd_campaign(args: argparse.Namespace) -> int:
    """``vbench campaign``: suspensions x repeats, each repeat on its own seed, shared by all
    the suspensions of that repeat (common random numbers)."""
    camp = load_campaign(args.campaign)
    net = configure_network(args)
    refuse_out_file(args.out, "the campaign's folder goes into")
    folder = args.out / camp["name"]
    if folder.exists():
        raise VbenchError(f"campaign folder '{folder}' exists; refusing to overwrite it")
    plans = []
    for run in campaign_runs(camp):
        common = {
            "seed": run.seed,
            "fs": 1000,
            "envelope": None,
            "ramp_in_s": 2.0,
            "ramp_out_s": 2.0,
        }
        if "drive" in camp:  # the drive file stands for the road
            ns = argparse.Namespace(**vars(args), drive=Path(camp["drive"]), **common)
            plans.append((ns, prepare(ns, run.suspension, folder / run.name, None)))
            continue
        ns = argparse.Namespace(
            **vars(args),
            road_class=camp["road_class"],
            gd_n0=None,
            waviness=2.0,
            speed_kmh=camp["speed_kmh"],
            duration_s=camp["duration_s"],
            method=camp["method"],
            highpass_hz=camp["highpass_hz"] or None,
            band_lo=iso8608.BAND_CPM[0],
            band_hi=iso8608.BAND_CPM[1],
            **common,
        )
        spec = make_spec(
            road_class=ns.road_class,
            speed_kmh=ns.speed_kmh,
            duration_s=ns.duration_s,
            method=ns.method,
            highpass_hz=ns.highpass_hz,
        )
        plans.append((ns, prepare(ns, run.suspension, folder / run.name, spec)))
    folder.mkdir(parents=True)
    if not args.json:
        print(net, file=sys.stderr)
    warn_network(args)
    results = []
    worst = 0
    t0 = time.monotonic()
    for i, (ns, plan) in enumerate(plans):
        if i and camp["pause_s"]:
            time.sleep(camp["pause_s"])  # the suspension comes to rest between runs
        if not args.json:
            print(campaign_line(i, plans, time.monotonic() - t0, ns.seed), file=sys.stderr)
        s = run_one(ns, plan)
        results.append(s)
        worst = max(worst, outcome_exit(s["outcome"]))
        if not args.json:
            print_summary(s)
        if s.get("interrupted") and i + 1 < len(plans):  # Ctrl-C: no further run starts
            print(
                f"campaign {camp['name']}: interrupted during run {i + 1}/{len(plans)}; "
                f"{len(plans) - i - 1} run(s) not run",
                file=sys.stderr,
            )
            worst = max(worst, EXIT_INTERRUPTED)
            break
    (folder / "campaign.json").write_text(
        json.dumps(
            {
                "campaign": camp,
                "runs": [{k: v for k, v in r.items() if k != "topics"} for r in results],
            },
            indent=2,
        )
    )
    if args.json:
        json.dump(results, sys.stdout, indent=2)
        print()
    else:
        print(f"campaign {camp['name']}: {len(results)} runs in {folder}")
        print(campaign_table(plans, results))
    return worst


def campaign_line(i: int, plans: list[Any], elapsed_s: float, seed: int) -> str:
    """``run k/n: suspension seed -> bag``, with the campaign's ETA from the sample time of the
    runs done (their pace) once one has run."""
    plan = plans[i][1]
    line = f"run {i + 1}/{len(plans)}: {plan.suspension} seed {seed} -> {plan.bag}"
    done = sum(p.total_samples for _, p in plans[:i])
    if i and done:
        left = sum(p.total_samples for _, p in plans[i:])
        line += f" (campaign ETA {fmt_duration(elapsed_s * left / done)})"
    return line


def campaign_table(plans: list[Any], results: list[dict[str, Any]]) -> str:
    """Every run's outcome and headline figures, one row each."""
    rows = [("run", "suspension", "seed", "outcome", "accel m/s^2", "defl mm", "tyre N")]
    results = [*results, *({"outcome": "not run"} for _ in plans[len(results) :])]
    for (ns, plan), r in zip(plans, results, strict=True):
        has = "rms_accel_mps2" in r
        rows.append(
            (
                plan.bag.name,
                plan.suspension,
                str(ns.seed),
                r["outcome"],
                f"{r['rms_accel_mps2']:.4f}" if has else "-",
                f"{r['rms_deflection_m'] * 1e3:.3f}" if has else "-",
                f"{r['rms_tire_load_n']:.1f}" if has else "-",
            )
        )
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    return "\n".join("  ".join(x.ljust(w) for x, w in zip(r, widths, strict=True)) for r in rows)
