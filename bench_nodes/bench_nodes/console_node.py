"""The operator console's ROS side: a node that watches a run and carries the operator's
presses, and never commands the actuator (only the run's road node does).

It subscribes to the four sample streams (best effort: a viewer, it may drop samples; it decodes
one in ``DECIMATE``) and to every node's status, publishes the latched e-stop
(:data:`contract.ESTOP`), calls the road node's stop service, and publishes the event log on
:data:`contract.EVENTS` through a publisher made anew for each run, so that the run's recorder
(transient local) receives that run's events, those before its discovery included.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Log
from rclpy.node import Node
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from vbench_bag.cdr import IMU_LINEAR_ACCEL, CdrError, decode_imu, decode_joint_state
from vbench_core import contract
from vbench_core.contract import QosSpec
from vbench_core.events import Event
from vbench_core.safety import Limits
from vbench_core.station import Trace, present_values
from vbench_ros import rostypes

DECIMATE = 20
"""One sample in this many is decoded and kept (1 kHz streams: 50 points a second)."""
VIEW_QOS = QosSpec("best_effort", "volatile", 100)
"""The console's sample subscriptions: a viewer never holds a publisher back."""
CHANNELS = ("setpoint", "feedback", "accel", "suspension", "tyre", "tyre_load")
"""The live channels, in the page's order."""


