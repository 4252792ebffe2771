"""ROS 2 recorder node: every contract topic, raw CDR bytes, into a rosbag2-style MCAP bag.

Wiring only; the bag format is :mod:`vbench_bag.writer`, the checks :mod:`vbench_core.integrity`.

- raw (serialized) subscriptions to every topic of ``contract.TOPICS``: the bytes are written
  exactly as received (``serialize_message`` is never used: it can append junk bytes);
- as rosbag2 Jazzy records: log time = the middleware's receive timestamp, publish time = its
  source timestamp (both from the message info), sequence 0; the sample clock stays in the
  header. Every topic's channel is created at start, when the recorder subscribes, as rosbag2
  creates one when it subscribes (so a killed recorder's bag has ``/vbench/estop`` too, once
  its first chunk is written). No publisher is discovered yet then, so each channel's
  ``offered_qos_profiles`` is the topic's contract QoS (one profile, :func:`bag.qos_profiles`:
  what every contract publisher offers), and ``metadata.yaml`` says the same (rosbags matches
  the two);
- a timer closes the bag's open chunk every ``FLUSH_TICK_S`` once its oldest message has
  waited ``bag.FLUSH_S``, when no message comes to do it; it and the take loop (another
  thread) reach the bag only under ``_lock``;
- the message info is taken with the message from a wait set of its own, in a worker thread
  (``vbench_recorder_rx``, a node no executor spins): rclpy 7.1's events executor crashes on
  callbacks that take the message info, and the single-threaded executor costs 2.6-4x the
  CPU per message, while one wait set that empties every ready queue costs about what the
  events executor does (``tests/bench/bench_recorder.py``). The status and flush timers stay
  on the events executor;
- published counts come from the publishers' own status (road node ``sent``, bench ``samples``);
  a free-running bench (the real one, or its stand-in: ``published_file`` says
  ``"free_running": true``) was publishing before the run and goes on after it, so its count
  is what its sample clock sent between the first and last sample received (the stamps);
  gaps in the sample clock are found from the stamps, on the four streams only: the event topics
  (``/vbench/estop``, the operator's ``/vbench/events``, no rate) are written and counted, never
  tracked, and the event log's transient_local QoS brings the events published before the
  recorder discovered their publisher;
- the outcome comes from the road node's final word (``published_file``), else its status;
- SIGINT or SIGTERM closes the bag cleanly with the run's outcome; after SIGKILL,
  ``vbench bag recover`` repairs it.

Exit code: 0 after a clean close, 2 for bad parameters or a bag that exists.
"""

from __future__ import annotations

import contextlib
import json
import socket
import sys
import threading
import time
from pathlib import Path
from typing import Any

import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from vbench_bag import cdr
from vbench_bag.msgdefs import starts_with_header
from vbench_bag.writer import FLUSH_S, BagWriter
from vbench_core import contract
from vbench_core.errors import VbenchError
from vbench_core.integrity import StampTracker, verdict
from vbench_ros import rostypes
from vbench_ros.priority import raise_node_priority
from vbench_ros.spinning import run_node

STREAMS = contract.STREAMS  # the four sample streams, setpoint first
ROAD_NODE, BENCH_NODE, SUPERVISOR = (
    contract.ROAD_NODE,
    contract.BENCH_NODE,
    contract.SUPERVISOR_NODE,
)
DRAIN_MAX = 1000  # messages taken from one queue before the others get their turn
FINAL_DRAIN_S = 5.0  # the longest the recorder keeps emptying its queues after the stop
TAKE_BATCH_S = 0.002  # pause between passes over the queues (s): they fill meanwhile
FLUSH_TICK_S = FLUSH_S / 4  # the flush timer's period (s): a chunk waits at most FLUSH_S + this
PUBLISHED_BY = {
    contract.ACTUATOR_SETPOINT.name: (ROAD_NODE, "sent"),
    contract.ACTUATOR_FEEDBACK.name: (BENCH_NODE, "samples"),
    contract.ACCELEROMETER.name: (BENCH_NODE, "samples"),
    contract.DISPLACEMENT.name: (BENCH_NODE, "samples"),
}


