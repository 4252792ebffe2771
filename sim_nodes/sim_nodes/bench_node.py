"""ROS 2 simulated-bench node: stands in for the hardware on the same topic contract.

Wiring only; the physics is :class:`vbench_physics.model.Bench` (the kernel ``simulate`` uses).

- subscribes to ``contract.ACTUATOR_SETPOINT``;
- publishes ``ACTUATOR_FEEDBACK`` (platen position, velocity, force), ``ACCELEROMETER`` and
  ``DISPLACEMENT`` (pull-wire, pull-rod), and its state on ``STATUS_BENCH``.

Modes (parameter ``mode``):

- ``lockstep``: each setpoint advances the model by one sample; the outputs carry the
  setpoint's stamp. Deterministic, as fast as the road is fed.
- ``free_running``: the hardware stand-in. The node runs on its own sample clock at ``fs_hz``
  (paced, with catch-up), outputs carry its own ``t0 + k / fs`` stamps, and it is the reference
  driver of the contract (``contract`` docstring): setpoints are buffered and each is played at
  its stamp (:class:`vbench_core.setpoint_buffer.SetpointBuffer`); an underrun or ``ESTOP``
  true tapers to neutral on its own over ``taper_s``.

``fault`` (conformance tests of ``vbench bench check`` only): ``publish_time_stamps`` stamps
each sample with the wall clock when it is published instead of its sample time, ``frame``
sends a wrong ``frame_id``.
"""

from __future__ import annotations

import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Bool

from vbench_bag import cdr
from vbench_core import contract, sampletime
from vbench_core.errors import VbenchError
from vbench_core.setpoint_buffer import SetpointBuffer
from vbench_physics.kernel import layout
from vbench_physics.model import Bench, BenchSample
from vbench_physics.sensors import load_sensors
from vbench_physics.suspension import load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle
from vbench_ros import rostypes
from vbench_ros.priority import raise_node_priority
from vbench_ros.spinning import run_node

MODES = ("lockstep", "free_running")
FAULTS = ("", "publish_time_stamps", "frame")