class ConsoleNode(Node):
    """Watches the run's topics; publishes only the e-stop and the event log."""

    def __init__(self, limits: Limits, tyre_stiffness_n_per_m: float) -> None:
        super().__init__("vbench_console")
        self.limits = limits
        self.k_t = tyre_stiffness_n_per_m
        self.lock = threading.Lock()
        self.traces = {c: Trace(every=1) for c in CHANNELS}
        self.counters = {t.name: Trace(every=DECIMATE) for t in contract.STREAMS}
        self.status: dict[str, dict[str, str]] = {}
        self.newest_stamp_ns: int | None = None
        self.first_stamp_ns: int | None = None
        self._feedback: tuple[float, float] | None = None
        self._accel: float | None = None
        self._wire_rod: tuple[float, float] | None = None
        qos = rostypes.qos_profile(VIEW_QOS)
        for topic, cb in (
            (contract.ACTUATOR_SETPOINT, self._on_setpoint),
            (contract.ACTUATOR_FEEDBACK, self._on_feedback),
            (contract.ACCELEROMETER, self._on_accel),
            (contract.DISPLACEMENT, self._on_displacement),
        ):
            self.create_subscription(rostypes.msg_class(topic), topic.name, cb, qos, raw=True)
        for topic in contract.status_topics():
            self.create_subscription(
                DiagnosticArray, topic.name, self._on_status, rostypes.qos_profile(topic.qos)
            )
        self.estop_pub = self.create_publisher(
            Bool, contract.ESTOP.name, rostypes.qos_profile(contract.ESTOP.qos)
        )
        self.stop_client = self.create_client(Trigger, contract.ROAD_STOP_SERVICE)
        self.events_pub: Any = None

    # -- samples ---------------------------------------------------------------------------
    def _keep(self, topic: str) -> bool:
        return self.counters[topic].offer()

    def _on_setpoint(self, data: bytes) -> None:
        if self._keep(contract.ACTUATOR_SETPOINT.name):
            js = self._joint(data)
            if js is not None and js.position:
                with self.lock:
                    self.traces["setpoint"].add(js.stamp_ns, js.position[0])

    def _on_feedback(self, data: bytes) -> None:
        if self._keep(contract.ACTUATOR_FEEDBACK.name):
            js = self._joint(data)
            if js is not None and js.position and js.velocity:
                with self.lock:
                    self._stamp(js.stamp_ns)
                    self.traces["feedback"].add(js.stamp_ns, js.position[0])
                    self._feedback = (js.position[0], js.velocity[0])

    def _on_accel(self, data: bytes) -> None:
        if self._keep(contract.ACCELEROMETER.name):
            try:
                stamp, _, d = decode_imu(data)
            except CdrError:
                return
            with self.lock:
                self.traces["accel"].add(stamp, d[IMU_LINEAR_ACCEL + 2])
                self._accel = d[IMU_LINEAR_ACCEL + 2]

    def _on_displacement(self, data: bytes) -> None:
        if self._keep(contract.DISPLACEMENT.name):
            js = self._joint(data)
            if js is None or len(js.position) < 2:
                return
            wire, rod = js.position[0], js.position[1]
            compression = self.limits.rod_offset_m - rod  # dynamic tyre deflection (m)
            with self.lock:
                self.traces["suspension"].add(js.stamp_ns, wire - self.limits.wire_offset_m)
                self.traces["tyre"].add(js.stamp_ns, compression)
                self.traces["tyre_load"].add(js.stamp_ns, self.k_t * compression)
                self._wire_rod = (wire, rod)

    @staticmethod
    def _joint(data: bytes) -> Any:
        try:
            return decode_joint_state(data)
        except CdrError:
            return None

    def _stamp(self, ns: int) -> None:
        self.newest_stamp_ns = ns
        if self.first_stamp_ns is None:
            self.first_stamp_ns = ns

    def _on_status(self, msg: DiagnosticArray) -> None:
        with self.lock:
            for st in msg.status:
                self.status[st.name] = {kv.key: kv.value for kv in st.values}

    # -- what the page reads ---------------------------------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """Traces (s from the run's first sample), present values and status, at once."""
        with self.lock:
            t0 = self.first_stamp_ns or 0
            traces = {c: self.traces[c].as_lists(t0) for c in CHANNELS}
            return {
                "traces": traces,
                "present": present_values(self._feedback, self._accel, self._wire_rod, self.limits),
                "status": {k: dict(v) for k, v in self.status.items()},
                "newest_s": None
                if self.newest_stamp_ns is None
                else (self.newest_stamp_ns - t0) * 1e-9,
            }

    def reset_run(self) -> None:
        """Forget the previous run's samples and status (a new run starts)."""
        with self.lock:
            self.traces = {c: Trace(every=1) for c in CHANNELS}
            self.counters = {t.name: Trace(every=DECIMATE) for t in contract.STREAMS}
            self.status.clear()
            self.newest_stamp_ns = self.first_stamp_ns = None
            self._feedback = self._accel = self._wire_rod = None

    def sample_clock_ns(self) -> int:
        """The event stamp: the newest sample stamp seen, the wall clock before any."""
        with self.lock:
            return self.newest_stamp_ns if self.newest_stamp_ns is not None else time.time_ns()

    # -- what the operator does ------------------------------------------------------------
    def estop(self, pressed: bool) -> None:
        """Latch the e-stop (True) or release it after a reset (False)."""
        self.estop_pub.publish(Bool(data=pressed))

    def request_stop(self) -> bool:
        """Ask the road node to taper out; False when no road node offers the service."""
        if not self.stop_client.service_is_ready():
            return False
        self.stop_client.call_async(Trigger.Request())
        return True

    def open_events(self) -> None:
        """A new event publisher, for the next run's recorder (its history is that run's)."""
        self.close_events()
        self.events_pub = self.create_publisher(
            Log, contract.EVENTS.name, rostypes.qos_profile(contract.EVENTS.qos)
        )

    def close_events(self) -> None:
        """Drop the event publisher (its history goes with it)."""
        if self.events_pub is not None:
            self.destroy_publisher(self.events_pub)
            self.events_pub = None

    def publish_event(self, ev: Event) -> None:
        """Publish one event (when a run's publisher is open)."""
        if self.events_pub is None:
            return
        msg = Log(level=ev.level, name=ev.who, msg=ev.text)
        msg.stamp.sec, msg.stamp.nanosec = divmod(ev.stamp_ns, 1_000_000_000)
        self.events_pub.publish(msg)
