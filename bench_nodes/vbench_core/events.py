"""The operator's event log (``contract.EVENTS``) as data: levels, one event, one line of text.

The console publishes every operator press (start, stop, e-stop, reset with its
acknowledgement) and every trip it observes as an ``rcl_interfaces/msg/Log``; the recorder
writes it into the bag like any contract topic; :mod:`vbench_bag.events` reads it back as
:class:`Event` s. The levels are the Log message's own (Python's logging levels): a trip is
logged as an error, an e-stop as fatal. Pure Python; no ROS.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from vbench_core.sampletime import NS

DEBUG = 10
INFO = 20
WARN = 30
ERROR = 40
"""A trip the console observed."""
FATAL = 50
"""An e-stop."""
LEVEL_NAMES: dict[int, str] = {
    DEBUG: "debug",
    INFO: "info",
    WARN: "warn",
    ERROR: "error",
    FATAL: "fatal",
}


@dataclass(frozen=True)
class Event:
    """One logged event: its stamp on the sample clock (ns), its level (``INFO`` ...), who
    acted (``console/<session>`` or a node) and what happened."""

    stamp_ns: int
    level: int
    who: str
    text: str


def level_name(level: int) -> str:
    """The level's name (``info``, ``warn``, ``error``, ``fatal``, ``debug``), else
    ``level <n>`` for a level the Log message does not define."""
    return LEVEL_NAMES.get(level, f"level {level}")


def since_s(event: Event, t0_ns: int) -> float:
    """The event's time after ``t0_ns`` (s; negative before it): ``t0_ns`` is a run's first
    sample stamp (ns)."""
    return (event.stamp_ns - t0_ns) / NS


def format_event(event: Event, t0_ns: int | None = None) -> str:
    """One line: the time (s after ``t0_ns``, else the absolute stamp in s), the level, who
    and what, e.g. ``+12.345 s  error  console/a1b2: trip: accel limit``."""
    t = event.stamp_ns / NS if t0_ns is None else since_s(event, t0_ns)
    return f"{t:+.3f} s  {level_name(event.level)}  {event.who}: {event.text}"


def summary_line(events: Iterable[Event]) -> str:
    """``events: N (E errors, F e-stops)``: how many events, how many were trips (``ERROR``)
    and how many e-stops (``FATAL``)."""
    levels = [e.level for e in events]
    return f"events: {len(levels)} ({levels.count(ERROR)} errors, {levels.count(FATAL)} e-stops)"
