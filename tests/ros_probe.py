"""A subscriber in its own process for ROS tests: records contract topics to an .npz.

Usage: python tests/ros_probe.py --topic /vbench/actuator/setpoint:joint [--topic NAME:imu ...]
       --expect N --out f.npz [--estop-after K] [--stop-after K] [--idle-timeout S]
       [--kill-pid PID --kill-at N] [--signal-pid PID --signal-after K --signal NAME]
For each topic i it saves ``t{i}_stamps`` (ns) and, for JointState, ``t{i}_pos``, ``t{i}_vel``,
``t{i}_eff`` (two columns, NaN where absent); for Imu, ``t{i}_acc`` (x, y, z) and ``t{i}_cov0``.
It exits when every topic has N messages, or all were idle for the timeout after a first one.
It is deliberately not vbench code: plain rclpy, so it checks the nodes from outside. The
e-stop and stop actions are triggered by the count on the first topic. ``--kill-pid`` SIGKILLs
that process once the recorder's status says it has received ``--kill-at`` setpoints; the count
it said is saved as ``recorded_at_kill``. ``--signal-pid`` sends signal ``--signal`` (e.g.
STOP) to that process at the first topic's count ``--signal-after``.
"""

from __future__ import annotations

import argparse
import os
import signal
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from vbench_core import contract


class Track:
    def __init__(self, kind: str, cap: int) -> None:
        self.kind = kind
        self.n = 0
        self.stamps = np.zeros(cap, dtype=np.int64)
        self.a = np.full((cap, 3), np.nan)
        self.b = np.full((cap, 2), np.nan)
        self.c = np.full((cap, 2), np.nan)

    def add(self, msg: JointState | Imu) -> None:
        i = self.n
        self.n += 1
        if i >= self.stamps.size:
            return
        self.stamps[i] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self.kind == "imu":
            la = msg.linear_acceleration
            self.a[i] = (la.x, la.y, la.z)
            self.b[i, 0] = msg.linear_acceleration_covariance[0]
        else:
            self.a[i, : len(msg.position[:2])] = msg.position[:2]
            self.b[i, : len(msg.velocity[:2])] = msg.velocity[:2]
            self.c[i, : len(msg.effort[:2])] = msg.effort[:2]


def _args() -> argparse.Namespace:
    ap = argparse.ArgumentParser()
    ap.add_argument("--topic", action="append", required=True)
    ap.add_argument("--expect", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--estop-after", type=int, default=0)
    ap.add_argument("--stop-after", type=int, default=0)
    ap.add_argument("--idle-timeout", type=float, default=5.0)
    ap.add_argument("--start-timeout", type=float, default=60.0)
    ap.add_argument("--kill-pid", type=int, default=0)
    ap.add_argument("--kill-at", type=int, default=0)
    ap.add_argument("--signal-pid", type=int, default=0)
    ap.add_argument("--signal-after", type=int, default=0)
    ap.add_argument("--signal", default="STOP")
    return ap.parse_args()


def _subscribe_tracks(node: Node, a: argparse.Namespace, last: dict[str, float]) -> list[Track]:
    """One track per ``--topic``; the first one's count triggers the e-stop, the stop request
    and the signal."""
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
    tracks: list[Track] = []
    for i, spec in enumerate(a.topic):
        name, kind = spec.rsplit(":", 1)
        tr = Track(kind, a.expect + 100_000)
        tracks.append(tr)

        def cb(msg: JointState | Imu, tr: Track = tr, first: bool = i == 0) -> None:
            tr.add(msg)
            last["t"] = time.monotonic()
            if first and a.estop_after and tr.n == a.estop_after:
                estop.publish(Bool(data=True))
            if first and a.stop_after and tr.n == a.stop_after:
                stop.call_async(Trigger.Request())
            if first and a.signal_pid and tr.n == a.signal_after:
                os.kill(a.signal_pid, getattr(signal, f"SIG{a.signal}"))

        node.create_subscription(Imu if kind == "imu" else JointState, name, cb, qos)
    return tracks


def _kill_on_count(node: Node, a: argparse.Namespace) -> dict[str, int]:
    """With ``--kill-pid``: SIGKILL it once the recorder has received ``--kill-at`` setpoints;
    returns ``{"at": the count it was killed at, or -1}``."""
    killed = {"at": -1}

    def on_status(msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name != contract.RECORDER_NODE or killed["at"] >= 0:
                continue
            got = {kv.key: kv.value for kv in st.values}.get("received:/vbench/actuator/setpoint")
            if got is not None and int(got) >= a.kill_at:
                os.kill(a.kill_pid, signal.SIGKILL)
                killed["at"] = int(got)

    if a.kill_pid:
        status_qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=100,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )
        node.create_subscription(
            DiagnosticArray, contract.STATUS_RECORDER.name, on_status, status_qos
        )
    return killed


def _save(path: str, tracks: list[Track], killed: dict[str, int]) -> None:
    out: dict[str, np.ndarray] = {}
    for i, t in enumerate(tracks):
        n = min(t.n, t.stamps.size)
        out[f"t{i}_stamps"], out[f"t{i}_received"] = t.stamps[:n], np.array(t.n)
        if t.kind == "imu":
            out[f"t{i}_acc"], out[f"t{i}_cov0"] = t.a[:n], t.b[:n, 0]
        else:
            out[f"t{i}_pos"], out[f"t{i}_vel"], out[f"t{i}_eff"] = t.a[:n, :2], t.b[:n], t.c[:n]
    out["recorded_at_kill"] = np.array(killed["at"])
    np.savez(path, **out)


def main() -> None:
    a = _args()
    rclpy.init()
    node = rclpy.create_node("vbench_test_probe")
    last = {"t": 0.0}
    tracks = _subscribe_tracks(node, a, last)
    killed = _kill_on_count(node, a)
    ex = EventsExecutor()
    ex.add_node(node)
    t_start = time.monotonic()
    while min(t.n for t in tracks) < a.expect:
        ex.spin_once(timeout_sec=0.1)
        now = time.monotonic()
        if last["t"] == 0.0 and now - t_start > a.start_timeout:
            break
        if last["t"] > 0.0 and now - last["t"] > a.idle_timeout:
            break
    _save(a.out, tracks, killed)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
