"""ROS 2 road node: plays an ISO 8608 road on the servo actuator's setpoint topic.

Wiring only; the road, pre-flight, playback and guard logic live in pure modules, and the
parameters (names, types, defaults, checks) in :class:`vbench_core.road_params.RoadNodeParams`.

- publishes ``contract.ACTUATOR_SETPOINT`` at fs, paced by the sample clock with catch-up,
  stamps ``t0 + k / fs``;
- publishes its state on ``contract.STATUS_ROAD`` at 10 Hz;
- ``contract.ESTOP`` (true) and SIGINT/SIGTERM taper out (e-stop ramp / stop ramp);
- the ``contract.ROAD_STOP_SERVICE`` Trigger service tapers out over the stop ramp.

Answers and the safety gate: ``answer_topic`` is ``feedback`` (the bench's
``ACTUATOR_FEEDBACK``) or ``safety`` (the supervisor's ``SAFETY_CHECKED``: every stream checked
up to that stamp). With ``flow_window`` > 0 the run is accelerated: a sample is sent only while
fewer than ``flow_window`` samples await their answer. With ``gate_window`` > 0 a paced run
waits the same way. Gated on ``safety``, a limit exceeded at sample j stops the answers at j,
so the road sends at most ``window`` - 1 further samples before the e-stop ramp: the ramp-down
begins within ``window`` samples of sample time whatever the processes' latencies. Once a
trip is latched the taper never waits.

Play stamps (the hardware path): with ``lead_s`` > 0 the node reads the bench's clock from its
feedback stamps and stamps sample ``k`` with ``t0 + k / fs``, ``t0`` = the bench's clock now
(:meth:`RoadNode.bench_now_ns`) + ``lead_s``: each setpoint reaches the driver that long
before its play time, and the driver plays it by its stamp (``contract`` docstring), so a
stall of this process shorter than the lead changes nothing at the actuator.

Prints its result (:meth:`RoadNode.result`) as its last stdout line (``contract``'s "Results").

Exit code: 0 completed, 3 stopped, 4 tripped (e-stop or envelope guard), 2 bad parameters or a
road that fails pre-flight.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from collections import deque

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from vbench_bag import cdr
from vbench_core import contract, sampletime
from vbench_core.envelope import EnvelopeGuard, load_envelope
from vbench_core.errors import VbenchError
from vbench_core.exitcodes import EXIT_BAD_INPUT, EXIT_COMPLETED, EXIT_STOPPED, EXIT_TRIPPED
from vbench_core.playback import Player, Sample, settle
from vbench_core.road_params import ANSWER_TOPICS, RoadNodeParams, prepare
from vbench_ros import rostypes
from vbench_ros.middleware import init_rclpy
from vbench_ros.priority import raise_node_priority

ANSWER_TIMEOUT_S = 5.0


class RoadNode(Node):
    """Publishes road setpoints; see the module docstring."""

    def __init__(self) -> None:
        super().__init__(contract.ROAD_NODE)
        declared = self.declare_parameters("", RoadNodeParams.declarations())
        p = RoadNodeParams.from_values({param.name: param.value for param in declared})
        self.fs, self.rate = int(p.fs_hz), float(p.rate)
        self.flow_window, self.gate_window = int(p.flow_window), int(p.gate_window)
        self.window = p.window
        self.recorder_lead = int(p.recorder_lead)
        self.bench_stream_subscribers = int(p.bench_stream_subscribers)
        self.lead_s = float(p.lead_s)
        if self.lead_s:  # the real bench's path: paced, and the driver plays by stamp
            raise_node_priority(self)
        self.min_subscribers = int(p.min_subscribers)
        self.subscriber_timeout_s = float(p.subscriber_timeout_s)
        self._init_state()
        env = load_envelope(p.envelope_file or None)
        profile, self.preflight, label = prepare(p, env)
        self.player = Player(profile, p.ramp_in_s, p.ramp_out_s, p.stop_ramp_s, p.estop_ramp_s)
        self.guard = EnvelopeGuard(env, self.fs)

        self.pub = self.create_publisher(
            JointState,
            contract.ACTUATOR_SETPOINT.name,
            rostypes.qos_profile(contract.ACTUATOR_SETPOINT.qos),
        )
        self.status_pub = self.create_publisher(
            DiagnosticArray, contract.STATUS_ROAD.name, rostypes.qos_profile(contract.STATUS_QOS)
        )
        self.create_subscription(
            Bool, contract.ESTOP.name, self._on_estop, rostypes.qos_profile(contract.ESTOP.qos)
        )
        self.create_service(Trigger, contract.ROAD_STOP_SERVICE, self._on_stop)
        self._subscribe_answers(p)
        self.codec = cdr.JointStateCodec(
            contract.ACTUATOR_SETPOINT.frame_id, [contract.ACTUATOR_JOINT], 1, 1, 0
        )  # pre-encoded setpoints: a message object costs more than the rest of a sample
        self.create_timer(1.0 / contract.STATUS_ROAD.rate_hz, self.publish_status)
        self.get_logger().info(
            f"{label}: {self.player.total} samples "
            f"({self.player.m_in} ramp-in, {profile.n_samples} run, {self.player.m_out} ramp-out); "
            f"peak stroke {self.preflight.peak_stroke_m * 1e3:.1f} mm"
        )

    def _init_state(self) -> None:
        """The run's state before the first sample."""
        self.recorder_count: int | None = None
        self.ready: dict[str, bool] = {}  # node name: it has discovered every stream publisher
        self.bench_clock_ns: int | None = None  # the newest feedback stamp (lead_s > 0)
        self._clock_offsets: deque[int] = deque(maxlen=2000)  # feedback stamp - host time
        self.play_s = 0.0
        self.tripped: str | None = None
        self.t0_ns = 0
        self.sent = 0
        self.guard_acted = 0
        self._settling: list[Sample] = []
        self._lock = threading.Lock()
        self.signalled = ""  # the signal that asked for a stop (on_signal), until taken
        self._fb = threading.Condition()
        self.feedback_count = 0

    def _subscribe_answers(self, p: RoadNodeParams) -> None:
        """The status topics waited for, the bench's clock (``lead_s``) and the answers
        (``window``)."""
        self.fb_sub = None
        safety = self.window and p.answer_topic == "safety"
        # the gate's answers need a supervisor that sees every stream, and a simulated bench
        # that sees the setpoints, from the first sample (another subscriber, say a probe, can
        # make up min_subscribers while one of them is still unmatched)
        self.wait_for = (
            ([contract.RECORDER_NODE] if p.wait_recorder else [])
            + ([contract.SUPERVISOR_NODE] if safety else [])
            + ([contract.BENCH_NODE] if p.wait_bench else [])
        )
        # the status topics of the nodes it waits for, and the recorder's for the flow window:
        # only those, so that a node absent from this run (no simulated bench on hardware)
        # is never waited for
        listen = set(self.wait_for) | ({contract.RECORDER_NODE} if self.flow_window else set())
        for node in sorted(listen):
            self.create_subscription(
                DiagnosticArray,
                contract.STATUS_BY_NODE[node].name,
                self._on_status,
                rostypes.qos_profile(contract.STATUS_QOS),
            )
        if self.lead_s:
            self.fb_sub = self.create_subscription(
                JointState,
                contract.ACTUATOR_FEEDBACK.name,
                self._on_bench_clock,
                rostypes.qos_profile(contract.NEWEST_QOS),
                raw=True,
            )
        if self.window:
            topic = ANSWER_TOPICS[p.answer_topic]
            self.fb_sub = self.create_subscription(
                rostypes.msg_class(topic),
                topic.name,
                self._on_answer,
                rostypes.qos_profile(topic.qos),
                raw=True,
            )

    def _on_status(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name in self.wait_for:
                pubs = [int(kv.value) for kv in st.values if kv.key.startswith("publishers:")]
                subs = [int(kv.value) for kv in st.values if kv.key.startswith("subscribers:")]
                # it has discovered every stream publisher (ours and the bench's); the bench's
                # streams have matched every reader of the run (the recorder's among them)
                self.ready[st.name] = (
                    bool(pubs)
                    and min(pubs) >= 1
                    and (
                        st.name != contract.BENCH_NODE
                        or min(subs, default=0) >= self.bench_stream_subscribers
                    )
                )
            if st.name == contract.RECORDER_NODE:
                counts = [int(kv.value) for kv in st.values if kv.key.startswith("received:")]
                if counts:
                    with self._fb:
                        self.recorder_count = min(counts)
                        self._fb.notify()

    def _on_answer(self, data: bytes) -> None:
        # the sample index answered, from the stamp: a lost message costs nothing
        k = (cdr.stamp_ns(data) - self.t0_ns) * self.fs // 1_000_000_000
        with self._fb:
            self.feedback_count = max(self.feedback_count, k + 1)
            self._fb.notify()

    def _on_bench_clock(self, data: bytes) -> None:
        stamp = cdr.stamp_ns(data)
        self.bench_clock_ns = stamp
        self._clock_offsets.append(stamp - time.time_ns())

    def bench_now_ns(self) -> int:
        """The bench's clock now, on its sample grid (ns): the newest feedback stamp moved on by
        the host time since, taking the least-delayed of the recent feedback samples (a sample
        that arrived late, after a stall of either process, would put the clock behind)."""
        assert self.bench_clock_ns is not None
        period = sampletime.period_ns(self.fs)
        est = time.time_ns() + max(self._clock_offsets)
        return self.bench_clock_ns + max(0, -(-(est - self.bench_clock_ns) // period)) * period

    def _on_estop(self, msg: Bool) -> None:
        if msg.data:
            self.trip("e-stop")

    def _on_stop(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        with self._lock:
            self.player.request_stop("stop requested")
        resp.success, resp.message = True, f"tapering out from sample {self.player.k}"
        return resp

    def on_signal(self, signum: int, _frame: object) -> None:
        """SIGINT/SIGTERM: taper out over the stop ramp from the next sample. Never a lock
        here: the handler runs on the main thread, which may hold one right then (a CI run hung
        for good on a SIGTERM that arrived inside ``_send_next``; the road never tapered)."""
        self.signalled = signal.Signals(signum).name

    def trip(self, reason: str) -> None:
        """Latch a trip and taper out over the e-stop ramp."""
        with self._lock:
            if self.tripped is None:
                self.tripped = reason
                self.get_logger().error(f"trip: {reason}; tapering out")
            self.player.request_stop(reason, emergency=True)
        with self._fb:
            self._fb.notify()  # a gated send waiting for an answer goes on with the taper

    def wait_for_subscribers(self) -> bool:
        """Block until ``min_subscribers`` match the setpoint topic (or the timeout)."""
        deadline = time.monotonic() + self.subscriber_timeout_s
        while (
            self.pub.get_subscription_count() < self.min_subscribers
            or (self.fb_sub is not None and self.fb_sub.get_publisher_count() < 1)
            or not all(self.ready.get(n, False) for n in self.wait_for)
            or (self.lead_s and (self.bench_clock_ns is None or not self._bench_listens()))
        ):
            if time.monotonic() > deadline:
                return False
            time.sleep(0.01)
        time.sleep(0.1)  # let the matches settle in both directions
        return True

    def _bench_listens(self) -> bool:
        """Every node publishing feedback (the bench's driver, whatever its name) has a
        subscription on the setpoints: a driver that joined halfway would drop the stream."""

        def names(infos: list) -> set[str]:
            return {f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos}

        fb = names(self.get_publishers_info_by_topic(contract.ACTUATOR_FEEDBACK.name))
        sp = names(self.get_subscriptions_info_by_topic(contract.ACTUATOR_SETPOINT.name))
        return bool(fb) and fb <= sp

    def _publish(self, s: Sample) -> None:
        w, wd, acted = self.guard.apply(s.w_m, s.w_dot_mps)
        if acted:
            self.guard_acted += 1
            if self.tripped is None:
                self.trip(f"envelope guard at sample {s.k} (w={s.w_m:.4f} m)")
        stamp = sampletime.stamp_ns(self.t0_ns, s.k, self.fs)
        self.pub.publish(self.codec.encode(*divmod(stamp, 1_000_000_000), (w,), (wd,)))
        self.sent += 1

    def _may_send(self, k: int) -> bool:
        """Whether sample ``k`` may go out now (called under ``self._fb``)."""
        if self.tripped is not None or self.signalled:
            return True  # a taper to neutral never waits
        if self.window and self.feedback_count < k - self.window + 1:
            return False
        rec = self.recorder_count
        return not self.flow_window or rec is None or k - rec < self.recorder_lead

    def _wait_turn(self) -> bool:
        """Block until the next sample may be sent; False (and a trip) after 5 s without an
        answer."""
        if not self.window:
            return True
        k = self.player.k
        with self._fb:
            if self._fb.wait_for(lambda: self._may_send(k), timeout=ANSWER_TIMEOUT_S):
                return True
            answered, rec = self.feedback_count, self.recorder_count
        if answered < k - self.window + 1:
            self.trip(
                f"no answer on the {self.fb_sub.topic_name} for {ANSWER_TIMEOUT_S:g} s "
                f"at sample {k} (last answer: sample {answered - 1})"
            )
        else:  # the answers came; the recorder's count did not (recorder_lead)
            self.trip(
                f"the recorder was {k - (rec or 0)} samples behind for "
                f"{ANSWER_TIMEOUT_S:g} s at sample {k} (recorder lead "
                f"{self.recorder_lead})"
            )
        return False

    def play(self) -> None:
        """Publish every sample: paced by the sample clock (scaled by ``rate``) with catch-up,
        or, with ``flow_window`` > 0 (accelerated lockstep), as fast as the answers come."""
        if self.lead_s and self.bench_clock_ns is not None:
            period = sampletime.period_ns(self.fs)
            self.t0_ns = self.bench_now_ns() + round(self.lead_s * self.fs) * period
        else:
            self.t0_ns = self.get_clock().now().nanoseconds
        t_start = time.monotonic()
        try:
            self._play()
        finally:
            self.play_s = time.monotonic() - t_start

    def _play(self) -> None:
        while self.flow_window and self._wait_turn():
            if not self._send_next():
                return
        self._play_paced()  # the run, or the taper after a timeout

    def _send_next(self) -> bool:
        """Publish the player's next sample; False when the run is over."""
        with self._lock:
            if self.signalled:
                self.player.request_stop(f"signal {self.signalled}")
                self.signalled = ""
            s = self.player.next()
        if s is None:
            # the guard held the actuator off the player's taper (which ended at 0): settle it
            # to rest over the e-stop ramp, never leave it where the guard stopped it
            if not self._settling and self.guard.prev_m != 0.0:
                self._settling = settle(
                    self.guard.prev_m, self.player.k, self.player.m_estop, self.fs
                )
            if not self._settling:
                return False
            s = self._settling.pop(0)
        self._publish(s)
        return True

    def _play_paced(self) -> None:
        """Publish the rest of the run on the sample clock (gated by ``gate_window``)."""
        start = time.monotonic_ns()
        ns_per_sample = 1e9 / (self.fs * self.rate)
        k = 0
        while True:
            due = int((time.monotonic_ns() - start) / ns_per_sample) + 1
            while k < due:
                if self.gate_window and self.tripped is None:
                    self._wait_turn()
                if not self._send_next():
                    return
                k += 1
            time.sleep(max(0.0, (start + k * ns_per_sample - time.monotonic_ns()) * 1e-9))

    def publish_status(self) -> None:
        """Publish the node's state as one DiagnosticStatus."""
        st = DiagnosticStatus()
        st.name = self.get_name()
        st.hardware_id = "servo_actuator"
        state = self.player.state
        if self.tripped:
            st.level, st.message = DiagnosticStatus.ERROR, f"tripped: {self.tripped}"
        else:
            st.level, st.message = DiagnosticStatus.OK, state
        pairs = {
            "state": state,
            "sample": str(self.player.k),
            "total_samples": str(self.player.total),
            "sent": str(self.sent),
            "guard_acted": str(self.guard_acted),
            "stop_reason": self.player.stop_reason or "",
            "tripped": self.tripped or "",
        }
        st.values = [KeyValue(key=k, value=v) for k, v in pairs.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.status_pub.publish(arr)

    def result(self) -> dict[str, object]:
        """The final word for the runner: samples sent, play time (s), how the run ended."""
        return {
            "sent": self.sent,
            "play_s": self.play_s,
            "state": self.player.state,
            "stop_reason": self.player.stop_reason or "",
            "tripped": self.tripped or "",
        }

    def outcome(self) -> int:
        """Exit code for how the run ended."""
        if self.tripped:
            return EXIT_TRIPPED
        return EXIT_STOPPED if self.player.stop_reason else EXIT_COMPLETED


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``vbench-road-node --ros-args --params-file ros_ws/params/road_node.yaml``."""
    init_rclpy(argv)
    node: RoadNode | None = None
    executor: EventsExecutor | None = None
    spinner: threading.Thread | None = None
    try:
        try:
            node = RoadNode()
        except VbenchError as exc:
            print(f"vbench_road: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        signal.signal(signal.SIGINT, node.on_signal)
        signal.signal(signal.SIGTERM, node.on_signal)
        executor = EventsExecutor()
        executor.add_node(node)
        spinning = threading.Event()
        spinning.set()
        ex = executor

        def spin() -> None:
            while spinning.is_set():
                ex.spin_once(timeout_sec=0.05)

        spinner = threading.Thread(target=spin, daemon=True)
        spinner.start()
        if not node.wait_for_subscribers():
            print(
                f"vbench_road: no subscriber on {contract.ACTUATOR_SETPOINT.name} within "
                f"{node.subscriber_timeout_s:g} s",
                file=sys.stderr,
            )
            return EXIT_BAD_INPUT
        node.play()
        node.publish_status()
        node.pub.wait_for_all_acked(Duration(seconds=10))
        node.status_pub.wait_for_all_acked(Duration(seconds=2))
        node.get_logger().info(f"done: {node.sent} samples sent, outcome {node.outcome()}")
        # the final word for the recorder (through the runner): the last status message can be
        # lost when this process ends right after it (the cause of a flaky "stopped" outcome)
        print(contract.result_line(node.result()), flush=True)
        return node.outcome()
    finally:
        if spinner is not None:
            spinning.clear()
            spinner.join(timeout=2.0)
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main())
