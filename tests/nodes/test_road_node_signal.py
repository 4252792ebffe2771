"""The road node's SIGINT/SIGTERM handler takes no lock: it runs on the main thread, which plays
the road and holds ``_lock`` for every sample it takes from the player. A handler that took it
hung the node for good when a signal arrived inside that window (a CI run: the road never
tapered out). Checked on the handler itself, called while the lock is held, in a thread that
must finish; then the next sample takes the stop."""

from __future__ import annotations

import signal
import threading
from types import SimpleNamespace

from bench_nodes.road_node import RoadNode


class _Player:
    def __init__(self) -> None:
        self.stops: list[str] = []

    def request_stop(self, reason: str, emergency: bool = False) -> None:
        self.stops.append(reason)

    def next(self) -> None:
        return None


def test_the_handler_returns_while_the_play_lock_is_held_and_the_next_sample_stops() -> None:
    node = SimpleNamespace(_lock=threading.Lock(), signalled="", player=_Player())
    node.guard = SimpleNamespace(prev_m=0.0)
    node._settling = []
    with node._lock:  # the main thread inside _send_next when the signal comes
        t = threading.Thread(target=RoadNode.on_signal, args=(node, signal.SIGTERM, None))
        t.start()
        t.join(timeout=5.0)
        assert not t.is_alive(), "the handler waited for the play lock"
    assert node.signalled == "SIGTERM" and node.player.stops == []
    assert RoadNode._send_next(node) is False  # the player's next sample: the stop, then done
    assert node.player.stops == ["signal SIGTERM"] and node.signalled == ""
