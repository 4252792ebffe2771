"""A console stand-in in its own process: logs two events on ``/vbench/events`` around a run.

Usage: python tests/events_actor.py --after K --out f.json [--timeout S]
  At start it makes the event log's publisher (reliable, transient_local, depth 100, as the
  contract says) and logs event 1 at once, stamped with the wall clock (no sample seen yet),
  then prints ``ready``: the run is started after that, so event 1 precedes the recorder's
  discovery and reaches the bag only through the publisher's history. Once the road node's
  own status reports sample K or later (its progress, not a count of this process's callbacks,
  which lags on a loaded machine) and a feedback sample has come, it logs event 2 stamped with
  the newest feedback stamp seen. It writes both, ``[{"stamp_ns", "level", "name", "msg"}]``,
  to --out and keeps its publisher alive until SIGTERM or SIGINT (a late recorder still gets
  them).
Plain rclpy, deliberately not vbench code but for the contract's names.
"""

from __future__ import annotations

import argparse
import json
import signal
import time
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Log
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from vbench_core import contract

WHO = "console/test-session"


def _log(pub: Any, stamp_ns: int, level: int, text: str, out: list[dict[str, Any]]) -> None:
    m = Log(level=level, name=WHO, msg=text, file="", function="", line=0)
    m.stamp.sec, m.stamp.nanosec = divmod(stamp_ns, 10**9)
    pub.publish(m)
    out.append({"stamp_ns": stamp_ns, "level": level, "name": WHO, "msg": text})


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--after", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--timeout", type=float, default=120.0)
    a = ap.parse_args()
    stop = [False]
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.__setitem__(0, True))
    rclpy.init()
    node = rclpy.create_node("vbench_test_console")
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    pub = node.create_publisher(Log, contract.EVENTS.name, qos)
    logged: list[dict[str, Any]] = []
    _log(pub, time.time_ns(), Log.INFO, "start pressed: rehearsal", logged)
    road = {"sample": -1}
    newest = [0]

    def on_status(m: DiagnosticArray) -> None:
        for st in m.status:
            if st.name == contract.ROAD_NODE:
                road["sample"] = int({v.key: v.value for v in st.values}["sample"])

    def on_feedback(m: JointState) -> None:
        newest[0] = max(newest[0], m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)

    node.create_subscription(DiagnosticArray, contract.STATUS_ROAD.name, on_status, 50)
    node.create_subscription(JointState, contract.ACTUATOR_FEEDBACK.name, on_feedback, 100)
    ex = EventsExecutor()
    ex.add_node(node)
    print("ready", flush=True)
    t0 = time.monotonic()
    while not stop[0] and (road["sample"] < a.after or not newest[0]):
        ex.spin_once(timeout_sec=0.01)
        if time.monotonic() - t0 > a.timeout:
            break
    if newest[0]:
        _log(pub, newest[0], Log.WARN, "operator note: | a pipe, é", logged)
    with open(a.out, "w") as fh:
        json.dump(logged, fh)
    print("logged", len(logged), flush=True)
    while not stop[0] and time.monotonic() - t0 < a.timeout:
        ex.spin_once(timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
