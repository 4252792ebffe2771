"""Measurement: how much of a publisher's silence a subscriber that is behind on its queue sees.

The supervisor measures a sensor's silence on its own clock, when its callback takes each
message. A publisher at 1 kHz pauses for ``--gap-s``; the subscriber's callback costs
``--slow-ms`` (above 1 ms, so a backlog builds before the pause). Printed: the largest gap
between the middleware's reception times (``received_timestamp``, the baseline: the true
silence) and between the times the callback took the messages, and their ratio. Also whether
rclpy's EventsExecutor (which the nodes use) can pass that MessageInfo to a callback at all.

Usage: python tests/bench/bench_reception.py [--gap-s 1.0] [--slow-ms 1.5]
Domain: ROS_DOMAIN_ID, else 1 + a random pick from VBENCH_TEST_DOMAINS (lo-hi).
Wall-clock figures, printed, never asserted.
"""

from __future__ import annotations

import argparse
import itertools
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile

N = 3000  # messages: 1000, the pause, 2000


def _qos() -> QoSProfile:
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=10_000, reliability=ReliabilityPolicy.RELIABLE
    )


def publish(gap_s: float) -> None:
    import rclpy
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("vbench_reception_pub")
    pub = node.create_publisher(JointState, "/vbench_bench/reception", _qos())
    while pub.get_subscription_count() == 0:
        time.sleep(0.05)
    time.sleep(0.5)
    for k in range(N):
        if k == 1000:
            time.sleep(gap_s)
        pub.publish(JointState(position=[float(k)]))
        time.sleep(0.001)
    time.sleep(2.0)
    rclpy.shutdown()


def subscribe(executor: str, slow_ms: float) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("vbench_reception_sub")
    rows: list[tuple[int, int]] = []

    def on_message(_data: bytes, info: dict) -> None:
        rows.append((int(info["received_timestamp"]), time.time_ns()))
        time.sleep(slow_ms * 1e-3)

    node.create_subscription(JointState, "/vbench_bench/reception", on_message, _qos(), raw=True)
    ex = EventsExecutor() if executor == "events" else SingleThreadedExecutor()
    ex.add_node(node)
    out: dict[str, object] = {"executor": executor}
    t0 = time.monotonic()
    try:
        while len(rows) < N and time.monotonic() - t0 < 60:
            ex.spin_once(timeout_sec=0.05)
    except Exception as exc:  # the figure is whether it raises, and what
        out["error"] = f"{type(exc).__name__}: {exc}"
    if len(rows) > 1:
        rx = [b - a for (a, _), (b, _) in itertools.pairwise(rows)]
        tk = [b - a for (_, a), (_, b) in itertools.pairwise(rows)]
        out.update(
            n=len(rows),
            received_gap_s=max(rx) * 1e-9,
            taken_gap_s=max(tk) * 1e-9,
            behind_at_end_s=(rows[-1][1] - rows[-1][0]) * 1e-9,
        )
    print(json.dumps(out), flush=True)
    rclpy.shutdown()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--gap-s", type=float, default=1.0)
    ap.add_argument("--slow-ms", type=float, default=1.5)
    ap.add_argument("--role", choices=["pub", "events", "single"], help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.role == "pub":
        return publish(a.gap_s)
    if a.role:
        return subscribe(a.role, a.slow_ms)
    from tests.bench.bench_hardware import bench_env  # (not in the roles' processes)

    env = bench_env()
    me = [sys.executable, __file__, "--gap-s", str(a.gap_s), "--slow-ms", str(a.slow_ms)]
    for executor in ("events", "single"):
        sub = subprocess.Popen(
            [*me, "--role", executor],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        pub = subprocess.Popen([*me, "--role", "pub"], env=env, stderr=subprocess.DEVNULL)
        out, _ = sub.communicate(timeout=120)
        pub.kill()
        pub.wait()
        r = json.loads(out.strip().splitlines()[-1])
        if "error" in r:
            print(f"{executor} executor, callback with MessageInfo: {r['error']}")
            continue
        print(
            f"{executor} executor: publisher silent {a.gap_s:.3f} s; largest gap between "
            f"reception times {r['received_gap_s']:.3f} s (baseline), between the callback's "
            f"takes {r['taken_gap_s']:.3f} s: ratio {r['taken_gap_s'] / r['received_gap_s']:.2f}"
            f"; the callback ended {r['behind_at_end_s']:.3f} s behind"
        )


if __name__ == "__main__":
    main()
