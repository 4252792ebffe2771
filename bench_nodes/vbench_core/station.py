"""The operator's station, as pure data: what ``vbench console`` shows, from the nodes' status
values and the decoded samples. No ROS, no web: the console's node feeds it, its page reads it.

- :func:`page_state`: the one state the page shows (idle, pre-flight, ramp-in, running,
  ramp-out, stopped, tripped, e-stopped), from the road node's and the supervisor's status;
- :class:`Trace`: a channel's last ``window_s`` seconds, decimated, on the sample clock;
- :func:`meters`: each supervisor limit's present value against its warn and trip levels, the
  margin to the trip (%) and the least margin the supervisor has seen (%).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from vbench_core.safety import Limits

STATES = (
    "idle",
    "pre-flight",
    "ramp-in",
    "running",
    "ramp-out",
    "stopped",
    "tripped",
    "e-stopped",
)
"""Every state the page shows, in the order a run goes through them."""

ROAD_STATES = {
    "ramp_in": "ramp-in",
    "run": "running",
    "ramp_out": "ramp-out",
    "stopping": "ramp-out",
}
"""The road node's playback states as the page names them (a stop tapers: ramp-out)."""


def page_state(
    *, active: bool, road_state: str | None, trip: str, trip_check: str, latched: str
) -> str:
    """The page's state. ``active``: a run (or campaign) process is alive; ``road_state``: the
    road node's ``state`` (None before its first status); ``trip``/``trip_check``: the
    supervisor's ``tripped`` cause and ``trip_check``; ``latched``: the console's latched trip
    check ("" once reset), which outlives the run that tripped."""
    check = trip_check if trip else latched
    if trip or latched:
        return "e-stopped" if check == "estop" else "tripped"
    if not active:
        return "stopped" if road_state in ("done", "stopping", "ramp_out") else "idle"
    if road_state in ROAD_STATES:
        return ROAD_STATES[road_state]
    if road_state == "done":
        return "stopped"
    return "pre-flight"  # validated and started: the nodes come up, discover, pre-flight


@dataclass
class Trace:
    """A channel's recent samples, decimated: every ``every``-th sample kept, the last
    ``window_s`` seconds of sample time (s, from the stamp in ns)."""

    every: int = 20
    window_s: float = 10.0
    seen: int = 0
    points: deque[tuple[int, float]] = field(default_factory=deque)

    def offer(self) -> bool:
        """Count one sample; whether it is one to keep (decode it only then)."""
        self.seen += 1
        return (self.seen - 1) % self.every == 0

    def add(self, stamp_ns: int, value: float) -> None:
        """Keep one sample; drop what is older than the window before the newest."""
        self.points.append((stamp_ns, value))
        horizon = stamp_ns - int(self.window_s * 1e9)
        while self.points and self.points[0][0] < horizon:
            self.points.popleft()

    def latest(self) -> float | None:
        """The newest value kept (None before any)."""
        return self.points[-1][1] if self.points else None

    def as_lists(self, t0_ns: int) -> tuple[list[float], list[float]]:
        """(times s from ``t0_ns``, values) of the window."""
        return (
            [round((s - t0_ns) * 1e-9, 4) for s, _ in self.points],
            [v for _, v in self.points],
        )


METERS = (
    ("actuator_stroke", "actuator stroke", "m", "stroke_warn_m", "stroke_trip_m"),
    ("actuator_velocity", "actuator velocity", "m/s", "velocity_warn_mps", "velocity_trip_mps"),
    ("sprung_accel", "sprung acceleration", "m/s^2", "accel_warn_mps2", "accel_trip_mps2"),
    ("suspension_travel", "suspension travel", "m", "travel_warn_m", "travel_trip_m"),
    ("tyre_unloading", "tyre unloading", "m", "tyre_unload_warn_m", "tyre_unload_trip_m"),
)
"""The supervisor's graded limits the page meters: (its check name, label, unit, the warn and
trip keys of the safety YAML)."""


def meters(
    values: dict[str, float | None], limits: Limits, least: dict[str, float]
) -> list[dict[str, Any]]:
    """One row per graded limit: the present value (None before a sample), warn and trip
    levels, the margin to the trip in % (100 at rest, 0 at the trip, below 0 beyond it), the
    grade (ok, warn, trip) and the least margin the supervisor has seen (%, None before its
    status says). ``values`` are by check name; ``least`` the supervisor's ``margin:<check>``
    values as fractions."""
    rows = []
    for check, label, unit, warn_key, trip_key in METERS:
        warn, trip = getattr(limits, warn_key), getattr(limits, trip_key)
        v = values.get(check)
        margin = None if v is None else 100.0 * (1.0 - abs(v) / trip)
        grade = (
            "-" if v is None else ("trip" if abs(v) > trip else "warn" if abs(v) > warn else "ok")
        )
        low = least.get(check)
        rows.append(
            {
                "check": check,
                "label": label,
                "unit": unit,
                "value": v,
                "warn": warn,
                "trip": trip,
                "margin_pct": margin,
                "grade": grade,
                "least_margin_pct": None if low is None or not math.isfinite(low) else 100 * low,
            }
        )
    return rows


def present_values(
    feedback: tuple[float, float] | None,
    accel_z: float | None,
    wire_rod: tuple[float, float] | None,
    limits: Limits,
) -> dict[str, float | None]:
    """The graded quantities of the newest samples, as the supervisor grades them: actuator
    position and velocity (m, m/s), sprung acceleration (m/s^2), suspension travel from the
    wire's offset (m), tyre unloading = the rod's extension beyond its offset, 0 when
    compressed (m)."""
    out: dict[str, float | None] = dict.fromkeys(m[0] for m in METERS)
    if feedback is not None:
        out["actuator_stroke"], out["actuator_velocity"] = feedback
    out["sprung_accel"] = accel_z
    if wire_rod is not None:
        wire, rod = wire_rod
        out["suspension_travel"] = wire - limits.wire_offset_m
        out["tyre_unloading"] = max(0.0, rod - limits.rod_offset_m)
    return out
