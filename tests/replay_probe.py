"""A light subscriber process for the replay tests: records when each message arrives.

Usage: python tests/replay_probe.py --topic NAME:pkg/msg/Type:N [--topic ...] --out f.npz
       [--idle-timeout S] [--start-timeout S]
Raw subscriptions (no deserialisation) on the EventsExecutor, one-argument callbacks. For each
topic i it saves ``t{i}_recv_ns`` (time.monotonic_ns at the callback), ``t{i}_stamp_ns`` (the
header stamp, or a Clock's time, read from the CDR bytes; -1 for other types). /clock is
subscribed best effort (as it is published).
It exits when every topic has its N messages, or all were idle for the timeout after a first one.
Plain rclpy, deliberately not vbench code, so it checks the replay node from outside.
"""

from __future__ import annotations

import argparse
import importlib
import time

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# types whose CDR payload starts with a builtin_interfaces/Time (a header stamp or the clock)
STAMPED_TYPES = {"sensor_msgs/msg/JointState", "sensor_msgs/msg/Imu", "rosgraph_msgs/msg/Clock"}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--topic", action="append", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--idle-timeout", type=float, default=5.0)
    ap.add_argument("--start-timeout", type=float, default=60.0)
    a = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("vbench_test_replay_probe")
    recv: list[list[int]] = []
    data: list[list[bytes]] = []
    expect: list[int] = []
    kinds: list[str] = []
    last = [0]
    for spec in a.topic:
        name, msg_type, n = spec.rsplit(":", 2)
        pkg, sub, cls = msg_type.split("/")
        latched, clock = name == "/vbench/estop", name == "/clock"
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=1 if latched else 10_000,
            reliability=ReliabilityPolicy.BEST_EFFORT if clock else ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )
        times: list[int] = []
        blobs: list[bytes] = []
        recv.append(times)
        data.append(blobs)
        expect.append(int(n))
        kinds.append(msg_type)

        def cb(msg: bytes, times: list[int] = times, blobs: list[bytes] = blobs) -> None:
            now = time.monotonic_ns()
            times.append(now)
            blobs.append(msg[4:12])  # the stamp, if the type has a header
            last[0] = now

        msg_cls = getattr(importlib.import_module(f"{pkg}.{sub}"), cls)
        node.create_subscription(msg_cls, name, cb, qos, raw=True)
    ex = EventsExecutor()
    ex.add_node(node)
    t_start = time.monotonic_ns()
    while any(len(r) < n for r, n in zip(recv, expect, strict=True)):
        ex.spin_once(timeout_sec=0.1)
        now = time.monotonic_ns()
        if last[0] == 0 and now - t_start > a.start_timeout * 1e9:
            break
        if last[0] > 0 and now - last[0] > a.idle_timeout * 1e9:
            break
    out: dict[str, np.ndarray] = {}
    for i, (times, blobs) in enumerate(zip(recv, data, strict=True)):
        out[f"t{i}_recv_ns"] = np.array(times, dtype=np.int64)
        if kinds[i] in STAMPED_TYPES:
            stamps = [
                int.from_bytes(b[:4], "little", signed=True) * 1_000_000_000
                + int.from_bytes(b[4:], "little")
                for b in blobs
            ]
        else:
            stamps = [-1] * len(blobs)
        out[f"t{i}_stamp_ns"] = np.array(stamps, dtype=np.int64)
    np.savez(a.out, **out)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
