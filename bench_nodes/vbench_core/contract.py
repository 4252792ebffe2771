"""The vbench topic contract: every topic's name, type, units, frame, QoS and rate.

This module is the single source of truth. Nodes, the recorder, the CLI and the tests import
it; nothing else spells a topic name. It imports no ROS, so pure code (and
the README table generator) can read it; :mod:`vbench_ros.rostypes` builds the rclpy objects.

Stamps: every sample message carries ``header.stamp = t0 + k / fs`` on the bench's sample
clock, where ``k`` is the sample index of the run and ``t0`` the run's start on that clock.
It is never the time a callback happened to run.

Setpoints carry their *play time*: the road node stamps setpoint ``k`` with
``t0 + k / fs`` where ``t0`` is the bench's clock (read from its feedback stamps) plus a lead,
``SETPOINT_LEAD_S``, longer than any stall of a Python publisher on a shared computer. A driver
honours the contract when it (see :mod:`vbench_core.setpoint_buffer`, the reference):

1. publishes feedback and sensor samples on its own sample clock, stamped ``t0 + k / fs``;
2. buffers setpoints and plays each at its stamp on that clock (never "the newest one");
3. on an underrun (no setpoint for a sample while the last one played was not neutral) tapers
   to neutral on its own, smoothly, and ignores the rest of that stream until a setpoint at
   neutral (within 0.1 mm and 10 mm/s: the first samples of every ramp-in) starts a new one;
   a stream never starts anywhere else, and from rest (after a stream that ended at neutral)
   playback restarts only at a sample at neutral, whatever is queued behind a gap;
4. on ``ESTOP`` true tapers to neutral the same way at once, whatever is buffered;
5. reports the underruns it had as the key ``underruns`` of its status, on ``STATUS_BENCH``
   (the recorder marks such a recording incomplete).

Status: each node publishes its one DiagnosticStatus on a status topic of its own
(:func:`status_topics`), not all on one: a topic with one publisher has one sequence of
publish times, which ``rerun mcap check`` (it checks by topic name) and rosbag2 (one channel
per topic) both need. Bags recorded before that have every node's status on
``LEGACY_STATUS``.

Results: each node process (road node, recorder, supervisor, replay, Rerun bridge, simulated
bench) ends by printing its result, one JSON object on one line, as the last line of its
stdout (:func:`result_line`); its logs go to stderr. The runner reads it back with
:func:`parse_result`: the last stdout line that starts with ``{``. A process that died before
it printed one has no result (``{}``). The status topics carry the same counts while a run
goes; this line is the final word (the last status message can be lost at exit).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Literal

SAMPLE_RATE_HZ = 1000
"""Nominal sample rate of every streaming topic (Hz)."""

SETPOINT_LEAD_S = 0.5
"""Default lead of a setpoint's play stamp ahead of the bench's clock (s): longer than the
longest stall of the road node's stream measured on this shared 2-core machine (362 ms,
issue 12); the road node's ``lead_s`` sets another. The e-stop does not wait for it: the
driver tapers at once (rule 4)."""
UNDERRUN_TAPER_S = 0.5
"""A driver's own taper to neutral on an underrun or an e-stop (s): the road's e-stop ramp."""
ROAD_NODE = "vbench_road"
"""The only node that may publish on ``ACTUATOR_SETPOINT`` during a run."""
BENCH_NODE = "vbench_sim_bench"
"""The simulated bench (and the hardware stand-in): a real driver names itself, but publishes
its status on ``STATUS_BENCH`` too."""
SUPERVISOR_NODE = "vbench_supervisor"
RECORDER_NODE = "vbench_recorder"

ACTUATOR_JOINT = "actuator"
SUSPENSION_JOINT = "suspension"
TYRE_JOINT = "tyre"

FRAME_ACTUATOR = "actuator"
FRAME_SPRUNG_MASS = "sprung_mass"
FRAME_BENCH = "bench"

Reliability = Literal["reliable", "best_effort"]
Durability = Literal["volatile", "transient_local"]


@dataclass(frozen=True)
class QosSpec:
    """A QoS profile as data (depth in messages)."""

    reliability: Reliability
    durability: Durability
    depth: int


# 1 kHz streams: RELIABLE with a deep queue (10 s of samples). A Python subscriber that falls
# more than `depth` behind loses data even on RELIABLE (ros2-runtime-facts.md), so the depth is
# generous and the recorder counts what it got against what was sent.
STREAM_QOS = QosSpec("reliable", "volatile", 10_000)
STATUS_QOS = QosSpec("reliable", "volatile", 50)
# A reader that needs only the newest sample of a stream (the road node's view of the bench's
# clock): best effort, so the writer never waits on its acknowledgements or resends to it
# after a stall of that reader's process.
NEWEST_QOS = QosSpec("best_effort", "volatile", 1)
# The e-stop is latched: a late joiner still sees the last state.
LATCHED_QOS = QosSpec("reliable", "transient_local", 1)
EVENTS_QOS = QosSpec("reliable", "transient_local", 100)
"""The event log's QoS: a late-joining recorder still receives the events published before it
discovered the publisher (the console makes a new publisher for each run)."""


@dataclass(frozen=True)
class Topic:
    """One contract topic."""

    name: str
    msg_type: str  # "pkg/msg/Type"
    rate_hz: float | None  # nominal; None for event topics
    frame_id: str
    qos: QosSpec
    fields: str  # the fields that carry data, with units

    @property
    def ros_type(self) -> str:
        """The ROS type name as rosbag2 writes it (``pkg/msg/Type``)."""
        return self.msg_type


ACTUATOR_SETPOINT = Topic(
    "/vbench/actuator/setpoint",
    "sensor_msgs/msg/JointState",
    SAMPLE_RATE_HZ,
    FRAME_ACTUATOR,
    STREAM_QOS,
    'name=["actuator"]; position [m] (road displacement w); velocity [m/s] (dw/dt); '
    "stamp = play time on the bench's clock (real bench: a lead ahead; buffer, play by stamp)",
)
ACTUATOR_FEEDBACK = Topic(
    "/vbench/actuator/feedback",
    "sensor_msgs/msg/JointState",
    SAMPLE_RATE_HZ,
    FRAME_ACTUATOR,
    STREAM_QOS,
    'name=["actuator"]; position [m] (measured); velocity [m/s]; effort [N] (actuator force)',
)
ACCELEROMETER = Topic(
    "/vbench/sensors/accel",
    "sensor_msgs/msg/Imu",
    SAMPLE_RATE_HZ,
    FRAME_SPRUNG_MASS,
    STREAM_QOS,
    "linear_acceleration x,y,z [m/s^2] (z vertical, gravity removed, +/-5 g); "
    "orientation_covariance[0] = angular_velocity_covariance[0] = -1 (not measured); "
    "linear_acceleration_covariance diagonal = noise variance [m^2/s^4], "
    "[0] = -1 flags a saturated sample",
)
DISPLACEMENT = Topic(
    "/vbench/sensors/displacement",
    "sensor_msgs/msg/JointState",
    SAMPLE_RATE_HZ,
    FRAME_BENCH,
    STREAM_QOS,
    'name=["suspension", "tyre"]; position [m] (pull-wire 0-0.25 m, pull-rod 0-0.10 m: '
    "offset + extension); effort = saturation flags (1.0 = reading at its range limit)",
)


def _status(who: str, node: str, values: str) -> Topic:
    return Topic(
        f"/vbench/status/{who}",
        "diagnostic_msgs/msg/DiagnosticArray",
        10.0,
        FRAME_BENCH,
        STATUS_QOS,
        f"one DiagnosticStatus, name `{node}`: level, message, key/values ({values})",
    )


STATUS_ROAD = _status(
    "road", ROAD_NODE, "state, sample, total_samples, sent, stop_reason, tripped, ..."
)
STATUS_BENCH = _status(
    "bench", BENCH_NODE, "mode, samples, underruns, publishers:<topic>, ...: a driver's, too"
)
STATUS_SUPERVISOR = _status(
    "supervisor",
    SUPERVISOR_NODE,
    "tripped, trip_stamp_ns, rms_*, margin:*, late_s, late_max_s, specimen:<check>, "
    "specimen_first_s:<check>, publishers:<topic>",
)
STATUS_RECORDER = _status("recorder", RECORDER_NODE, "received:<topic>, gaps, publishers:<topic>")
STATUS_BY_NODE: dict[str, Topic] = {
    ROAD_NODE: STATUS_ROAD,
    BENCH_NODE: STATUS_BENCH,
    SUPERVISOR_NODE: STATUS_SUPERVISOR,
    RECORDER_NODE: STATUS_RECORDER,
}
"""Each status publisher's node name and its topic."""
LEGACY_STATUS = "/vbench/status"
"""The one status topic of every node in bags recorded before one topic per node (read, never
published)."""


