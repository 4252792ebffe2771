"""A subscriber in its own process for ROS tests: records a JointState topic to an .npz.

Usage: python tests/ros_probe.py --topic /vbench/actuator/setpoint --expect N --out f.npz
       [--estop-after K] [--stop-after K] [--idle-timeout S]
Records header stamps (ns), position[0] and velocity[0]; exits when N messages arrived or the
topic was idle for the timeout after the first message. It is deliberately not vbench code:
it uses plain rclpy so that it checks the node from outside.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--topic", required=True)
    ap.add_argument("--expect", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--estop-after", type=int, default=0)
    ap.add_argument("--stop-after", type=int, default=0)
    ap.add_argument("--idle-timeout", type=float, default=5.0)
    ap.add_argument("--start-timeout", type=float, default=60.0)
    a = ap.parse_args()

    rclpy.init()
    node = rclpy.create_node("vbench_test_probe")
    stamps = np.zeros(a.expect + 100_000, dtype=np.int64)
    pos = np.zeros_like(stamps, dtype=float)
    vel = np.zeros_like(pos)
    state = {"n": 0, "last": 0.0}
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=10_000,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
    latched = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    estop = node.create_publisher(Bool, "/vbench/estop", latched)
    stop = node.create_client(Trigger, "/vbench/road/stop")

    def cb(msg: JointState) -> None:
        i = state["n"]
        if i < stamps.size:
            stamps[i] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            pos[i] = msg.position[0]
            vel[i] = msg.velocity[0]
        state["n"] = i + 1
        state["last"] = time.monotonic()
        if a.estop_after and state["n"] == a.estop_after:
            estop.publish(Bool(data=True))
        if a.stop_after and state["n"] == a.stop_after:
            stop.call_async(Trigger.Request())

    node.create_subscription(JointState, a.topic, cb, qos)
    ex = EventsExecutor()
    ex.add_node(node)
    t_start = time.monotonic()
    while state["n"] < a.expect:
        ex.spin_once(timeout_sec=0.1)
        now = time.monotonic()
        if state["n"] == 0 and now - t_start > a.start_timeout:
            break
        if state["n"] > 0 and now - state["last"] > a.idle_timeout:
            break
    n = min(state["n"], stamps.size)
    np.savez(a.out, stamps=stamps[:n], pos=pos[:n], vel=vel[:n], received=state["n"])
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
