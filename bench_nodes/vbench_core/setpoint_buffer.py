"""What a bench driver does with the setpoint stream: buffer, play each by its stamp, taper.

Pure Python, no ROS: the reference implementation of the driver side of the contract
(``contract.SETPOINT_LEAD_S``), used by the free-running simulated bench and tested alone.

A road node stamps every setpoint with its *play time* on the bench's sample clock, a lead
ahead of it, the way commercial motion controllers and ros2_control's trajectory interfaces
take commands ahead of time: a publisher that stalls for less than the lead loses nothing. The
driver calls :meth:`SetpointBuffer.push` for each setpoint received and :meth:`SetpointBuffer.tick`
once per sample of its own clock with that sample's stamp; ``tick`` returns the command to
apply. States:

- ``idle``: nothing to play; the command is neutral (0 m, 0 m/s). A stream must start at
  neutral, within ``START_TOLERANCE_M`` (every vbench ramp-in does): a first setpoint anywhere
  else (say, a stream joined halfway) is dropped, so the actuator never jumps to it.
- ``playing``: each tick plays the setpoint stamped for it (nearest within half a period).
  A stream that ends on neutral (every vbench road and taper does) goes back to ``idle``, and
  from ``idle`` only a sample at neutral starts playback again, whatever was queued: the
  actuator never jumps from rest to a setpoint.
- ``taper``: an *underrun* (no setpoint for this tick while the last one played was not
  neutral) or a :meth:`trip` (the e-stop) tapers from the last command, value and slope
  (``playback.stop_taper``: C1, no step), to neutral over ``taper_s``. Setpoints that arrive
  meanwhile are dropped: a burst after a stall must never reach the actuator.
- ``latched``: neutral after a taper, until a setpoint at neutral arrives (the first samples of
  a new run's ramp-in); the rest of a stalled stream never resumes.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Literal

from vbench_core import sampletime
from vbench_core.errors import ConfigError
from vbench_core.playback import stop_taper

BufferState = Literal["idle", "playing", "taper", "latched"]
START_TOLERANCE_M = 1e-4
START_TOLERANCE_MPS = 1e-2
"""A stream may start (or restart after a taper) at a setpoint this close to neutral (m, m/s):
a raised-cosine ramp-in stays within it for its first tens of milliseconds, so a stream whose
first few samples came late still starts, with a step no actuator notices."""


def near_neutral(w_m: float, wd_mps: float) -> bool:
    """Whether a setpoint may start a stream (see ``START_TOLERANCE_M``)."""
    return abs(w_m) <= START_TOLERANCE_M and abs(wd_mps) <= START_TOLERANCE_MPS


@dataclass
class BufferCounts:
    """What happened to the setpoints (counts of samples)."""

    received: int = 0
    played: int = 0
    late: int = 0  # arrived after their play time (or superseded at a tick): not played
    early: int = 0  # stamped further ahead than ``max_lead_s``: refused
    disorder: int = 0  # stamp not after the previous one: refused
    dropped: int = 0  # arrived while tapering or latched
    underruns: int = 0


@dataclass
class SetpointBuffer:
    """Setpoints by play stamp (ns) on the driver's sample clock; see the module docstring.

    Args:
        fs_hz: the driver's sample rate (Hz).
        taper_s: length of the underrun / e-stop taper to neutral (s).
        max_lead_s: setpoints stamped further ahead than this are refused (s).
    """

    fs_hz: int
    taper_s: float = 0.5
    max_lead_s: float = 10.0
    state: BufferState = "idle"
    counts: BufferCounts = field(default_factory=BufferCounts)
    reason: str = ""
    taper_start_ns: int | None = None  # stamp of the first taper sample
    _q: deque[tuple[int, float, float]] = field(default_factory=deque)
    _last: tuple[float, float] = (0.0, 0.0)
    _last_push_ns: int | None = None
    _taper: tuple[int, float, float] = (0, 0.0, 0.0)  # first tick, w0 (m), wd0 (m/s)

    def __post_init__(self) -> None:
        if self.fs_hz <= 0:
            raise ConfigError(f"setpoint buffer: fs_hz must be > 0, got {self.fs_hz}")
        if not (math.isfinite(self.taper_s) and 0.0 < self.taper_s <= 10.0):
            raise ConfigError(f"setpoint buffer: taper_s must be in (0, 10] s, got {self.taper_s}")
        self.period_ns = sampletime.period_ns(self.fs_hz)
        self.n_taper = max(1, round(self.taper_s * self.fs_hz))

    def push(self, stamp_ns: int, w_m: float, wd_mps: float, now_ns: int) -> None:
        """Accept one received setpoint (play stamp, position m, velocity m/s); ``now_ns`` is
        the stamp of the driver's current sample (to refuse far-future stamps)."""
        c = self.counts
        c.received += 1
        if self.state in ("taper", "latched"):
            if self.state == "taper" or not near_neutral(w_m, wd_mps):
                c.dropped += 1
                return
            self.state, self.reason = "idle", ""  # a new stream that starts at rest re-arms
            self._q.clear()
            self._last_push_ns = None
        if self.state == "idle" and not self._q and not near_neutral(w_m, wd_mps):
            c.dropped += 1  # a stream starts at neutral, or not at all
            return
        if self._last_push_ns is not None and stamp_ns <= self._last_push_ns:
            c.disorder += 1
            return
        if stamp_ns - now_ns > self.max_lead_s * 1e9:
            c.early += 1
            return
        self._last_push_ns = stamp_ns
        self._q.append((stamp_ns, w_m, wd_mps))

    def tick(self, stamp_ns: int) -> tuple[float, float]:
        """The command (m, m/s) to apply at this sample of the driver's clock."""
        if self.state == "taper":
            return self._taper_at(stamp_ns)
        if self.state == "latched":
            return 0.0, 0.0
        half = self.period_ns // 2
        due: tuple[int, float, float] | None = None
        while self._q and self._q[0][0] <= stamp_ns + half:
            if due is not None:
                self.counts.late += 1
            due = self._q.popleft()
        if due is not None and due[0] >= stamp_ns - half:
            if self.state != "playing" and not near_neutral(due[1], due[2]):
                # from rest, only a sample at neutral starts playback: after a stream that
                # ended at neutral, whatever was queued behind a gap (say, the rest of a road
                # behind another node's neutral setpoint) would be a step
                self.counts.dropped += 1
                self.state, self._last = "idle", (0.0, 0.0)
                return 0.0, 0.0
            self.state = "playing"
            self.counts.played += 1
            self._last = (due[1], due[2])
            return self._last
        if due is not None:
            self.counts.late += 1
        if self.state == "playing" and self._last != (0.0, 0.0):
            self.counts.underruns += 1
            self._start_taper(stamp_ns, f"underrun: no setpoint for the sample at {stamp_ns} ns")
            return self._taper_at(stamp_ns)
        self.state, self._last = "idle", (0.0, 0.0)
        self._last_push_ns = None
        return 0.0, 0.0

    def trip(self, stamp_ns: int, reason: str) -> None:
        """Taper to neutral from the current command at once (the e-stop); latched."""
        if self.state == "playing" and self._last != (0.0, 0.0):
            self._start_taper(stamp_ns, reason)
        elif self.state != "taper":
            self.state, self.reason, self._last = "latched", reason, (0.0, 0.0)
            self._q.clear()

    def _start_taper(self, stamp_ns: int, reason: str) -> None:
        self.state, self.reason, self.taper_start_ns = "taper", reason, stamp_ns
        self._taper = (stamp_ns, *self._last)
        self.counts.dropped += len(self._q)
        self._q.clear()

    def _taper_at(self, stamp_ns: int) -> tuple[float, float]:
        k0, w0, wd0 = self._taper
        i = (stamp_ns - k0) // self.period_ns + 1  # 1 .. n_taper: the first sample is past w0
        if i >= self.n_taper:
            self.state, self._last = "latched", (0.0, 0.0)
            return 0.0, 0.0
        w, wd = stop_taper(i / self.n_taper, w0, wd0, self.n_taper / self.fs_hz)
        self._last = (w, wd)
        return w, wd

    @property
    def depth_s(self) -> float:
        """Seconds of setpoints buffered ahead (s)."""
        if not self._q:
            return 0.0
        return (self._q[-1][0] - self._q[0][0] + self.period_ns) * 1e-9
