"""ROS 2 safety supervisor: watches the bench against graded limits and trips the e-stop.

Wiring only; the checks are :mod:`bench_nodes.safety`.

- subscribes to the setpoint, feedback, accelerometer, displacement and e-stop topics, and to
  the status topic (to know when a run is under way);
- a trip latches ``contract.ESTOP`` true (the road node then tapers to neutral) and stays
  latched until the ``/vbench/safety/reset`` Trigger service is called;
- publishes its status (state, trip cause, warnings, live RMS and limit margins) at 10 Hz.
"""

from __future__ import annotations

import math
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from bench_nodes import contract
from bench_nodes.safety import Event, Supervisor, load_limits
from bench_nodes.spinning import run_node

RESET_SERVICE = "/vbench/safety/reset"
RUNNING_STATES = {"ramp_in", "run", "ramp_out", "stopping"}


def _ns(msg: JointState | Imu) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class SupervisorNode(Node):
    """The safety supervisor; see the module docstring."""

    def __init__(self) -> None:
        super().__init__("vbench_supervisor")
        lim, paced = self.declare_parameters("", [("limits_file", ""), ("paced", True)])
        self.sup = Supervisor(load_limits(lim.value or None), paced=bool(paced.value))
        self.running = False
        self.sums = {"accel": [0, 0.0, 0.0], "travel": [0, 0.0, 0.0]}
        self._lock = threading.Lock()
        qos = contract.qos_profile(contract.STREAM_QOS)
        self.estop_pub = self.create_publisher(
            Bool, contract.ESTOP.name, contract.qos_profile(contract.ESTOP.qos)
        )
        self.status_pub = self.create_publisher(
            DiagnosticArray, contract.STATUS.name, contract.qos_profile(contract.STATUS.qos)
        )
        self.create_subscription(
            JointState, contract.ACTUATOR_SETPOINT.name, self._on_setpoint, qos
        )
        self.create_subscription(
            JointState, contract.ACTUATOR_FEEDBACK.name, self._on_feedback, qos
        )
        self.create_subscription(Imu, contract.ACCELEROMETER.name, self._on_accel, qos)
        self.create_subscription(JointState, contract.DISPLACEMENT.name, self._on_disp, qos)
        self.create_subscription(
            Bool, contract.ESTOP.name, self._on_estop, contract.qos_profile(contract.ESTOP.qos)
        )
        self.create_subscription(
            DiagnosticArray, contract.STATUS.name, self._on_status,
            contract.qos_profile(contract.STATUS.qos),
        )  # fmt: skip
        self.create_service(Trigger, RESET_SERVICE, self._on_reset)
        self.create_timer(0.01, self._check_stale)
        self.create_timer(1.0 / contract.STATUS.rate_hz, self.publish_status)

    def _handle(self, events: list[Event]) -> None:
        for ev in events:
            if ev.level == "trip":
                self.estop_pub.publish(Bool(data=True))
                self.get_logger().error(f"TRIP ({ev.check}): {ev.cause} at stamp {ev.stamp_ns}")
                self.publish_status()
            else:
                self.get_logger().warning(f"warning ({ev.check}): {ev.cause}")

    def _on_setpoint(self, msg: JointState) -> None:
        with self._lock:
            wd = msg.velocity[0] if msg.velocity else 0.0
            self._handle(self.sup.setpoint(msg.position[0], wd, _ns(msg), time.monotonic()))

    def _on_feedback(self, msg: JointState) -> None:
        with self._lock:
            v = msg.velocity[0] if msg.velocity else 0.0
            self._handle(self.sup.feedback(msg.position[0], v, _ns(msg), time.monotonic()))

    def _on_accel(self, msg: Imu) -> None:
        a = msg.linear_acceleration.z
        with self._lock:
            s = self.sums["accel"]
            s[0], s[1], s[2] = s[0] + 1, s[1] + a, s[2] + a * a
            sat = msg.linear_acceleration_covariance[0] == -1.0
            self._handle(self.sup.accel(a, sat, _ns(msg), time.monotonic()))

    def _on_disp(self, msg: JointState) -> None:
        wire, rod = msg.position[0], msg.position[1]
        flags = [*msg.effort, 0.0, 0.0]
        with self._lock:
            s = self.sums["travel"]
            d = wire - self.sup.limits.wire_offset_m
            s[0], s[1], s[2] = s[0] + 1, s[1] + d, s[2] + d * d
            self._handle(
                self.sup.displacement(
                    wire, rod, flags[0] > 0.5, flags[1] > 0.5, _ns(msg), time.monotonic()
                )
            )

    def _on_estop(self, msg: Bool) -> None:
        if msg.data:
            with self._lock:
                self._handle(self.sup.estop(time.time_ns()))

    def _on_status(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name == "vbench_road":
                state = {kv.key: kv.value for kv in st.values}.get("state", "")
                with self._lock:
                    self.running = state in RUNNING_STATES
                    if not self.running:
                        self.sup.last_seen.clear()  # sensors stop with the road: not stale
                        self.sup.last_stamp.clear()

    def _check_stale(self) -> None:
        if self.running:
            with self._lock:
                self._handle(self.sup.stale(time.monotonic(), time.time_ns()))

    def _on_reset(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        with self._lock:
            was = self.sup.tripped
            self.sup.reset()
        self.estop_pub.publish(Bool(data=False))
        resp.success = True
        resp.message = f"reset (was: {was.cause})" if was else "reset (no trip latched)"
        return resp

    def publish_status(self) -> None:
        """State, trip cause, warnings, live RMS and margins to the trip limits."""
        tr = self.sup.tripped
        st = DiagnosticStatus(name=self.get_name(), hardware_id="safety")
        st.level = (
            DiagnosticStatus.ERROR
            if tr
            else (DiagnosticStatus.WARN if self.sup.warnings else DiagnosticStatus.OK)
        )
        st.message = f"tripped: {tr.cause}" if tr else ("warning" if self.sup.warnings else "ok")
        vals = {
            "tripped": tr.cause if tr else "",
            "trip_check": tr.check if tr else "",
            "trip_stamp_ns": str(tr.stamp_ns) if tr else "",
            "warnings": "; ".join(e.cause for e in self.sup.warnings.values()),
        }
        for key, (n, s, ss) in self.sums.items():
            vals[f"rms_{key}"] = f"{math.sqrt(max(ss / n - (s / n) ** 2, 0.0)):.6g}" if n else ""
        for key, m in self.sup.margins.items():
            vals[f"margin:{key}"] = f"{m:.3f}"
        st.values = [KeyValue(key=k, value=v) for k, v in vals.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(arr)


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``vbench-supervisor --ros-args -p limits_file:=safety.yaml``."""

    def finish(node: SupervisorNode) -> int:
        node.publish_status()
        return 0

    return run_node(SupervisorNode, "vbench_supervisor", finish=finish, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
