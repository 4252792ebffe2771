"""``vbench bench check``: listen to a bench driver and check it against the contract.

Passive (nothing moves): a node in this process finds the publishers of the driver's streams
(``ACTUATOR_FEEDBACK``, ``ACCELEROMETER``, ``DISPLACEMENT``) on the ROS graph, subscribes raw for
``duration_s``, and hands what it saw to :mod:`vbench_core.conformance`. It never publishes.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from vbench_bag import cdr
from vbench_core import contract
from vbench_core.conformance import Check, Endpoint, Seen, check_stream
from vbench_ros import rostypes
from vbench_ros.middleware import init_rclpy

DRIVER_STREAMS = contract.BENCH_STREAMS


class _Listener:
    def __init__(self, topic: contract.Topic, cap: int) -> None:
        self.topic = topic
        self.n = 0
        self.stamps = np.zeros(cap, dtype=np.int64)
        self.arrival = np.zeros(cap, dtype=np.int64)
        self.frames: set[str] = set()
        self.names: set[tuple[str, ...]] = set()
        self.undecodable = 0
        self.imu = topic.msg_type.endswith("/Imu")

    def __call__(self, data: bytes) -> None:
        now = time.time_ns()
        try:
            if self.imu:
                stamp, frame, _ = cdr.decode_imu(data)
            else:
                m = cdr.decode_joint_state(data)
                stamp, frame = m.stamp_ns, m.frame_id
                self.names.add(tuple(m.name))
        except cdr.CdrError:
            self.undecodable += 1
            return
        if self.n < self.stamps.size:
            self.stamps[self.n], self.arrival[self.n] = stamp, now
            self.n += 1
        self.frames.add(frame)

    def seen(self) -> Seen:
        return Seen(
            self.stamps[: self.n].copy(), self.arrival[: self.n].copy(), self.frames, self.names
        )


def _policy(value: Any) -> str:
    return str(getattr(value, "name", value)).lower()


def _endpoints(node: Any, topic: str) -> dict[bytes, Endpoint]:
    """The topic's publishers on the graph now, by endpoint GID: one endpoint is one publisher
    whether or not its node's name has arrived yet (``_NODE_NAME_UNKNOWN_`` until it does)."""
    return {
        bytes(i.endpoint_gid): Endpoint(
            f"{i.node_namespace.rstrip('/')}/{i.node_name}",
            i.topic_type,
            _policy(i.qos_profile.reliability),
            _policy(i.qos_profile.durability),
        )
        for i in node.get_publishers_info_by_topic(topic)
    }


def check(
    duration_s: float = 3.0, discovery_s: float = 5.0, lead_s: float = contract.SETPOINT_LEAD_S
) -> list[Check]:
    """Discover, listen for ``duration_s`` (s) and check every driver stream."""
    import rclpy
    from rclpy.experimental import EventsExecutor

    init_rclpy()
    try:
        node = rclpy.create_node("vbench_bench_check")
        cap = int((duration_s + 1.0) * contract.SAMPLE_RATE_HZ * 2)
        listeners = {t.name: _Listener(t, cap) for t in DRIVER_STREAMS}
        ex = EventsExecutor()
        ex.add_node(node)
        stop = threading.Event()

        def spin() -> None:
            while not stop.is_set():
                ex.spin_once(timeout_sec=0.05)

        spinner = threading.Thread(target=spin, daemon=True)
        spinner.start()
        deadline = time.monotonic() + discovery_s
        while time.monotonic() < deadline and not all(
            node.get_publishers_info_by_topic(t.name) for t in DRIVER_STREAMS
        ):
            time.sleep(0.05)
        time.sleep(0.3)  # the rest of the graph (node names) settles
        endpoints = {t.name: _endpoints(node, t.name) for t in DRIVER_STREAMS}
        subs = []
        for t in DRIVER_STREAMS:
            if any(e.msg_type == t.msg_type for e in endpoints[t.name].values()):
                subs.append(
                    node.create_subscription(
                        rostypes.msg_class(t),
                        t.name,
                        listeners[t.name],
                        rostypes.qos_profile(t.qos),
                        raw=True,
                    )
                )
        t_end = time.monotonic() + duration_s + 0.5  # + the subscriptions' matching
        while time.monotonic() < t_end:
            time.sleep(0.05)
        # a publisher discovered while listening counts too; one whose node name arrived while
        # listening is the same publisher, now named (by GID: a loaded host once counted the
        # stand-in twice, named and unnamed, and refused to move it)
        for t in DRIVER_STREAMS:
            endpoints[t.name].update(_endpoints(node, t.name))
        stop.set()
        spinner.join(timeout=2.0)
        out: list[Check] = []
        for t in DRIVER_STREAMS:
            li = listeners[t.name]
            found = list(endpoints[t.name].values())
            out += check_stream(t, found, li.seen() if li.n else None, lead_s)
            if li.undecodable:
                out.append(
                    Check(
                        t.name,
                        "decode",
                        False,
                        li.undecodable,
                        "messages",
                        f"not a {t.msg_type} by its bytes",
                    )
                )
        node.destroy_node()
        return out
    finally:
        if rclpy.ok():
            rclpy.shutdown()
