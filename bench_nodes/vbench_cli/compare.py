"""``vbench compare``: the Table 9 comparison of recorded runs (analysis.compare)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from analysis.compare import compare, summarise, table
from analysis.report import write_report
from vbench_bag.folders import expand
from vbench_core.errors import VbenchError
from vbench_core.samplegrid import describe


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``compare`` subcommand."""
    p = sub.add_parser("compare", help="compare recorded runs (the paper's Table 9)")
    p.add_argument("bags", nargs="+", type=Path, help="bags (folders or .mcap) or campaign folders")
    p.add_argument("--baseline", help="suspension to compare against (default hp_original)")
    p.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    p.add_argument("--report", type=Path, metavar="DIR", help="write report.md and PNG figures")
    p.set_defaults(func=cmd_compare)


def cmd_compare(args: argparse.Namespace) -> int:
    """Load every bag (any bad one: one line, exit 2), compare, print, report. A bag with
    messages left off its sample grid (foreign stamps, NaN) gives one warning line on stderr."""
    runs = []
    for b in expand(args.bags):
        try:
            runs.append(summarise(b))
        except ValueError as exc:  # a run too short for the analysis window or spectra
            raise VbenchError(f"'{b}': {exc}") from None
        if runs[-1].findings:
            print(f"warning: '{b}': not used: {describe(runs[-1].findings)}", file=sys.stderr)
    c = compare(runs, args.baseline)
    for r in runs:
        if r.recovered:
            print(r.recovered, file=sys.stderr)
    if args.report:
        md = write_report(c, args.report)
        print(f"report: {md}", file=sys.stderr)
    if args.json:
        print(json.dumps(c.as_dict(), indent=1))
    else:
        print(table(c))
    return 0