class BenchNode(Node):
    """The simulated bench; see the module docstring."""

    def __init__(self) -> None:
        super().__init__(contract.BENCH_NODE)
        p = self.declare_parameters(
            "",
            [
                ("suspension", "hp_original"),
                ("vehicle_file", ""),
                ("actuator_file", ""),
                ("actuator_mode", ""),
                ("sensors_file", ""),
                ("mode", "lockstep"),
                ("fs_hz", contract.SAMPLE_RATE_HZ),
                ("noise_seed", 1),
                ("taper_s", contract.UNDERRUN_TAPER_S),
                ("fault", ""),
            ],
        )
        v = {param.name: param.value for param in p}
        if v["mode"] not in MODES:
            raise VbenchError(f"parameter 'mode' = {v['mode']!r} is not one of {', '.join(MODES)}")
        self.mode = v["mode"]
        if v["fault"] not in FAULTS:
            raise VbenchError(
                f"parameter 'fault' = {v['fault']!r} is not one of "
                f"{', '.join(repr(f) for f in FAULTS)}"
            )
        self.fault = v["fault"]
        self.fs = int(v["fs_hz"])
        if self.fs <= 0:
            raise VbenchError(f"parameter 'fs_hz' must be > 0, got {self.fs}")
        vehicle = load_vehicle(v["vehicle_file"] or None)
        actuator = load_actuator(v["actuator_file"] or None, v["actuator_mode"] or None)
        self.suspension = load_suspension(v["suspension"])
        self.bench = Bench(
            vehicle,
            self.suspension,
            self.fs,
            actuator,
            load_sensors(v["sensors_file"] or None),
            int(v["noise_seed"]),
        )
        self.accel_var = (self.bench.sensors.accel_noise_density_mps2_per_rthz**2) * self.fs / 2
        self.steps = 0
        self.buffer = SetpointBuffer(self.fs, float(v["taper_s"]))
        self.clock_ns = 0  # the stamp of the newest sample of the free-running clock
        self.behind_max_s = 0.0  # the most its clock fell behind this host's (s): a backlog
        self.estop_wall_ns = 0  # this host's wall clock when the first e-stop arrived
        self._lock = threading.Lock()

        def pub(topic: contract.Topic, cls: type) -> object:
            return self.create_publisher(cls, topic.name, rostypes.qos_profile(topic.qos))

        self.feedback_pub = pub(contract.ACTUATOR_FEEDBACK, JointState)
        self.accel_pub = pub(contract.ACCELEROMETER, Imu)
        self.disp_pub = pub(contract.DISPLACEMENT, JointState)
        self.status_pub = pub(contract.STATUS_BENCH, DiagnosticArray)
        self.setpoint_sub = self.create_subscription(
            JointState,
            contract.ACTUATOR_SETPOINT.name,
            self._on_setpoint,
            rostypes.qos_profile(contract.ACTUATOR_SETPOINT.qos),
            raw=True,
        )
        # pre-encoded messages (cdr): building message objects costs more than the physics
        self.create_subscription(
            Bool, contract.ESTOP.name, self._on_estop, rostypes.qos_profile(contract.ESTOP.qos)
        )
        wrong = self.fault == "frame"
        self.fb_codec = cdr.JointStateCodec(
            "base_link" if wrong else contract.ACTUATOR_FEEDBACK.frame_id,
            [contract.ACTUATOR_JOINT],
            1,
            1,
            1,
        )
        self.imu_codec = cdr.ImuCodec("base_link" if wrong else contract.ACCELEROMETER.frame_id)
        self.disp_codec = cdr.JointStateCodec(
            "base_link" if wrong else contract.DISPLACEMENT.frame_id,
            [contract.SUSPENSION_JOINT, contract.TYRE_JOINT],
            2,
            0,
            2,
        )
        self.imu_doubles = [0.0] * cdr.IMU_DOUBLES
        self.imu_doubles[3] = 1.0  # identity quaternion (the message default)
        self.imu_doubles[4] = -1.0  # orientation unknown
        self.imu_doubles[13 + 3] = -1.0  # angular velocity unknown
        base = cdr.IMU_LINEAR_ACCEL + 3
        self.imu_doubles[base + 4] = self.imu_doubles[base + 8] = self.accel_var
        self.create_timer(1.0 / contract.STATUS_BENCH.rate_hz, self.publish_status)
        self.get_logger().info(
            f"{self.mode} bench: suspension {self.suspension.name} ({self.suspension.type}), "
            f"actuator {actuator.mode}, {self.fs} Hz"
        )
        if self.mode == "free_running":  # it stands in for hardware, which no host load stalls
            raise_node_priority(self)

    def _on_setpoint(self, data: bytes) -> None:
        try:
            msg = cdr.decode_joint_state(data)
            w, wd = msg.position[0], msg.velocity[0] if msg.velocity else 0.0
        except (cdr.CdrError, IndexError):
            self.get_logger().error("setpoint that is not a JointState with a position: ignored")
            return
        if self.mode == "lockstep":
            self.publish_sample(self.bench.step(w, wd), *divmod(msg.stamp_ns, 1_000_000_000))
        else:
            with self._lock:
                self.buffer.push(msg.stamp_ns, w, wd, self.clock_ns)

    def _on_estop(self, msg: Bool) -> None:
        if msg.data and self.mode == "free_running":
            self.estop_wall_ns = self.estop_wall_ns or time.time_ns()  # for the latency figure
            with self._lock:
                self.buffer.trip(self.clock_ns + sampletime.period_ns(self.fs), "e-stop")

    def publish_sample(self, s: BenchSample, sec: int, nanosec: int) -> None:
        """Publish one sample's feedback, accelerometer and displacement messages."""
        o, rd = s.out, s.readings
        fb = self.fb_codec.encode(
            sec,
            nanosec,
            (float(o[layout.O_XA]),),
            (float(o[layout.O_VA]),),
            (float(o[layout.O_FACT]),),
        )
        d = self.imu_doubles
        base = cdr.IMU_LINEAR_ACCEL
        d[base], d[base + 1], d[base + 2] = rd.accel_mps2
        d[base + 3] = -1.0 if rd.accel_saturated else self.accel_var  # saturated: cov -1
        imu = self.imu_codec.encode(sec, nanosec, d)
        wire = (rd.wire_m, rd.rod_m)
        sat = (float(rd.wire_saturated), float(rd.rod_saturated))
        disp = self.disp_codec.encode(sec, nanosec, wire, (), sat)
        self.feedback_pub.publish(fb)
        self.accel_pub.publish(imu)
        self.disp_pub.publish(disp)
        self.steps += 1

    def free_run(self, stop: threading.Event) -> None:
        """Own sample clock with catch-up; plays each buffered setpoint at its stamp."""
        t0_ns = self.get_clock().now().nanoseconds
        start = time.monotonic_ns()
        period = 1e9 / self.fs
        k = 0
        while not stop.is_set():
            due = int((time.monotonic_ns() - start) / period) + 1
            self.behind_max_s = max(self.behind_max_s, (due - 1 - k) / self.fs)
            while k < due:
                stamp = sampletime.stamp_ns(t0_ns, k, self.fs)
                with self._lock:
                    self.clock_ns = stamp
                    w, wd = self.buffer.tick(stamp)
                if self.fault == "publish_time_stamps":
                    stamp = time.time_ns()
                self.publish_sample(self.bench.step(w, wd), *divmod(stamp, 1_000_000_000))
                k += 1
            time.sleep(max(0.0, (start + k * period - time.monotonic_ns()) * 1e-9))

    def publish_status(self) -> None:
        """Publish the node's state as one DiagnosticStatus."""
        st = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=self.get_name(),
            message=f"{self.mode}: {self.steps} samples",
            hardware_id="simulated_bench",
        )
        st.values = [
            KeyValue(key="mode", value=self.mode),
            KeyValue(key="samples", value=str(self.steps)),
            KeyValue(key="suspension", value=self.suspension.name),
        ]
        if self.mode == "free_running":
            b = self.buffer
            c = b.counts
            st.values += [
                KeyValue(key=k, value=str(x))
                for k, x in (
                    ("buffer_state", b.state),
                    ("buffer_reason", b.reason),
                    ("taper_start_ns", b.taper_start_ns or ""),
                    ("underruns", c.underruns),
                    ("setpoints_played", c.played),
                    ("setpoints_late", c.late),
                    ("setpoints_dropped", c.dropped),
                    ("buffered_s", f"{b.depth_s:.3f}"),
                    ("clock_behind_max_s", f"{self.behind_max_s:.3f}"),
                    ("estop_wall_ns", self.estop_wall_ns or ""),
                )
            ]
        st.values += [
            # a lockstep road waits until the bench has matched its setpoint publisher
            KeyValue(
                key=f"publishers:{contract.ACTUATOR_SETPOINT.name}",
                value=str(self.setpoint_sub.get_publisher_count()),
            ),
        ]
        # and the readers its streams have matched (writer side: a sample published before a
        # reader matched never reaches it), so a road can wait for the recorder's match too
        st.values += [
            KeyValue(key=f"subscribers:{p.topic_name}", value=str(p.get_subscription_count()))
            for p in (self.feedback_pub, self.accel_pub, self.disp_pub)
        ]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(arr)


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``vbench-sim-bench --ros-args --params-file ros_ws/params/sim_bench.yaml``.

    SIGINT and SIGTERM end it cleanly (exit 0) after it reports its final sample count.
    """

    def start(node: BenchNode, stop: threading.Event) -> threading.Thread | None:
        if node.mode != "free_running":
            return None
        t = threading.Thread(target=node.free_run, args=(stop,), daemon=True)
        t.start()
        return t

    def finish(node: BenchNode) -> int:
        # every sample published reaches its readers before this process ends (a reliable
        # writer's unacknowledged samples die with it), then the final count
        for pub in (node.feedback_pub, node.accel_pub, node.disp_pub):
            pub.wait_for_all_acked(Duration(seconds=2))  # a dead reader costs 2 s, not the run
        node.publish_status()  # the final sample count, for the recorder's integrity check
        print(contract.result_line({"samples": node.steps}), flush=True)
        time.sleep(0.2)
        return 0

    return run_node(BenchNode, contract.BENCH_NODE, start=start, finish=finish, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
