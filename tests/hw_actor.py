"""A test actor in its own process: waits for the road, then does one thing to a running bench.

Usage: python tests/hw_actor.py --after K --out f.json ACTION
  It acts once the road node's own status reports sample K or later (the road's progress, 10
  statuses a second). A count of the setpoint callbacks this process has handled lags on a
  loaded machine (a CI run saw the actor act only after the whole road had been played), and a
  wall-clock delay from the first setpoint it saw moves with a late match: neither is used.
  ACTION: ``stop PID SECONDS`` (SIGSTOP, then SIGCONT after SECONDS), ``kill PID``
  (SIGKILL), ``rogue SECONDS [zero]`` (publish neutral setpoints at 100 Hz as node
  ``rogue_commander``, stamped with this host's wall clock, kept 2 ns off the road's clock, or
  with ``zero`` left unset: 0 s, 0 ns, as from a driver that never fills its header), ``estop``
  (latch /vbench/estop true).
It writes ``{"action_ns": wall-clock ns when it acted, "sample": the road's sample then,
"state": the road's state then, "total": its total samples}`` to --out.
Plain rclpy, deliberately not vbench code but for the contract's names.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import time
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.experimental import EventsExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool

from vbench_core import contract

SETPOINT = contract.ACTUATOR_SETPOINT.name


# the road's sample period (ns): its stamps are its origin + k periods, exactly
PERIOD_NS = 10**9 // contract.SAMPLE_RATE_HZ
# a wall-clock stamp this close to one of the road's (ns, modulo the period) is moved off it
CLEAR_NS = 2


def _road_phase(node: Any, ex: Any, timeout_s: float = 10.0) -> int | None:
    """The road's stamp phase (ns modulo ``PERIOD_NS``), from its next setpoint."""
    seen: list[int] = []

    def on_setpoint(m: JointState) -> None:
        seen.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)

    sub = node.create_subscription(JointState, SETPOINT, on_setpoint, 10)
    end = time.monotonic() + timeout_s
    while not seen and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    node.destroy_subscription(sub)
    return seen[0] % PERIOD_NS if seen else None


def _off_the_road_clock(stamp_ns: int, phase: int | None) -> int:
    """``stamp_ns`` moved by ``2 CLEAR_NS`` when it lies within ``CLEAR_NS`` of a road stamp.

    A wall-clock stamp is foreign to the road's clock, and the test counts every rogue setpoint
    as a finding. One that fell within the grid's 1 ns tolerance of a road stamp in an empty slot
    (after the trip) would be placed as the road's own: about 3e-6 of stamps, a flaky test."""
    if phase is None:
        return stamp_ns
    r = (stamp_ns - phase) % PERIOD_NS
    near = r <= CLEAR_NS or r >= PERIOD_NS - CLEAR_NS
    return stamp_ns + 2 * CLEAR_NS if near else stamp_ns


def _rogue(node: Any, ex: Any, qos: QoSProfile, seconds: float, zero: bool) -> int:
    """Publish neutral setpoints at 100 Hz as node ``rogue_commander`` for ``seconds`` (with
    unset stamps when ``zero``, else with wall-clock stamps kept off the road's own clock);
    returns when it started (wall clock, ns)."""
    phase = None if zero else _road_phase(node, ex)
    pub = node.create_publisher(JointState, SETPOINT, qos)
    act_ns = time.time_ns()
    end = nxt = time.monotonic()
    end += seconds
    while time.monotonic() < end:
        while time.monotonic() < nxt:  # 100 Hz: spin_once returns at the next setpoint
            ex.spin_once(timeout_sec=max(0.0, nxt - time.monotonic()))
        nxt += 0.01
        m = JointState()
        if not zero:
            stamp = _off_the_road_clock(time.time_ns(), phase)
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp, 10**9)
        m.header.frame_id, m.name = "actuator", ["actuator"]
        m.position, m.velocity = [0.0], [0.0]
        pub.publish(m)
    return act_ns


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--after", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("action", nargs="+")
    a = ap.parse_args()
    rclpy.init()
    node = rclpy.create_node("rogue_commander" if a.action[0] == "rogue" else "vbench_test_actor")
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=10_000,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
    latched = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    road = {"sample": -1, "state": "", "total": -1}

    def on_status(m: DiagnosticArray) -> None:
        for st in m.status:
            if st.name == contract.ROAD_NODE:
                kv = {v.key: v.value for v in st.values}
                road.update(
                    sample=int(kv["sample"]), state=kv["state"], total=int(kv["total_samples"])
                )

    node.create_subscription(DiagnosticArray, contract.STATUS_ROAD.name, on_status, 50)
    estop = None
    if a.action[0] == "estop":
        estop = node.create_publisher(Bool, contract.ESTOP.name, latched)
    ex = EventsExecutor()
    ex.add_node(node)
    t0 = time.monotonic()
    while road["sample"] < a.after and time.monotonic() - t0 < a.timeout:
        ex.spin_once(timeout_sec=0.01)
    act_ns = time.time_ns()
    kind = a.action[0]
    if kind == "stop":
        os.kill(int(a.action[1]), signal.SIGSTOP)
        time.sleep(float(a.action[2]))
        os.kill(int(a.action[1]), signal.SIGCONT)
    elif kind == "kill":
        os.kill(int(a.action[1]), signal.SIGKILL)
    elif kind == "estop" and estop is not None:
        estop.publish(Bool(data=True))
        time.sleep(1.0)
    elif kind == "rogue":
        act_ns = _rogue(node, ex, qos, float(a.action[1]), zero=a.action[2:] == ["zero"])
    with open(a.out, "w") as fh:
        json.dump({"action_ns": act_ns, **road}, fh)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