class RecorderNode(Node):
    """Records the contract topics; see the module docstring."""

    def __init__(self) -> None:
        super().__init__(contract.RECORDER_NODE)
        p = self.declare_parameters(
            "",
            [
                ("bag", ""),
                ("run_info_file", ""),
                ("fs_hz", contract.SAMPLE_RATE_HZ),
                ("published_file", ""),
                ("realtime_priority", False),
            ],
        )
        v = {param.name: param.value for param in p}
        if not v["bag"]:
            raise VbenchError("parameter 'bag' (the bag folder to create) is required")
        if v["realtime_priority"]:  # a paced run: a starved recorder loses what overflows
            raise_node_priority(self)  # its queues, beside nodes that have priority
        run_info: dict[str, str] = {"host": socket.gethostname()}
        if v["run_info_file"]:
            try:
                loaded = yaml.safe_load(Path(v["run_info_file"]).read_text())
            except (OSError, yaml.YAMLError) as exc:
                raise VbenchError(f"cannot read run info '{v['run_info_file']}': {exc}") from None
            run_info.update({str(k): str(x) for k, x in (loaded or {}).items()})
        run_info["recorder_start_ns"] = str(time.time_ns())
        self.published_file = Path(v["published_file"]) if v["published_file"] else None
        self.bag = BagWriter(Path(v["bag"]), contract.TOPICS, run_info)
        period = 1e9 / int(v["fs_hz"])  # sampletime.stamp_ns: exact to 1 ns at any rate
        self.trackers = {t.name: StampTracker(period) for t in STREAMS}
        self.node_status: dict[str, dict[str, str]] = {}
        self.node_level: dict[str, int] = {}
        self._lock = threading.Lock()
        self.rx = Node("vbench_recorder_rx")  # its subscriptions are taken by take_loop only
        self.worker: threading.Thread | None = None
        self.subs = {}
        self.handlers = {}
        for t in contract.TOPICS:
            self.subs[t.name] = self.rx.create_subscription(
                rostypes.msg_class(t),
                t.name,
                _never,
                rostypes.qos_profile(t.qos),
                raw=True,
            )
            self.handlers[t.name] = self._recorder_for(t.name)
        self.status_pub = self.create_publisher(
            DiagnosticArray,
            contract.STATUS_RECORDER.name,
            rostypes.qos_profile(contract.STATUS_QOS),
        )
        self.create_timer(1.0 / contract.STATUS_RECORDER.rate_hz, self.publish_status)
        self.create_timer(FLUSH_TICK_S, self.flush_bag)
        self.get_logger().info(f"recording {len(contract.TOPICS)} topics to {self.bag.folder}")

    def _recorder_for(self, topic: str):
        tracker = self.trackers.get(topic)
        t = next(x for x in contract.TOPICS if x.name == topic)
        header = starts_with_header(t.msg_type)
        is_status = contract.is_status(topic)

        def record(data: bytes, info: dict[str, int | None]) -> None:
            recv = info.get("received_timestamp") or time.time_ns()
            sent = info.get("source_timestamp") or recv
            with self._lock:
                self.bag.write(topic, data, recv, sent)
                stamp = cdr.header_stamp_ns(data) if header and tracker is not None else None
                if tracker is not None and stamp is not None:
                    tracker.add(stamp)
            if is_status:
                self._note_status(data)

        return record

    def take_loop(self, stop: threading.Event) -> None:
        """Until ``stop``: wait on every subscription and empty each ready queue (message and
        info). After ``stop``: empty them all, pass after pass, until a pass finds nothing (at
        most FINAL_DRAIN_S), so that nothing that arrived is left behind."""
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        subs = list(self.subs.items())
        ws = _rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, self.rx.context.handle)
        while not stop.is_set():
            with contextlib.ExitStack() as handles:
                ws.clear_entities()
                for _, sub in subs:
                    handles.enter_context(sub.handle)
                    ws.add_subscription(sub.handle)
                ws.wait(50_000_000)
                for i, (topic, sub) in enumerate(subs):
                    if ws.is_ready("subscription", i):
                        self._take(topic, sub)
            # let the queues fill a little: a wake per message cost a third of this process at
            # 3 kHz of samples; TAKE_BATCH_S is far inside every queue's depth and the leads
            time.sleep(TAKE_BATCH_S)
        deadline = time.monotonic() + FINAL_DRAIN_S
        while time.monotonic() < deadline:
            with contextlib.ExitStack() as handles:
                for _, sub in subs:
                    handles.enter_context(sub.handle)
                if sum(self._take(topic, sub) for topic, sub in subs) == 0:
                    return

    def _take(self, topic: str, sub: Any) -> int:
        """Take up to DRAIN_MAX messages of one subscription; returns how many."""
        for n in range(DRAIN_MAX):
            got = sub.handle.take_message(sub.msg_type, True)
            if got is None:
                return n
            self.handlers[topic](got[0], got[1])
        return DRAIN_MAX

    def destroy_node(self) -> None:
        """Destroy the receiving node too."""
        self.rx.destroy_node()
        super().destroy_node()

    def flush_bag(self) -> None:
        """Close the bag's open chunk when it is due (the timer: no message may be coming)."""
        with self._lock:
            self.bag.flush_if_due()

    def _note_status(self, data: bytes) -> None:
        try:
            arr = deserialize_message(data, DiagnosticArray)
        except Exception as exc:  # bytes from the network: one bad message never stops the run
            self.get_logger().warning(f"a status message does not deserialize: {exc}")
            return
        for st in arr.status:
            values = {kv.key: kv.value for kv in st.values}
            values["_message"] = st.message
            self.node_status[st.name] = values
            self.node_level[st.name] = max(
                self.node_level.get(st.name, 0),
                int.from_bytes(st.level, "little")
                if isinstance(st.level, bytes)
                else int(st.level),
            )

    def _final(self) -> dict:
        if self.published_file is not None and self.published_file.exists():
            return json.loads(self.published_file.read_text())  # the publishers' exit counts
        return {}

    def published(self) -> dict[str, int | None]:
        """What each stream's publisher says it sent (None when it never said)."""
        final = self._final()
        out: dict[str, int | None] = {}
        for topic, (node, key) in PUBLISHED_BY.items():
            if node == BENCH_NODE and final.get("free_running"):
                out[topic] = self.trackers[topic].span()
                continue
            val = final.get(node, {}).get(key) if final else None  # type: ignore[union-attr]
            if val is None and node not in final:
                # no exit count from the runner: the last status says (a run by hand); a node
                # the runner names without a count died before it could say: unknown
                val = self.node_status.get(node, {}).get(key)
            out[topic] = int(val) if val is not None else None
        return out

    def outcome(self) -> tuple[str, str]:
        """(outcome, reason) from the nodes' last status: tripped, stopped or completed."""
        sup = self.node_status.get(SUPERVISOR, {})
        road = dict(self.node_status.get(ROAD_NODE, {}))
        road.update(self._final().get(ROAD_NODE) or {})
        if sup.get("tripped"):
            return "tripped", sup["tripped"]
        if road.get("tripped"):
            return "tripped", road["tripped"]
        if road.get("stop_reason"):
            return "stopped", road["stop_reason"]
        if road.get("state") == "done":
            return "completed", ""
        return "stopped", "recording ended before the road finished"

    def close(self) -> dict[str, object]:
        """Close the bag with the outcome and the integrity report; returns the summary."""
        with self._lock:
            clean, problems = verdict(self.trackers, self.published())
            for node, vals in self.node_status.items():  # a driver that ran dry (contract)
                if int(vals.get("underruns", "0") or 0) > 0:
                    clean = False
                    problems.append(f"{node}: {vals['underruns']} setpoint underrun(s)")
            outcome, reason = self.outcome()
            if not clean:  # data lost is the first thing a reader must know, whatever ended it
                after = f" (the run {outcome}: {reason})" if outcome != "completed" else ""
                outcome, reason = "incomplete", "; ".join(problems) + after
            summary: dict[str, object] = {
                "outcome": outcome,
                "outcome_reason": reason,
                "clean": clean,
                "problems": problems,
                "published": self.published(),
                "topics": {k: t.as_dict() for k, t in self.trackers.items()},
                "counts": {k: s.count for k, s in self.bag.stats.items()},
            }
            self.bag.close(
                {
                    "outcome": outcome,
                    "outcome_reason": reason,
                    "integrity": json.dumps(summary),
                    "end_ns": str(time.time_ns()),
                }
            )
        return summary

    def publish_status(self) -> None:
        """Publish received counts and gaps."""
        with self._lock:
            counts = {t: self.trackers[t].count for t in self.trackers}
            gaps = sum(t.gaps for t in self.trackers.values())
        st = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=self.get_name(),
            message=f"recording {self.bag.folder.name}",
            hardware_id="recorder",
        )
        st.values = [KeyValue(key=f"received:{k}", value=str(v)) for k, v in counts.items()]
        st.values.append(KeyValue(key="gaps", value=str(gaps)))
        st.values += [
            KeyValue(key=f"publishers:{t.name}", value=str(self.subs[t.name].get_publisher_count()))
            for t in STREAMS
        ]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        self.status_pub.publish(arr)


def _never(_: bytes) -> None:
    """The callback of subscriptions that no executor spins (see take_loop)."""


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``vbench-recorder --ros-args -p bag:=bags/run1 -p run_info_file:=run.yaml``."""

    def finish(node: RecorderNode) -> int:
        if node.worker is not None:  # run_node waits 2 s; the final drain may need longer
            node.worker.join(timeout=FINAL_DRAIN_S + 5.0)
        print(contract.result_line(node.close()), flush=True)
        return 0

    def start(node: RecorderNode, stop: threading.Event) -> threading.Thread:
        node.worker = threading.Thread(target=node.take_loop, args=(stop,), daemon=True)
        node.worker.start()
        return node.worker

    return run_node(RecorderNode, contract.RECORDER_NODE, start=start, finish=finish, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
