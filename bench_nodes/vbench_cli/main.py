"""``vbench``: the user's entry point. Subcommands register themselves from small modules.

Every error a user can cause prints one line on stderr and exits with code 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from vbench_core import run_metadata
from vbench_core.errors import VbenchError
from vbench_core.exitcodes import EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_INTERRUPTED
from vbench_core.grammar import OneLineParser

COMMANDS = (
    "road",
    "simulate",
    "run",
    "campaign",
    "compare",
    "optimise",
    "view",
    "replay",
    "drive",
    "bench",
    "console",
)
"""The subcommands, in the order of ``vbench --help``: each a module ``vbench_cli.<name>``
with a ``register(sub)``."""


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser: with every subcommand, or, when ``argv`` starts with one, with that one
    alone (so that a command imports only what it uses: memory, start time)."""
    parser = OneLineParser(
        prog="vbench", description="vbench: quarter-car suspension test bench on ROS 2 Jazzy"
    )
    # the version every bag records as `software` in its run metadata
    parser.add_argument(
        "--version", action="version", version=f"vbench {run_metadata.git_describe()}"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    first = argv[0] if argv else None
    for name in (first,) if first in COMMANDS else COMMANDS:
        importlib.import_module(f"vbench_cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code."""
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(argv).parse_args(argv)
    try:
        rc = int(args.func(args) or 0)
        sys.stdout.flush()  # a reader that went away shows here, not in Python's exit
        return rc
    except VbenchError as exc:
        print(f"vbench: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # the reader of our output went away (``| head``): say nothing
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except OSError as exc:  # a path given that cannot be made or written (a file as --out, ...)
        where = f": '{exc.filename}'" if exc.filename else ""
        print(f"vbench: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("vbench: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
