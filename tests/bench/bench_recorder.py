"""Benchmark: the recorder's subscription designs across processes, on this machine.

A publisher process sends 324-byte ``sensor_msgs/Imu`` messages (pre-serialized bytes, RELIABLE,
depth 10 000, the stream QoS) at ``--rate`` msg/s for ``--seconds``; this process receives
them with raw subscriptions in one of three designs and counts them:

- ``events``: ``EventsExecutor``, one-argument callbacks (the recorder before issue 13: no
  message info, so no source or receive timestamps);
- ``single``: the single-threaded executor, two-argument callbacks (message info);
- ``single+drain``: the same, each callback then takes the rest of its queue with
  ``take_message``;
- ``waitset``: no executor for the subscriptions: one rcl wait set, and on each wake-up every
  ready subscription's queue is taken with ``take_message`` (message info included).

Printed per design and rate: messages received of sent, the receiver's CPU time per message,
and both as ratios to ``events`` measured in the same run. Timings depend on the machine's
load: run it on a quiet machine, and compare only ratios from one run.

Usage: python tests/bench/bench_recorder.py [--rate 2000 5000 10000] [--seconds 5]
"""

from __future__ import annotations

import argparse
import os
import random
import subprocess
import sys
import time
from typing import Any

DESIGNS = ("events", "single", "single+drain", "waitset")
TOPIC = "/vbench_bench/imu"


def _qos():
    from vbench_core import contract
    from vbench_ros import rostypes

    return rostypes.qos_profile(contract.STREAM_QOS)


def publish(rate: int, seconds: float) -> None:
    """The publisher process: wait for a subscriber, then send ``rate`` msg/s, paced in 1 ms
    steps by the wall clock with catch-up; prints the count sent."""
    import rclpy
    from sensor_msgs.msg import Imu

    from vbench_bag.cdr import IMU_DOUBLES, ImuCodec

    rclpy.init()
    node = rclpy.create_node("bench_recorder_pub")
    pub = node.create_publisher(Imu, TOPIC, _qos())
    codec = ImuCodec("sprung_mass")
    t_end = time.monotonic() + 30
    while pub.get_subscription_count() == 0 and time.monotonic() < t_end:
        time.sleep(0.05)
    time.sleep(0.5)
    n_total = int(rate * seconds)
    t0 = time.monotonic()
    sent = 0
    while sent < n_total:
        due = min(n_total, int((time.monotonic() - t0) * rate) + 1)
        while sent < due:
            sec, ns = divmod(sent * 1_000_000, 1_000_000_000)
            pub.publish(codec.encode(sec, ns, [0.0] * IMU_DOUBLES))
            sent += 1
        time.sleep(0.001)
    print(sent, flush=True)
    time.sleep(2.0)  # let the last messages arrive before the endpoint goes away
    node.destroy_node()
    rclpy.shutdown()


def _take_all(sub: Any, ws: Any) -> int:
    """Wait up to 10 ms on one subscription's wait set and take everything queued."""
    n = 0
    with sub.handle:
        ws.clear_entities()
        ws.add_subscription(sub.handle)
        ws.wait(10_000_000)
        if ws.is_ready("subscription", 0):
            while sub.handle.take_message(sub.msg_type, True) is not None:
                n += 1
    return n


def receive(design: str, rate: int, seconds: float) -> tuple[int, int, float]:
    """Receive with ``design`` while a publisher process sends; (received, sent, CPU s)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import Imu

    env = dict(os.environ)
    rclpy.init()
    node = rclpy.create_node("bench_recorder_sub")
    got = [0]
    sub = None
    if design == "waitset":
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        sub = node.create_subscription(Imu, TOPIC, lambda *_: None, _qos(), raw=True)
        ws = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)
        ex = None
    elif design == "events":

        def cb1(data: bytes) -> None:
            got[0] += 1

        sub = node.create_subscription(Imu, TOPIC, cb1, _qos(), raw=True)
        ex = EventsExecutor()
    else:
        drain = design.endswith("drain")

        def cb2(data: bytes, info: dict) -> None:
            got[0] += 1
            if drain:
                with sub.handle:
                    for _ in range(1000):
                        if sub.handle.take_message(sub.msg_type, True) is None:
                            break
                        got[0] += 1

        sub = node.create_subscription(Imu, TOPIC, cb2, _qos(), raw=True)
        ex = SingleThreadedExecutor()
    if ex is not None:
        ex.add_node(node)
    p = subprocess.Popen(
        [sys.executable, __file__, "--publish", str(rate), "--seconds", str(seconds)],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    cpu0 = time.process_time()
    while p.poll() is None:
        if ex is not None:
            ex.spin_once(timeout_sec=0.01)
            continue
        got[0] += _take_all(sub, ws)
    cpu = time.process_time() - cpu0
    sent = int((p.stdout.read() if p.stdout else "0").strip() or 0)
    node.destroy_node()
    rclpy.shutdown()
    return got[0], sent, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=int, nargs="+", default=[2000, 5000, 10000])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--publish", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--design", help=argparse.SUPPRESS)
    a = ap.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if a.publish:
        publish(a.publish, a.seconds)
        return
    if a.design:
        got, sent, cpu = receive(a.design, a.rate[0], a.seconds)
        print(got, sent, cpu, flush=True)
        return
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(100, 200)))
    print(
        f"{'rate':>6} {'design':<13} {'received':>17} {'CPU us/msg':>10} "
        f"{'recv vs events':>14} {'CPU vs events':>13}"
    )
    for rate in a.rate:
        base: tuple[float, float] | None = None
        for design in DESIGNS:  # each design in a fresh process: a clean rclpy context
            out = subprocess.run(
                [
                    sys.executable,
                    __file__,
                    "--design",
                    design,
                    "--rate",
                    str(rate),
                    "--seconds",
                    str(a.seconds),
                ],
                capture_output=True,
                text=True,
            )
            try:
                got, sent, cpu = out.stdout.split()[-3:]
                got_i, sent_i, cpu_f = int(got), int(sent), float(cpu)
            except ValueError:
                print(f"{rate:>6} {design:<13} failed: {out.stderr.strip()[-200:]}")
                continue
            frac = got_i / max(sent_i, 1)
            per = cpu_f / max(got_i, 1) * 1e6
            if base is None:
                base = (frac, per)
            print(
                f"{rate:>6} {design:<13} {got_i:>8} of {sent_i:>6} {per:>10.1f} "
                f"{frac / base[0]:>14.3f} {per / base[1]:>13.3f}"
            )


if __name__ == "__main__":
    main()
