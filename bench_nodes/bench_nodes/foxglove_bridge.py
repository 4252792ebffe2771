"""ROS 2 → Foxglove WebSocket bridge for a live run (``vbench run --foxglove``): wiring only.

Serves every topic of ``contract.TOPICS`` over the Foxglove WebSocket protocol (foxglove-sdk's
server) on ``host:port`` (default ``127.0.0.1:8765``: localhost only). Each topic is one
channel, ``cdr``-encoded, with its ``ros2msg`` schema exactly as the bags carry it
(:func:`vbench_bag.msgdefs.schema_text`), so Foxglove decodes it as it decodes a bag.

- a topic is subscribed to, raw (serialized) and with the contract's QoS
  (:mod:`vbench_ros.rostypes`), from the first time a client subscribes to its channel (a
  ``WATCH_S`` timer looks): an unwatched bridge has no ROS reader, so it costs the run nothing
  (readers from the start, each callback returning at once, cost an accelerated run about a
  sixth of its pace on a loaded 2-core machine: docs/analysis.md). The subscription then
  stays; a message that comes while no client watches costs one check (``has_sinks``). A
  transient-local topic (``/vbench/estop``) brings its latched message with the subscription;
- each message's CDR bytes go to its channel as received, never decoded or re-encoded; log
  time = the header stamp (the sample clock, ns; :func:`vbench_bag.cdr.header_stamp_ns`) for
  the types that start with a ``std_msgs/Header``, else the receive time (ns since epoch);
- it publishes nothing on ROS (the supervisor's authority checks keep holding).

Exit code: 0, or 2 when the server cannot listen (the port is taken, the address is not this
machine's). Results (last stdout line, ``contract.result_line``): ``address`` and, per topic,
``received`` and ``forwarded`` (logged while a client was subscribed) message counts.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

from rclpy.node import Node

from vbench_bag import cdr, msgdefs
from vbench_core import contract
from vbench_core.errors import VbenchError
from vbench_ros import rostypes
from vbench_ros.spinning import run_node

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
WATCH_S = 0.1
"""How often (s) the bridge looks for channels a client has newly subscribed to."""


class FoxgloveBridge(Node):
    """See the module docstring."""

    def __init__(self) -> None:
        super().__init__("vbench_foxglove_bridge")
        p = self.declare_parameters("", [("host", DEFAULT_HOST), ("port", DEFAULT_PORT)])
        host, port = str(p[0].value), int(p[1].value)
        self.address = f"{host}:{port}"
        # foxglove-sdk is optional for the other nodes: imported only by the bridge
        import foxglove

        self.received = {t.name: 0 for t in contract.TOPICS}
        self.forwarded = dict(self.received)
        # every channel before the server: foxglove-sdk 0.30 advertises a channel being added
        # before it knows it, and refuses a client that subscribes at once ("unknown channel":
        # that topic is never sent to it)
        self.channels = {
            t.name: foxglove.Channel(
                t.name,
                schema=foxglove.Schema(
                    name=t.ros_type,
                    encoding="ros2msg",
                    data=msgdefs.schema_text(t.ros_type).encode(),
                ),
                message_encoding="cdr",
            )
            for t in contract.TOPICS
        }
        try:  # then the server (a port that is taken ends the bridge here)
            self.server = foxglove.start_server(name="vbench", host=host, port=port)
        except RuntimeError as exc:  # foxglove-sdk's FoxgloveError
            raise VbenchError(f"cannot serve Foxglove on {self.address}: {exc}") from None
        self.subscribed: set[str] = set()
        # rclpy entities are made on the executor's thread: a timer, not the SDK's callbacks
        self.create_timer(WATCH_S, self.follow_clients)
        self.get_logger().info(f"serving {len(contract.TOPICS)} topics on ws://{self.address}")

    def follow_clients(self) -> None:
        """Subscribe to every topic whose channel a client watches and that has no reader yet."""
        for t in contract.TOPICS:
            channel = self.channels[t.name]
            if t.name in self.subscribed or not channel.has_sinks():
                continue
            self.create_subscription(
                rostypes.msg_class(t),
                t.name,
                self._forwarder(t, channel),
                rostypes.qos_profile(t.qos),
                raw=True,
            )
            self.subscribed.add(t.name)

    def _forwarder(self, topic: contract.Topic, channel: Any) -> Callable[[bytes], None]:
        """The callback of one topic: its bytes to ``channel``, stamped (see the module)."""
        name = topic.name
        header = msgdefs.starts_with_header(topic.msg_type)
        received, forwarded = self.received, self.forwarded

        def forward(data: bytes) -> None:
            received[name] += 1
            if not channel.has_sinks():  # no client watches this topic
                return
            stamp = cdr.header_stamp_ns(data) if header else None
            channel.log(data, log_time=time.time_ns() if stamp is None else stamp)
            forwarded[name] += 1

        return forward


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``vbench-foxglove-bridge --ros-args -p port:=8765``."""

    def finish(node: FoxgloveBridge) -> int:
        node.server.stop()
        result = {"address": node.address, "received": node.received, "forwarded": node.forwarded}
        print(contract.result_line(result), flush=True)
        return 0

    return run_node(FoxgloveBridge, "vbench_foxglove_bridge", finish=finish, argv=argv)


if __name__ == "__main__":
    sys.exit(main())
