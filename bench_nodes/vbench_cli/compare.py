"""``vbench compare``: the Table 9 comparison of recorded runs (analysis.compare)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from analysis.compare import compare, event_lines, summarise, table, warnings
from analysis.report import write_report
from vbench_bag.folders import expand
from vbench_core.errors import ConfigError, VbenchError
from vbench_core.grammar import example
from vbench_core.indicators import SETTLE_S
from vbench_core.samplegrid import describe


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``compare`` subcommand."""
    p = sub.add_parser(
        "compare",
        help="compare recorded runs (the paper's Table 9)",
        epilog=example(
            "vbench compare bags/reference",
            "vbench compare bags/mine/paper_table9 --report out/report",
        ),
    )
    p.add_argument("bags", nargs="+", type=Path, help="bags (folders or .mcap) or campaign folders")
    p.add_argument("--baseline", help="suspension to compare against (default hp_original)")
    p.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    p.add_argument("--report", type=Path, metavar="DIR", help="write report.md and PNG figures")
    p.add_argument(
        "--settle-s",
        type=float,
        default=SETTLE_S,
        metavar="S",
        help=f"time after the ramp-in left out of the analysis window (s, default {SETTLE_S:g})",
    )
    p.add_argument(
        "--allow-different-roads",
        action="store_true",
        help="compare runs that differ in a road or analysis field (prints a warning line)",
    )
    p.set_defaults(func=cmd_compare)


def cmd_compare(args: argparse.Namespace) -> int:
    """Load every bag (any bad one: one line, exit 2), compare, print, report. A bag with
    messages left off its sample grid (foreign stamps, NaN) gives one warning line on stderr;
    a run with events, one line after the table (``events: N (E errors, F e-stops) in
    '<bag>'``)."""
    if not args.settle_s >= 0.0:
        raise ConfigError(f"--settle-s must be >= 0 s, got {args.settle_s:g}")
    runs = []
    for b in expand(args.bags):
        try:
            runs.append(summarise(b, settle_s=args.settle_s))
        except ValueError as exc:  # a run too short for the analysis window or spectra
            raise VbenchError(f"'{b}': {exc}") from None
        if runs[-1].findings:
            print(f"warning: '{b}': not used: {describe(runs[-1].findings)}", file=sys.stderr)
    c = compare(runs, args.baseline, args.allow_different_roads)
    if c.differences:  # allowed, or compare() would have refused
        print(
            f"warning: --allow-different-roads: these runs differ in {'; '.join(c.differences)}: "
            "a change may come from the road or the analysis, not the suspension",
            file=sys.stderr,
        )
    for line in warnings(runs):
        print(line, file=sys.stderr)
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
        for line in event_lines(runs):
            print(line)
    return 0
