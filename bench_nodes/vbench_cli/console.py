"""``vbench console``: the operator's station in a browser (FastAPI, served by uvicorn).

The page (``console_page/index.html``, no CDN: everything it needs is in that one file) polls
``/api/view`` ten times a second; its presses are POSTs with the page's session. On localhost
by default; ``--listen ADDR`` (another address) needs the access token it prints, on every
request. See :mod:`vbench_cli.station_control` for who may act and what runs.
"""

from __future__ import annotations

import argparse
import os
import secrets
import shutil
import sys
import threading
import time
from pathlib import Path
from typing import Any

from vbench_cli import listen
from vbench_core.errors import ConfigError, VbenchError
from vbench_core.grammar import example

PAGE = Path(__file__).with_name("console_page") / "index.html"
REPO = Path(__file__).resolve().parents[2]
DEFAULT_CAMPAIGNS = REPO / "ros_ws" / "campaigns"


def register(sub: Any) -> None:
    """Add the ``console`` command."""
    p = sub.add_parser(
        "console",
        help="the operator's station in a browser: choose, pre-flight, start, stop, e-stop",
        epilog=example("vbench console", "vbench console --port 8080 --out bags/station"),
    )
    p.add_argument("--port", type=int, default=8080, help="TCP port of the page")
    p.add_argument(
        "--listen",
        default="127.0.0.1",
        metavar="ADDR",
        help="address to serve on; any but localhost needs the access token printed at start",
    )
    p.add_argument("--out", type=Path, default=Path("bags/console"), help="folder for the runs")
    p.add_argument(
        "--campaigns", type=Path, default=DEFAULT_CAMPAIGNS, help="folder of campaign YAMLs"
    )
    p.add_argument("--hardware", action="store_true", help="drive the real bench (no sim)")
    p.add_argument(
        "--domain-id",
        type=int,
        metavar="N",
        help="ROS domain of the runs (required with --hardware unless ROS_DOMAIN_ID is set)",
    )
    p.add_argument("--safety", type=Path, help="safety limits YAML (default: shipped)")
    p.set_defaults(func=cmd_console)


def cmd_console(args: argparse.Namespace) -> int:
    """Serve the console until Ctrl-C."""
    if not 1 <= args.port <= 65535:
        raise ConfigError(f"--port must be in 1..65535, got {args.port}")
    if not args.campaigns.is_dir():
        raise ConfigError(f"--campaigns '{args.campaigns}' is not a folder")
    listen.require_free(args.listen, args.port, "--listen")  # one line, before any node
    local = listen.is_loopback(args.listen, args.port, "--listen")
    from vbench_cli.run import configure_network  # the run's own network rules

    ns = argparse.Namespace(
        hardware=args.hardware,
        realtime=True,
        flow_window=None,
        network=False,
        domain_id=args.domain_id,
    )
    net = configure_network(ns)
    if args.out.exists() and not args.out.is_dir():
        raise ConfigError(f"--out '{args.out}' is a file: it names the folder the runs go into")
    args.out.mkdir(parents=True, exist_ok=True)
    token = None if local else secrets.token_urlsafe(16)

    import uvicorn

    from bench_nodes.console_node import ConsoleNode
    from vbench_cli.console_app import make_app
    from vbench_cli.station_control import Station
    from vbench_core.safety import load_limits
    from vbench_physics.vehicle import load_vehicle
    from vbench_ros.middleware import init_rclpy

    limits = load_limits(args.safety)
    init_rclpy()
    import rclpy
    from rclpy.executors import MultiThreadedExecutor

    node = ConsoleNode(limits, load_vehicle().tyre_stiffness_n_per_m)
    executor = MultiThreadedExecutor(num_threads=2)
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    vbench = shutil.which("vbench", path=os.path.dirname(sys.executable)) or "vbench"
    station = Station(
        node,
        out=args.out.resolve(),
        campaigns=args.campaigns.resolve(),
        hardware=args.hardware,
        domain_id=int(os.environ.get("ROS_DOMAIN_ID", "0")),
        limits=limits,
        vbench=vbench,
    )
    app = make_app(station, PAGE, token)
    host = "localhost" if local else args.listen
    url = f"http://{host}:{args.port}/" + (f"?token={token}" if token else "")
    mode = "HARDWARE" if args.hardware else "SIMULATED (rehearsal)"
    print(f"vbench console: {mode}; {net}; runs into {args.out}", flush=True)
    if token:
        print(f"vbench console: served on {args.listen}: the network can reach it", flush=True)
    config = uvicorn.Config(app, host=args.listen, port=args.port, log_level="warning")
    server = uvicorn.Server(config)

    def announce() -> None:  # the URL once the page is served, not before
        while not server.started and not server.should_exit:
            time.sleep(0.05)
        if server.started:
            print(f"vbench console: {url}", flush=True)

    threading.Thread(target=announce, daemon=True).start()
    try:
        server.run()
    except SystemExit as exc:  # uvicorn exits when the port is taken
        raise VbenchError(f"cannot serve on {args.listen}:{args.port} (in use?)") from exc
    finally:
        station.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
