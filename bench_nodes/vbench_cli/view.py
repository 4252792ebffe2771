"""``vbench view``: recorded runs overlaid in the Rerun viewer (analysis.rerun_view)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from analysis.rerun_view import LIVE_MAX_POINTS, NAME_BY, view
from vbench_bag.folders import expand
from vbench_core.errors import VbenchError
from vbench_core.grammar import example, renamed


def register(sub: Any) -> None:
    """Add the ``view`` command."""
    p = sub.add_parser(
        "view",
        help="show recorded runs overlaid in the Rerun viewer",
        epilog=example("vbench view bags/reference", "vbench view bags/reference --rrd runs.rrd"),
    )
    p.add_argument(
        "bags",
        nargs="+",
        type=Path,
        metavar="BAG",
        help="bag folders, .mcap files or campaign folders (as compare takes)",
    )
    p.add_argument("--rrd", type=Path, metavar="FILE", help="write a .rrd file instead of viewing")
    renamed(p, "--save", "--rrd FILE")
    p.add_argument("--force", action="store_true", help="overwrite an existing --rrd file")
    p.add_argument(
        "--decimate",
        type=_positive_int,
        metavar="N",
        help=f"keep every Nth sample of the time series (default 1 with --rrd; live: the "
        f"smallest N that keeps {LIVE_MAX_POINTS} points per series)",
    )
    p.add_argument("--name-by", choices=NAME_BY, default="suspension", help="what names each run")
    p.set_defaults(func=cmd_view)


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {n}")
    return n


def cmd_view(args: argparse.Namespace) -> int:
    """``vbench view``."""
    if args.rrd is not None and args.rrd.exists() and not args.force:  # before any loading
        raise VbenchError(f"'{args.rrd}' exists; refusing to overwrite it (use --force)")
    runs = view(expand(args.bags), args.rrd, args.decimate, args.name_by, args.force)
    names = ", ".join(r.name for r in runs)
    where = f"wrote '{args.rrd}'" if args.rrd is not None else "sent to the Rerun viewer"
    print(f"{where}: {len(runs)} run(s): {names}")
    return 0
