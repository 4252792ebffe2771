"""``vbench replay``: republish a bag with its recorded timing (bench_nodes.replay)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from bench_nodes import replay as node
from vbench_core.errors import ConfigError
from vbench_core.grammar import example


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``vbench replay``: runs the replay node (bench_nodes.replay) in this process, with
    these flags as its ROS parameters."""
    p = sub.add_parser(
        "replay",
        help="republish a bag's messages with their recorded timing",
        epilog=example("vbench replay bags/reference/hp_original --rate 2 --clock"),
    )
    p.add_argument("bag", type=Path, help="bag folder or .mcap")
    p.add_argument("--rate", type=float, default=1.0, help="speed factor")
    p.add_argument("--loop", action="store_true", help="repeat until Ctrl-C")
    p.add_argument(
        "--topics",
        nargs="+",
        metavar="T",
        help="topics to replay (default: all but /vbench/estop and /vbench/events, never "
        "replayed unless named)",
    )
    p.add_argument(
        "--start-s",
        type=float,
        default=0.0,
        help="window start after the first message (s, bag time)",
    )
    p.add_argument("--duration-s", type=float, help="window length (s, bag time; default: all)")
    p.add_argument("--clock", action="store_true", help="publish /clock at 100 Hz (bag time)")
    p.add_argument(
        "--wait-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="wait until every topic has N subscribers",
    )
    p.add_argument(
        "--wait-timeout-s", type=float, default=30.0, help="how long --wait-subscribers waits"
    )
    p.add_argument(
        "--to-actuator",
        action="store_true",
        help="republish setpoints on the live actuator topic (refused while a "
        "bench publishes feedback; default: the replay namespace)",
    )
    p.add_argument(
        "--network", action="store_true", help="discover over the network (default: localhost only)"
    )
    p.set_defaults(func=cmd_replay)


def cmd_replay(args: argparse.Namespace) -> int:
    """Check the flags, then run the replay node until the bag ends (or Ctrl-C)."""
    if not args.rate > 0.0:
        raise ConfigError(f"--rate must be > 0, got {args.rate:g}")
    if args.duration_s is not None and not args.duration_s > 0.0:
        raise ConfigError(f"--duration-s must be > 0, got {args.duration_s:g}")
    if not args.start_s >= 0.0 or args.wait_subscribers < 0:
        raise ConfigError("--start-s and --wait-subscribers must be >= 0")
    # localhost-only discovery unless asked: a replay on a laptop never reaches the lab (the
    # node's init_rclpy loads the runs' fast discovery profile, so --to-actuator sees a bench)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET" if args.network else "LOCALHOST"
    if args.network:
        print("vbench replay: --network: discovering over the network", file=sys.stderr)

    return node.main(
        node.ros_argv(
            args.bag,
            rate=args.rate,
            loop=args.loop,
            topics=args.topics,
            start_s=args.start_s,
            duration_s=args.duration_s,
            clock=args.clock,
            wait_subscribers=args.wait_subscribers,
            wait_timeout_s=args.wait_timeout_s,
            to_actuator=args.to_actuator,
        )
    )
