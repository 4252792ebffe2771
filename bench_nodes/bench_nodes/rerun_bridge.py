"""ROS 2 → Rerun bridge for a live run (``vbench run --rerun``): wiring only.

Subscribes to the four contract streams with raw, BEST_EFFORT subscriptions of small depth:
a reliable writer does not wait for a best-effort reader, so a slow bridge drops its own
samples and never holds up the bench or the recorder (the recorder's counts prove it). Every
``decimate``-th sample by sample index (default 10: 100 Hz) is decoded (:mod:`vbench_bag.cdr`)
and buffered; the buffers go to Rerun every 0.1 s as columns (``send_columns``).

Entity paths are those of ``vbench view`` (``analysis/rerun_view.py``), on the same
``sample_time`` timeline (seconds from the run's first setpoint):

| entity path | content (unit) |
| --- | --- |
| /runs/<name>/road | actuator setpoint position (m) |
| /runs/<name>/actuator | actuator feedback position (m) |
| /runs/<name>/sprung_accel | sprung-mass vertical acceleration (m/s²) |
| /runs/<name>/deflection | pull-wire reading minus its offset (m) |
| /runs/<name>/tyre_load | k_t × tyre compression from the pull-rod (N; live: no damping term) |

Output: ``url`` (default the viewer on localhost, ``rerun+http://127.0.0.1:9876/proxy``; the
bridge only connects out, it listens on nothing), or an .rrd file with ``save``.
"""

from __future__ import annotations

import sys
import threading

import numpy as np
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from vbench_bag import cdr
from vbench_core import contract, sampletime
from vbench_core.errors import VbenchError
from vbench_ros.spinning import run_node

DEFAULT_URL = "rerun+http://127.0.0.1:9876/proxy"
TIMELINE = "sample_time"
QUANTITIES = (
    ("road", "Road setpoint w (m)"),
    ("actuator", "Actuator feedback position (m)"),
    ("sprung_accel", "Sprung-mass acceleration (m/s²)"),
    ("deflection", "Suspension deflection (m)"),
    ("tyre_load", "Tyre load, k_t part (N)"),
)


class RerunBridge(Node):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("vbench_rerun_bridge")
        p = self.declare_parameters(
            "",
            [
                ("url", DEFAULT_URL),
                ("save", ""),
                ("name", "live"),
                ("decimate", 10),
                ("wire_offset_m", 0.125),
                ("rod_offset_m", 0.05),
                ("tyre_stiffness_n_per_m", 6.0e5),
                ("fs_hz", contract.SAMPLE_RATE_HZ),
            ],
        )
        v = {x.name: x.value for x in p}
        self.n = int(v["decimate"])
        if self.n < 1:
            raise VbenchError(f"decimate must be >= 1, got {self.n}")
        # rerun is heavy and optional: imported only when something is logged
        import rerun as rr

        self.rr = rr
        self.name = str(v["name"])
        self.period = sampletime.period_ns(int(v["fs_hz"]))
        self.offsets = (float(v["wire_offset_m"]), float(v["rod_offset_m"]))
        self.kt = float(v["tyre_stiffness_n_per_m"])
        self.rec = rr.RecordingStream("vbench", recording_id=f"live-{self.name}")
        if v["save"]:
            self.rec.save(v["save"], default_blueprint=self.blueprint())
        else:
            self.rec.connect_grpc(v["url"], default_blueprint=self.blueprint())
        self.t0: int | None = None
        self.buf: dict[str, tuple[list[int], list[float]]] = {q: ([], []) for q, _ in QUANTITIES}
        self.sent = dict.fromkeys(self.buf, 0)
        self._lock = threading.Lock()
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.BEST_EFFORT
        )
        for topic, cls, cb in (
            (contract.ACTUATOR_SETPOINT, JointState, self._on_setpoint),
            (contract.ACTUATOR_FEEDBACK, JointState, self._on_feedback),
            (contract.ACCELEROMETER, Imu, self._on_accel),
            (contract.DISPLACEMENT, JointState, self._on_disp),
        ):
            self.create_subscription(cls, topic.name, cb, qos, raw=True)
        for q, _ in QUANTITIES:
            self.rec.log(f"/runs/{self.name}/{q}", rr.SeriesLines(names=[self.name]), static=True)
        self.create_timer(0.1, self.flush)

    def blueprint(self) -> object:
        """One time-series view per quantity."""
        # rerun is heavy and optional: imported only when something is logged
        import rerun.blueprint as rrb

        return rrb.Blueprint(
            rrb.Vertical(
                *[
                    rrb.TimeSeriesView(origin=f"/runs/{self.name}/{q}", name=title)
                    for q, title in QUANTITIES
                ]
            ),
            rrb.TimePanel(timeline=TIMELINE),
        )

    def _keep(self, stamp: int) -> bool:
        if self.t0 is None:
            return False
        k = (stamp - self.t0) // self.period
        return k >= 0 and k % self.n == 0

    def _add(self, q: str, stamp: int, value: float) -> None:
        with self._lock:
            t, x = self.buf[q]
            t.append(stamp - (self.t0 or 0))
            x.append(value)

    def _on_setpoint(self, data: bytes) -> None:
        stamp = cdr.stamp_ns(data)
        if self.t0 is None:
            self.t0 = stamp  # the run's first setpoint (the streams share its clock)
        if self._keep(stamp):
            self._add("road", stamp, cdr.decode_joint_state(data).position[0])

    def _on_feedback(self, data: bytes) -> None:
        stamp = cdr.stamp_ns(data)
        if self._keep(stamp):
            self._add("actuator", stamp, cdr.decode_joint_state(data).position[0])

    def _on_accel(self, data: bytes) -> None:
        stamp = cdr.stamp_ns(data)
        if self._keep(stamp):
            self._add("sprung_accel", stamp, cdr.decode_imu(data)[2][cdr.IMU_LINEAR_ACCEL + 2])

    def _on_disp(self, data: bytes) -> None:
        stamp = cdr.stamp_ns(data)
        if self._keep(stamp):
            m = cdr.decode_joint_state(data)
            self._add("deflection", stamp, m.position[0] - self.offsets[0])
            self._add("tyre_load", stamp, -self.kt * (m.position[1] - self.offsets[1]))

    def flush(self) -> None:
        """Send what is buffered, one column batch per quantity."""
        rr = self.rr
        with self._lock:
            batches = {q: b for q, b in self.buf.items() if b[0]}
            self.buf = {q: ([], []) for q, _ in QUANTITIES}
        for q, (t, x) in batches.items():
            self.rec.send_columns(
                f"/runs/{self.name}/{q}",
                indexes=[rr.TimeColumn(TIMELINE, duration=np.array(t, dtype="m8[ns]"))],
                columns=rr.Scalars.columns(scalars=np.array(x)),
            )
            self.sent[q] += len(t)


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``vbench-rerun-bridge --ros-args -p save:=live.rrd``."""

    def finish(node: RerunBridge) -> int:
        node.flush()
        node.rec.flush()
        print(contract.result_line({"logged": node.sent}), flush=True)
        return 0

    return run_node(RerunBridge, "vbench_rerun_bridge", finish=finish, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
