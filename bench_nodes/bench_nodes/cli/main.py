"""``vbench``: the user's entry point. Subcommands register themselves from small modules.

Every error a user can cause prints one line on stderr and exits with code 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from bench_nodes.errors import VbenchError

EXIT_BAD_INPUT = 2


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit code 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``vbench <cmd>: error: message`` and exit 2."""
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every subcommand."""
    from analysis import rerun_view
    from bench_nodes.cli import compare, optimise, road, run, simulate

    parser = OneLineParser(
        prog="vbench", description="vbench: quarter-car suspension test bench on ROS 2 Jazzy"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    road.register(sub)
    simulate.register(sub)
    run.register(sub)
    compare.register(sub)
    optimise.register(sub)
    rerun_view.register(sub)
    register_replay(sub)
    return parser


def register_replay(sub: argparse._SubParsersAction) -> None:
    """Add ``vbench replay``: runs the replay node (bench_nodes.replay) in this process, with
    these flags as its ROS parameters (rclpy is imported only when the command runs)."""
    from pathlib import Path

    p = sub.add_parser("replay", help="republish a bag's messages with their recorded timing")
    p.add_argument("bag", type=Path, help="bag folder or .mcap")
    p.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    p.add_argument("--loop", action="store_true", help="repeat until Ctrl-C")
    p.add_argument("--topics", nargs="+", metavar="T",
                   help="topics to replay (default: all but /vbench/estop, never replayed "
                        "unless named)")  # fmt: skip
    p.add_argument("--start-s", type=float, default=0.0, help="window start after the first "
                   "message (s, bag time)")  # fmt: skip
    p.add_argument("--duration-s", type=float, help="window length (s, bag time; default: all)")
    p.add_argument("--clock", action="store_true", help="publish /clock at 100 Hz (bag time)")
    p.add_argument("--wait-subscribers", type=int, default=0, metavar="N",
                   help="wait until every topic has N subscribers (default 0)")  # fmt: skip
    p.add_argument("--wait-timeout-s", type=float, default=30.0, help="for --wait-subscribers")
    p.set_defaults(func=cmd_replay)


def cmd_replay(args: argparse.Namespace) -> int:
    """Check the flags, then run the replay node until the bag ends (or Ctrl-C)."""
    from bench_nodes.errors import ConfigError

    if not args.rate > 0.0:
        raise ConfigError(f"--rate must be > 0, got {args.rate:g}")
    if args.duration_s is not None and not args.duration_s > 0.0:
        raise ConfigError(f"--duration-s must be > 0, got {args.duration_s:g}")
    if not args.start_s >= 0.0 or args.wait_subscribers < 0:
        raise ConfigError("--start-s and --wait-subscribers must be >= 0")
    from bench_nodes import replay

    return replay.main(replay.ros_argv(
        args.bag, rate=args.rate, loop=args.loop, topics=args.topics, start_s=args.start_s,
        duration_s=args.duration_s, clock=args.clock, wait_subscribers=args.wait_subscribers,
        wait_timeout_s=args.wait_timeout_s))  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except VbenchError as exc:
        print(f"vbench: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("vbench: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
