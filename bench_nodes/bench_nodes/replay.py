"""ROS 2 replay node: republishes a bag's raw CDR messages with their recorded timing.

Wiring only; reading the bag window (:func:`vbench_bag.window.load_window`) and the pacing
clock (:class:`vbench_core.replay_pacing.Pacer`) are pure modules (no rclpy in them).

- one publisher per replayed channel, with the channel's type (its schema name) and its original
  QoS: the channel's ``offered_qos_profiles`` metadata, else the contract's QoS;
- the bytes are published as recorded (no deserialisation); the schedule is each message's
  recorded **log time** (receive time) relative to the window start, scaled by ``1 / rate`` and
  paced on ``time.monotonic`` with catch-up: a late message goes out at once, none is dropped;
- ``start_s`` / ``duration_s`` select a window relative to the bag's first message, ``topics`` a
  subset, ``loop`` repeats the window (each pass as long as the window) until SIGINT/SIGTERM;
- ``clock`` publishes rosgraph_msgs/Clock on ``/clock`` at ``clock_hz`` with the bag time;
- when stdin is a terminal, space (or ``p`` + Enter without cbreak) pauses and resumes; paused
  time does not count;
- ``wait_subscribers`` > 0: nothing is published before every replayed publisher has that many
  matched subscriptions (``wait_timeout_s``; /clock is not waited for).

Safety: ``/vbench/estop`` is only replayed when ``topics`` names it. A recorded e-stop replayed
onto a live bench would trip it (it is latched: every node that joins later sees it too), and a
recorded ``false`` could be taken for the operator's word. The event log, ``/vbench/events``,
likewise (``vbench_bag.window.NAMED_ONLY``): replayed presses would read as a live operator's,
and a recorder on the domain would write them into its bag. The other topics are the live contract
topics too. Setpoints are the exception: by default they go to ``contract.REPLAY_SETPOINT``,
where no actuator listens; ``to_actuator`` puts them on the live setpoint topic, and is refused
while any other node publishes the bench's feedback on the domain (that may be a real
actuator). Replay discovers on localhost only unless ``vbench replay --network``.

The window's messages are held in memory (about the uncompressed size of the window), so the
publishing loop never stalls on decompression. Prints one JSON line at the end:
``{"published": {topic: n}, "duration_s": ...}`` (duration excludes paused time).

Exit code: 0 after the last message (or when stopped by a signal: ``"stopped": true``), 2 for bad
parameters, a bad bag or subscribers that never came.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import os
import select
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from builtin_interfaces.msg import Time
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from vbench_bag.window import load_window
from vbench_core import contract
from vbench_core.errors import VbenchError
from vbench_core.replay_pacing import Lateness, Pacer
from vbench_ros import rostypes
from vbench_ros.spinning import run_node

CLOCK_TOPIC = "/clock"
DISCOVERY_SETTLE_S = 0.2  # after the matches: let discovery finish in both directions
ACK_TIMEOUT_S = 10.0
MAX_SLEEP_S = 0.05  # longest sleep between checks of stop and pause


class PauseKeys:
    """Toggles a :class:`Pacer` from the terminal: space or ``p`` in cbreak mode, else ``p`` +
    Enter. Does nothing unless stdin is a TTY; :meth:`close` restores the terminal."""

    def __init__(self, pacer: Pacer, stop: threading.Event) -> None:
        self.pacer, self.stop = pacer, stop
        self._saved: list[Any] | None = None
        self._thread: threading.Thread | None = None
        self._fd = sys.stdin.fileno() if sys.stdin is not None and sys.stdin.isatty() else -1

    def open(self) -> None:
        """Start listening (cbreak mode if the terminal allows it)."""
        if self._fd < 0:
            return
        import termios
        import tty

        hint = "space"
        try:
            self._saved = termios.tcgetattr(self._fd)
            tty.setcbreak(self._fd)
        except (termios.error, OSError):
            self._saved, hint = None, "p + Enter"
        print(f"vbench replay: {hint} pauses and resumes", file=sys.stderr)
        self._thread = threading.Thread(target=self._listen, daemon=True)
        self._thread.start()

    def _listen(self) -> None:
        while not self.stop.is_set():
            ready, _, _ = select.select([self._fd], [], [], MAX_SLEEP_S)
            if not ready:
                continue
            text = os.read(self._fd, 1 if self._saved is not None else 64).decode(errors="ignore")
            if not text:
                return  # end of input
            if (" " in text or "p" in text.lower()) and self.pacer.started:
                paused = self.pacer.toggle(time.monotonic_ns())
                print(f"vbench replay: {'paused' if paused else 'resumed'}", file=sys.stderr)

    def close(self) -> None:
        """Restore the terminal."""
        if self._saved is not None:
            import termios

            with contextlib.suppress(termios.error, OSError):
                termios.tcsetattr(self._fd, termios.TCSADRAIN, self._saved)
            self._saved = None


def _msg_class(msg_type: str) -> Any:
    pkg, sub, name = msg_type.split("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.{sub}"), name)
    except (ImportError, AttributeError):
        raise VbenchError(f"message type {msg_type} is not installed") from None


class ReplayNode(Node):
    """Republishes a bag window; see the module docstring."""

    def __init__(self) -> None:
        super().__init__("vbench_replay")
        p = self.declare_parameters(
            "",
            [
                ("bag", ""),
                ("rate", 1.0),
                ("loop", False),
                ("topics", Parameter.Type.STRING_ARRAY),  # unset: all but the e-stop and events
                ("start_s", 0.0),
                ("duration_s", 0.0),  # 0: to the end of the bag
                ("clock", False),
                ("clock_hz", 100.0),
                ("wait_subscribers", 0),
                ("wait_timeout_s", 30.0),
                ("pause_keys", True),
                ("to_actuator", False),
                ("bench_discovery_s", 3.0),
            ],
        )
        v = {param.name: param.value for param in p}
        if not v["bag"]:
            raise VbenchError("parameter 'bag' (the bag folder or .mcap to replay) is required")
        self.rate = float(v["rate"])
        for key in ("rate", "clock_hz"):
            if not float(v[key]) > 0.0:
                raise VbenchError(f"{key} must be > 0, got {v[key]!r}")
        if int(v["wait_subscribers"]) < 0:
            raise VbenchError(f"wait_subscribers must be >= 0, got {v['wait_subscribers']}")
        self.loop = bool(v["loop"])
        self.wait_subscribers = int(v["wait_subscribers"])
        self.wait_timeout_s = float(v["wait_timeout_s"])
        self.pause_keys = bool(v["pause_keys"])
        self.window = load_window(Path(v["bag"]), v["topics"], v["start_s"], v["duration_s"])
        self.to_actuator = bool(v["to_actuator"])
        self.bench_seen: str | None = None
        if self.to_actuator:
            self._refuse_if_a_bench_listens(float(v["bench_discovery_s"]))
            self.create_timer(0.5, self._watch_for_a_bench)  # and stop if one appears later
        self.out_names = [replay_topic(c.name, self.to_actuator) for c in self.window.channels]
        self.pubs = [
            self.create_publisher(_msg_class(c.msg_type), name, rostypes.qos_profile(c.qos))
            for c, name in zip(self.window.channels, self.out_names, strict=True)
        ]
        self.counts = [0] * len(self.pubs)
        self.pacer = Pacer(self.rate)
        self.passes = 0
        self.lateness = Lateness()
        self.stopped = False
        self.exit_code = 0
        self.played_s = 0.0
        self.clock_pub = None
        if v["clock"]:
            # as rosbag2's player (rclcpp::ClockQoS) and rclpy's time source expect it
            self.clock_pub = self.create_publisher(
                Clock, CLOCK_TOPIC, QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
            )
            self.create_timer(1.0 / float(v["clock_hz"]), self.publish_clock)
        w = self.window
        self.get_logger().info(
            f"{len(w.data)} messages on {len(w.channels)} topics, {w.period_ns * 1e-9:.3f} s of "
            f"bag time at rate {self.rate:g}{' (loop)' if self.loop else ''}"
        )

    def _bench_nodes(self) -> list[str]:
        """Other nodes publishing ``ACTUATOR_FEEDBACK`` (a bench, maybe a real actuator)."""
        infos = self.get_publishers_info_by_topic(contract.ACTUATOR_FEEDBACK.name)
        me = f"{self.get_namespace().rstrip('/')}/{self.get_name()}"
        return sorted({f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos} - {me})

    def _watch_for_a_bench(self) -> None:
        nodes = self._bench_nodes()
        if nodes and self.bench_seen is None:
            self.bench_seen = ", ".join(nodes)

    def _refuse_if_a_bench_listens(self, discovery_s: float) -> None:
        """Raise when another node publishes ``ACTUATOR_FEEDBACK`` (after ``discovery_s``)."""
        deadline = time.monotonic() + discovery_s  # the graph fills in with discovery
        nodes: list[str] = []
        while time.monotonic() < deadline and not nodes:
            time.sleep(0.1)
            nodes = self._bench_nodes()
        named = time.monotonic() + 1.0  # a node's name arrives a little after its endpoint
        while any("_NODE_NAME_UNKNOWN_" in n for n in nodes) and time.monotonic() < named:
            time.sleep(0.1)
            nodes = self._bench_nodes()
        if nodes:
            raise VbenchError(
                f"refusing --to-actuator: {', '.join(nodes)} publishes "
                f"{contract.ACTUATOR_FEEDBACK.name} on ROS domain "
                f"{os.environ.get('ROS_DOMAIN_ID') or '0'} (it may be a real actuator)"
            )

    def publish_clock(self) -> None:
        """Publish the bag time reached (frozen while paused) on /clock."""
        if self.clock_pub is None or not self.pacer.started:
            return
        offset = min(self.pacer.bag_offset_ns(time.monotonic_ns()), self.window.period_ns)
        sec, nsec = divmod(self.window.start_ns + max(0, offset), 1_000_000_000)
        self.clock_pub.publish(Clock(clock=Time(sec=sec, nanosec=nsec)))

    def wait_for_subscribers(self, stop: threading.Event) -> bool:
        """Block until every replayed publisher has ``wait_subscribers`` matches (or timeout)."""
        if self.wait_subscribers == 0:
            return True
        deadline = time.monotonic() + self.wait_timeout_s
        while min(pub.get_subscription_count() for pub in self.pubs) < self.wait_subscribers:
            if time.monotonic() > deadline or stop.is_set():
                return False
            time.sleep(0.01)
        time.sleep(DISCOVERY_SETTLE_S)
        return True

    def _wait_due(self, offset_ns: int, stop: threading.Event) -> bool:
        """Sleep until ``offset_ns`` is due (catch-up: returns at once when late); False when
        stopped."""
        while not stop.is_set():
            if not self.pacer.wait_running(MAX_SLEEP_S):
                continue  # paused
            late = time.monotonic_ns() - self.pacer.deadline_ns(offset_ns)
            if late >= 0:
                self.lateness.add(late)
                return True
            time.sleep(min(-late * 1e-9, MAX_SLEEP_S))
        return False

    def play(self, stop: threading.Event) -> None:
        """Publish every pass of the window on the recorded schedule (the worker thread)."""
        w = self.window
        keys = PauseKeys(self.pacer, stop) if self.pause_keys else None
        try:
            if not self.wait_for_subscribers(stop):
                self.stopped = stop.is_set()
                if not self.stopped:
                    short = [
                        c.name
                        for c, pub in zip(self.window.channels, self.pubs, strict=True)
                        if pub.get_subscription_count() < self.wait_subscribers
                    ]
                    print(
                        f"vbench: error: fewer than {self.wait_subscribers} subscriber(s) on "
                        f"{', '.join(short)} after {self.wait_timeout_s:g} s",
                        file=sys.stderr,
                    )
                    self.exit_code = 2
                return
            if keys is not None:
                keys.open()
            self.pacer.start(time.monotonic_ns())
            while not self.stopped:
                for offset, ch, data in zip(w.offsets_ns, w.channel, w.data, strict=True):
                    if not self._wait_due(offset, stop):
                        self.stopped = True
                        break
                    if self.bench_seen is not None:  # --to-actuator, and a bench appeared
                        print(
                            f"vbench: error: replay stopped: {self.bench_seen} publishes "
                            f"{contract.ACTUATOR_FEEDBACK.name} (it may be a real actuator)",
                            file=sys.stderr,
                        )
                        self.exit_code, self.stopped = 2, True
                        break
                    self.pubs[ch].publish(data)  # raw CDR bytes
                    self.counts[ch] += 1
                else:
                    self.passes += 1
                    if not self.loop:
                        break
                    self.pacer.rebase(w.period_ns)
            self.played_s = self.pacer.total_played_ns(time.monotonic_ns()) * 1e-9
            self._wait_acked(stop)
        finally:
            if keys is not None:
                keys.close()
            stop.set()

    def _wait_acked(self, stop: threading.Event) -> None:
        """Let reliable subscribers receive everything (bounded; a signal cuts it short)."""
        deadline = time.monotonic() + ACK_TIMEOUT_S
        for pub in self.pubs:
            while not stop.is_set() and time.monotonic() < deadline:
                if pub.wait_for_all_acked(Duration(seconds=0.2)):
                    break

    def summary(self) -> dict[str, Any]:
        """What was published: per topic counts, played time (s, pauses excluded), and more."""
        return {
            "published": dict(zip(self.out_names, self.counts, strict=True)),
            "duration_s": round(self.played_s, 6),
            "rate": self.rate,
            "passes": self.passes,
            "late_p99_ms": round(self.lateness.quantile_ms(0.99), 3),
            "late_max_ms": round(self.lateness.max_ns * 1e-6, 3),
            "stopped": self.stopped,
        }


def replay_topic(name: str, to_actuator: bool) -> str:
    """The topic a recorded channel is republished on: setpoints go to the replay namespace
    unless ``to_actuator``."""
    if name == contract.ACTUATOR_SETPOINT.name and not to_actuator:
        return contract.REPLAY_SETPOINT
    return name


def ros_argv(
    bag: Path,
    *,
    rate: float = 1.0,
    loop: bool = False,
    topics: Sequence[str] | None = None,
    start_s: float = 0.0,
    duration_s: float | None = None,
    clock: bool = False,
    wait_subscribers: int = 0,
    wait_timeout_s: float = 30.0,
    to_actuator: bool = False,
) -> list[str]:
    """The node's command line for these settings (``vbench replay`` uses it)."""
    values: dict[str, Any] = {
        "bag": str(bag),
        "rate": float(rate),
        "loop": loop,
        "start_s": float(start_s),
        "duration_s": 0.0 if duration_s is None else float(duration_s),
        "clock": clock,
        "wait_subscribers": int(wait_subscribers),
        "wait_timeout_s": float(wait_timeout_s),
        "to_actuator": to_actuator,
    }
    if topics:
        values["topics"] = list(topics)
    args = ["vbench-replay", "--ros-args"]
    for k, x in values.items():
        args += ["-p", f"{k}:={json.dumps(x)}"]  # JSON is YAML: a path stays a string
    return args


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``vbench-replay --ros-args -p bag:=bags/run1 -p rate:=2.0``."""

    def start(node: ReplayNode, stop: threading.Event) -> threading.Thread:
        worker = threading.Thread(target=node.play, args=(stop,), daemon=True)
        worker.start()
        return worker

    def finish(node: ReplayNode) -> int:
        if node.exit_code == 0:
            print(contract.result_line(node.summary()), flush=True)
        return node.exit_code

    return run_node(ReplayNode, "vbench_replay", start=start, finish=finish, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