def status_topics() -> tuple[Topic, ...]:
    """Every node's status topic (road, bench, supervisor, recorder)."""
    return tuple(STATUS_BY_NODE.values())


def is_status(name: str) -> bool:
    """Whether a topic name is a status topic, this contract's or a legacy bag's."""
    return name == LEGACY_STATUS or any(t.name == name for t in STATUS_BY_NODE.values())


ESTOP = Topic(
    "/vbench/estop",
    "std_msgs/msg/Bool",
    None,
    FRAME_BENCH,
    LATCHED_QOS,
    "data=true trips the bench at once (latched)",
)
EVENTS = Topic(
    "/vbench/events",
    "rcl_interfaces/msg/Log",
    None,
    FRAME_BENCH,
    EVENTS_QOS,
    "stamp = the event's sample-clock stamp (the newest sample stamp seen; the wall clock "
    "before a run's first sample); level 20 info, 30 warn, 40 error (a trip), 50 fatal "
    "(an e-stop); name = who acted (`console/<session>` or a node); msg = what happened; "
    "file, function, line unused",
)
"""The operator's event log (:mod:`vbench_core.events`): every press on the console (start,
stop, e-stop, reset and its acknowledgement) and every trip it observes; recorded into every
bag, never replayed unless named, never checked for gaps (an event topic: no rate)."""

