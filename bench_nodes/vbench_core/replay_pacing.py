"""Replay pacing: bag offsets to monotonic deadlines, with pause, and how late messages went.

Pure (``threading`` and integers only, no rclpy); the replay node (``bench_nodes.replay``)
drives it from its publishing thread and the terminal's pause key.
"""

from __future__ import annotations

import threading


class Pacer:
    """Maps bag offsets (ns) to ``time.monotonic_ns`` deadlines: scaled by ``1 / rate`` and
    shifted by the time spent paused. Thread-safe."""

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self._lock = threading.Lock()
        self._origin_ns: int | None = None
        self._rebased_ns = 0  # monotonic time of the passes before this one
        self._paused_ns = 0
        self._paused_at: int | None = None
        self._running = threading.Event()
        self._running.set()

    @property
    def started(self) -> bool:
        """Whether :meth:`start` was called."""
        return self._origin_ns is not None

    @property
    def paused(self) -> bool:
        """Whether the replay is paused."""
        return self._paused_at is not None

    def start(self, now_ns: int) -> None:
        """Offset 0 is due at ``now_ns``."""
        with self._lock:
            self._origin_ns, self._paused_ns, self._rebased_ns = now_ns, 0, 0

    def rebase(self, offset_ns: int) -> None:
        """Start the next pass: what was due at ``offset_ns`` is now due at offset 0."""
        with self._lock:
            assert self._origin_ns is not None
            self._origin_ns += round(offset_ns / self.rate)
            self._rebased_ns += round(offset_ns / self.rate)

    def deadline_ns(self, offset_ns: int) -> int:
        """When the message at ``offset_ns`` is due (monotonic ns; meaningless while paused)."""
        with self._lock:
            assert self._origin_ns is not None
            return self._origin_ns + round(offset_ns / self.rate) + self._paused_ns

    def toggle(self, now_ns: int) -> bool:
        """Pause or resume; returns whether it is now paused."""
        with self._lock:
            if self._paused_at is None:
                self._paused_at = now_ns
                self._running.clear()
                return True
            self._paused_ns += now_ns - self._paused_at
            self._paused_at = None
            self._running.set()
            return False

    def wait_running(self, timeout_s: float) -> bool:
        """Block while paused (at most ``timeout_s``); returns whether it is running."""
        return self._running.wait(timeout_s)

    def played_ns(self, now_ns: int) -> int:
        """Monotonic time played in this pass, paused time excluded (ns)."""
        with self._lock:
            if self._origin_ns is None:
                return 0
            until = self._paused_at if self._paused_at is not None else now_ns
            return until - self._origin_ns - self._paused_ns

    def total_played_ns(self, now_ns: int) -> int:
        """Monotonic time played in every pass, paused time excluded (ns)."""
        return self.played_ns(now_ns) + self._rebased_ns

    def bag_offset_ns(self, now_ns: int) -> int:
        """The bag time reached, as an offset into the current pass (ns)."""
        return round(self.played_ns(now_ns) * self.rate)


class Lateness:
    """How late the messages went out (ns after their deadline): a histogram in 0.1 ms bins,
    the last bin holding 1 s and more, so its memory does not grow with a looping replay."""

    BIN_NS = 100_000
    N_BINS = 10_001

    def __init__(self) -> None:
        self.bins = [0] * self.N_BINS
        self.max_ns = 0

    def add(self, late_ns: int) -> None:
        """Count one message published ``late_ns`` after its deadline."""
        self.bins[min(late_ns // self.BIN_NS, self.N_BINS - 1)] += 1
        self.max_ns = max(self.max_ns, late_ns)

    def quantile_ms(self, q: float) -> float:
        """The q-quantile (0..1) of the lateness, to the bin's upper edge (ms)."""
        total = sum(self.bins)
        need, seen = q * total, 0
        for i, n in enumerate(self.bins):
            seen += n
            if n and seen >= need:
                return min((i + 1) * self.BIN_NS, self.max_ns) * 1e-6
        return 0.0
