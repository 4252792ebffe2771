"""The event log's pure side: level names, the time since a run's first sample, one line."""

from __future__ import annotations

from vbench_core import events
from vbench_core.events import Event

T0 = 1_700_000_000_123_456_789


def test_levels_have_names_and_unknown_ones_say_their_number() -> None:
    names = [events.level_name(n) for n in (10, 20, 30, 40, 50, 25)]
    assert names == ["debug", "info", "warn", "error", "fatal", "level 25"]


def test_the_line_gives_the_time_after_the_first_sample() -> None:
    e = Event(T0 + 12_345_000_000, events.ERROR, "console/a1b2", "trip: accel limit")
    assert events.since_s(e, T0) == 12.345
    assert events.format_event(e, T0) == "+12.345 s  error  console/a1b2: trip: accel limit"
    before = Event(T0 - 250_000_000, events.INFO, "console/a1b2", "start")
    assert events.format_event(before, T0) == "-0.250 s  info  console/a1b2: start"
    assert events.format_event(Event(1_500_000_000, 20, "n", "x")) == "+1.500 s  info  n: x"


def test_the_summary_counts_trips_and_estops() -> None:
    log = [Event(T0, lvl, "c", "x") for lvl in (20, 40, 50, 40, 30, 20)]
    assert events.summary_line(log) == "events: 6 (2 errors, 1 e-stops)"
    assert events.summary_line(iter(log[:1])) == "events: 1 (0 errors, 0 e-stops)"