SAFETY_ACK_EVERY = 4
"""The supervisor answers on SAFETY_CHECKED every this many samples (at most)."""
SAFETY_GATE_SAMPLES = 8
"""A gated road node runs at most this many samples ahead of SAFETY_CHECKED: the bound, in
samples of sample time, on the delay from an offending sample to the start of the ramp-down."""

SAFETY_CHECKED = Topic(
    "/vbench/safety/checked",
    "builtin_interfaces/msg/Time",
    SAMPLE_RATE_HZ / SAFETY_ACK_EVERY,
    FRAME_BENCH,
    STREAM_QOS,
    "sec, nanosec: the sample stamp up to which every stream passed the safety checks "
    f"(every {SAFETY_ACK_EVERY} samples; silent once tripped): the road node's safety gate",
)

STREAMS: tuple[Topic, ...] = (ACTUATOR_SETPOINT, ACTUATOR_FEEDBACK, ACCELEROMETER, DISPLACEMENT)
"""The four sample streams, setpoint first: one per sample of the run, each stamped on the
sample clock; what the recorder checks for gaps and the analysis puts on the run's grid."""
BENCH_STREAMS: tuple[Topic, ...] = STREAMS[1:]
"""The streams the bench (or its stand-in) publishes."""

TOPICS: tuple[Topic, ...] = (
    ACTUATOR_SETPOINT,
    ACTUATOR_FEEDBACK,
    ACCELEROMETER,
    DISPLACEMENT,
    *STATUS_BY_NODE.values(),
    ESTOP,
    EVENTS,
    SAFETY_CHECKED,
)

REPLAY_SETPOINT = "/vbench/replay/actuator/setpoint"
"""Where ``vbench replay`` republishes recorded setpoints unless told ``--to-actuator``: no
actuator driver listens there."""

ROAD_STOP_SERVICE = "/vbench/road/stop"
"""std_srvs/srv/Trigger: the road node tapers out from wherever it is."""


def result_line(result: dict[str, Any]) -> str:
    """A node's result as its last stdout line (the docstring's "Results"); print it with
    ``flush=True``."""
    return json.dumps(result)


def parse_result(stdout: str | None, default: dict[str, Any] | None = None) -> dict[str, Any]:
    """A node's result from its stdout: the last line that starts with ``{``, as JSON.

    Args:
        stdout: the process's whole standard output.
        default: what to return when there is no such line (the process died before it).

    Returns:
        The result, else ``default`` (``{}`` when None).
    """
    lines = [ln for ln in (stdout or "").strip().splitlines() if ln.startswith("{")]
    if not lines:
        return {} if default is None else default
    return json.loads(lines[-1])


def markdown_table() -> str:
    """The contract as a Markdown table (used in the README; a test keeps them in sync)."""
    rows = [
        "| topic | type | rate | frame | QoS | fields and units |",
        "|---|---|---|---|---|---|",
    ]
    for t in TOPICS:
        rate = f"{t.rate_hz:g} Hz" if t.rate_hz else "event"
        qos = f"{t.qos.reliability}, {t.qos.durability}, depth {t.qos.depth}"
        rows.append(
            f"| `{t.name}` | `{t.msg_type}` | {rate} | `{t.frame_id}` | {qos} | {t.fields} |"
        )
    rows.append(
        f"| `{ROAD_STOP_SERVICE}` | `std_srvs/srv/Trigger` (service) | - | - | - | "
        "stop request: the road tapers out from where it is |"
    )
    return "\n".join(rows)
