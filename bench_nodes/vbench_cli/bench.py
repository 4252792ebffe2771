"""``vbench bench check``: does a bench driver honour the topic contract?"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench_nodes import bench_check
from bench_nodes.runner import execute
from vbench_bag.reader import load
from vbench_cli.run import configure_network, prepare, run_parser
from vbench_core import contract
from vbench_core.conformance import Check, check_motion, report
from vbench_core.errors import ConfigError
from vbench_core.exitcodes import EXIT_CHECK_FAILED
from vbench_core.grammar import example
from vbench_core.motion import raised_cosine_motion
from vbench_core.playback import ramp_samples
from vbench_core.road import make_spec


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``vbench bench check``."""
    b = sub.add_parser("bench", help="bench driver tools")
    bsub = b.add_subparsers(dest="bench_command", required=True, parser_class=type(b))
    c = bsub.add_parser(
        "check",
        help="check a bench driver against the contract: passive (nothing moves) unless --move",
        epilog=example(
            "vbench bench check --domain-id 42",
            "vbench bench check --domain-id 42 --move --amplitude-mm 1 --out bags/check",
        ),
    )
    c.add_argument(
        "--domain-id",
        type=int,
        metavar="N",
        help="ROS domain of the bench (default: ROS_DOMAIN_ID)",
    )
    c.add_argument("--duration-s", type=float, default=3.0, help="listening time (s)")
    c.add_argument(
        "--discovery-s",
        type=float,
        default=5.0,
        help="time to wait for the driver's publishers (s)",
    )
    c.add_argument(
        "--lead-s",
        type=float,
        default=contract.SETPOINT_LEAD_S,
        help="the setpoint lead the clock check is held to (s)",
    )
    c.add_argument("--json", action="store_true", help="machine-readable report on stdout")
    m = c.add_argument_group("move (the actuator moves)")
    m.add_argument(
        "--move",
        action="store_true",
        help="after the passive checks pass, play a small slow raised-cosine motion "
        "through the whole safety chain (a recorded hardware run) and measure "
        "setpoint-to-feedback latency and tracking error",
    )
    m.add_argument("--amplitude-mm", type=float, default=1.0, help="motion amplitude (mm)")
    m.add_argument("--period-s", type=float, default=2.0, help="motion period (s)")
    m.add_argument("--move-s", type=float, default=6.0, help="motion length, whole periods (s)")
    m.add_argument(
        "--suspension",
        default="hp_original",
        help="suspension on the bench, for the run's metadata",
    )
    m.add_argument("--out", type=Path, help="folder for the motion's bag (default: a temp folder)")
    c.set_defaults(func=cmd_check)


def cmd_check(args: argparse.Namespace) -> int:
    """Exit 0 when every check passes, 1 when one fails, 2 for bad arguments."""
    if not 0.5 <= args.duration_s <= 600.0:
        raise ConfigError(f"--duration-s must be in [0.5, 600] s, got {args.duration_s:g}")
    if not 0.1 <= args.discovery_s <= 120.0:
        raise ConfigError(f"--discovery-s must be in [0.1, 120] s, got {args.discovery_s:g}")
    if not 0.05 <= args.lead_s <= 5.0:  # the range `vbench run --lead-s` accepts (--move runs one)
        raise ConfigError(f"--lead-s must be in [0.05, 5] s, got {args.lead_s:g}")
    if args.domain_id is not None:
        if not 0 <= args.domain_id <= 232:
            raise ConfigError(f"--domain-id must be in 0..232, got {args.domain_id}")
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    if args.move:
        raised_cosine_motion(args.amplitude_mm * 1e-3, args.period_s, args.move_s, 1000)
    checks = bench_check.check(args.duration_s, args.discovery_s, args.lead_s)
    if args.move and all(c.ok for c in checks):  # never move a driver that fails the contract
        checks += _move(args)
    rep = report(checks)
    rep["ros_domain_id"] = os.environ.get("ROS_DOMAIN_ID") or "0"
    if args.json:
        json.dump(rep, sys.stdout, indent=2)
        print()
    else:
        for c in checks:
            print(c.line())
        if rep["no_driver"]:
            print(
                f"bench check: FAILED: no driver on domain {rep['ros_domain_id']}: none of the "
                f"driver's streams has a publisher after {args.discovery_s:g} s (is it running, "
                "on this domain and discovery range?)"
            )
        else:
            print("bench check: " + ("every check passed" if rep["ok"] else "FAILED"))
    return 0 if rep["ok"] else EXIT_CHECK_FAILED


def _move(args: argparse.Namespace) -> list[Any]:
    """Play the test motion as a hardware run (recorder, supervisor, road node with play
    stamps) and check the recorded setpoints against the feedback."""
    amp = args.amplitude_mm * 1e-3
    out = args.out or Path(tempfile.mkdtemp(prefix="vbench-bench-check-"))
    out.mkdir(parents=True, exist_ok=True)
    bag = out / f"bench_check_move_{time.strftime('%Y%m%d-%H%M%S')}"
    run_args = run_parser().parse_args(
        [
            "--hardware",
            "--realtime",
            "--suspension",
            args.suspension,
            "--road",
            "A",
            "--speed-kmh",
            "10",
            "--duration-s",
            str(args.move_s),
            "--out",
            str(out),
            "--lead-s",
            str(args.lead_s),
        ]
    )
    configure_network(run_args)
    spec = make_spec(road_class="A", speed_kmh=10, duration_s=args.move_s)
    rs = prepare(run_args, args.suspension, bag, spec)
    prof = raised_cosine_motion(amp, args.period_s, args.move_s, 1000)
    rs.road_params.update(motion_amplitude_m=amp, motion_period_s=args.period_s)
    rs.total_samples = 2 * ramp_samples(2.0, 1000) + prof.n_samples
    rs.run_info.update(
        road=f"raised-cosine motion {args.amplitude_mm:g} mm, {args.period_s:g} s",
        road_class="",
        run_samples=str(prof.n_samples),
        purpose="vbench bench check --move",
    )
    s = execute(rs)
    name = "/vbench/actuator/feedback"
    done = Check(
        name,
        "motion",
        s["outcome"] == "completed",
        s["outcome"],
        "",
        f"{s.get('outcome_reason') or 'the motion ran to its end'}; bag {bag}",
    )
    if s["outcome"] != "completed":
        return [done]
    b = load(bag)
    sp, fb = "/vbench/actuator/setpoint", name
    return [
        done,
        *check_motion(
            b.stamps[sp],
            b.fields[sp]["position"][:, 0],
            b.stamps[fb],
            b.fields[fb]["position"][:, 0],
            amp,
            args.lead_s,
        ),
    ]
