"""``vbench compare``: the Table 9 comparison of recorded runs (analysis.compare)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``compare`` subcommand."""
    p = sub.add_parser("compare", help="compare recorded runs (the paper's Table 9)")
    p.add_argument("bags", nargs="+", type=Path, help="bags (folders or .mcap) or campaign folders")
    p.add_argument("--baseline", help="suspension to compare against (default hp_original)")
    p.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    p.add_argument("--report", type=Path, metavar="DIR", help="write report.md and PNG figures")
    p.set_defaults(func=cmd_compare)


def expand(paths: list[Path]) -> list[Path]:
    """Bags as given; a folder of bag folders (a campaign) stands for its bags, in the order
    its ``campaign.json`` ran them (the campaign's suspension order: Table 9's air spring,
    original, optimised), then any other bag in it by name."""
    out: list[Path] = []
    for p in paths:
        subs = sorted(d for d in p.iterdir() if (d / "metadata.yaml").exists()) if (
            p.is_dir() and not any(p.glob("*.mcap"))) else []  # fmt: skip
        out.extend(_campaign_order(p, subs) if subs else [p])
    return out


def _campaign_order(folder: Path, bags: list[Path]) -> list[Path]:
    """``bags`` (sorted) in the run order of ``folder/campaign.json``, if there is one."""
    from bench_nodes.errors import VbenchError

    f = folder / "campaign.json"
    if not f.exists():
        return bags
    try:
        ran = [Path(str(r["bag"])).name for r in json.loads(f.read_text())["runs"]]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise VbenchError(f"'{f}' is not a campaign record: {exc}") from None
    rank = {name: i for i, name in enumerate(ran)}
    return sorted(bags, key=lambda b: (rank.get(b.name, len(rank)), b.name))


def cmd_compare(args: argparse.Namespace) -> int:
    """Load every bag (any bad one: one line, exit 2), compare, print, report. A bag with
    messages left off its sample grid (foreign stamps, NaN) gives one warning line on stderr."""
    from analysis.compare import compare, summarise, table
    from bench_nodes.samplegrid import describe

    runs = []
    for b in expand(args.bags):
        try:
            runs.append(summarise(b))
        except ValueError as exc:  # a run too short for the analysis window or spectra
            from bench_nodes.errors import VbenchError

            raise VbenchError(f"'{b}': {exc}") from None
        if runs[-1].findings:
            print(f"warning: '{b}': not used: {describe(runs[-1].findings)}", file=sys.stderr)
    c = compare(runs, args.baseline)
    for r in runs:
        if r.recovered:
            print(r.recovered, file=sys.stderr)
    if args.report:
        from analysis.report import write_report

        md = write_report(c, args.report)
        print(f"report: {md}", file=sys.stderr)
    if args.json:
        print(json.dumps(c.as_dict(), indent=1))
    else:
        print(table(c))
    return 0
