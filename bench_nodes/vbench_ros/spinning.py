"""The shared main loop of the vbench nodes: spin until SIGINT or SIGTERM, then finish."""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable
from typing import Any

from vbench_core.errors import VbenchError
from vbench_core.exitcodes import EXIT_BAD_INPUT
from vbench_ros.middleware import init_rclpy


def run_node(
    make: Callable[[], Any],
    prog: str,
    *,
    start: Callable[[Any, threading.Event], threading.Thread | None] | None = None,
    finish: Callable[[Any], int] | None = None,
    argv: list[str] | None = None,
) -> int:
    """Build the node with ``make`` (a VbenchError: one line, exit 2), spin it with the events
    executor until a signal, join the ``start`` worker, and return ``finish(node)``."""
    import rclpy
    from rclpy.experimental import EventsExecutor

    init_rclpy(argv)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    node = None
    try:
        try:
            node = make()
        except VbenchError as exc:
            print(f"{prog}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        executor = EventsExecutor()
        executor.add_node(node)
        worker = start(node, stop) if start is not None else None
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)
        if worker is not None:
            worker.join(timeout=2.0)
        return finish(node) if finish is not None else 0
    finally:
        stop.set()
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
