"""Drives a lone supervisor node for tests: an unreadable setpoint, then /vbench/safety/reset.

Usage: python tests/safety_reset_probe.py   (prints one JSON line)
Publishes a JointState with no position on the setpoint topic (the supervisor cannot read it:
a trip), waits for the latched e-stop and the supervisor's tripped status, calls the reset
service twice, and reports what it saw: the trip cause and check, the e-stop values in order,
and the two service answers. Plain rclpy, not vbench code.
"""

from __future__ import annotations

import json
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from vbench_core import contract


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("vbench_test_reset_probe")
    reliable = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
    latched = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    seen: dict[str, object] = {"estop": [], "tripped": "", "trip_check": ""}

    def on_estop(msg: Bool) -> None:
        seen["estop"].append(bool(msg.data))  # type: ignore[union-attr]

    def on_status(msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == contract.SUPERVISOR_NODE:
                kv = {x.key: x.value for x in st.values}
                if kv.get("tripped"):
                    seen["tripped"], seen["trip_check"] = kv["tripped"], kv.get("trip_check", "")

    pub = node.create_publisher(JointState, "/vbench/actuator/setpoint", reliable)
    node.create_subscription(Bool, "/vbench/estop", on_estop, latched)
    node.create_subscription(DiagnosticArray, contract.STATUS_SUPERVISOR.name, on_status, reliable)
    reset = node.create_client(Trigger, "/vbench/safety/reset")
    ex = EventsExecutor()
    ex.add_node(node)

    def spin_until(cond, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not cond() and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        return bool(cond())

    spin_until(lambda: pub.get_subscription_count() > 0 and reset.service_is_ready(), 60)
    time.sleep(0.3)
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000, 5_000_000
    msg.name = ["actuator"]  # no position: the supervisor cannot check it
    pub.publish(msg)
    spin_until(lambda: bool(seen["tripped"]) and True in seen["estop"], 30)  # type: ignore[operator]
    answers = []
    for _ in range(2):
        fut = reset.call_async(Trigger.Request())
        spin_until(fut.done, 30)
        res = fut.result()
        answers.append({"success": res.success, "message": res.message} if res else None)
    spin_until(lambda: seen["estop"][-1:] == [False], 10)  # type: ignore[index]
    print(json.dumps({**seen, "answers": answers}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
