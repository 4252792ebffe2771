"""Data integrity of a recording (pure Python): gaps in the sample clock, and counts.

A stream topic's stamps step by ``1 / fs`` (``sampletime.stamp_ns``: exact to the nanosecond, so
a step may differ from ``period_ns`` by the 1 ns of integer rounding). A larger step is a gap
(samples missing). A stamp at or before the newest one is a duplicate, or a late sample that
fills a hole (reordered: it is then no longer missing). A step that is not a whole number of
periods is off the sample clock. A run with any of these, or with a received count that is not
the publisher's, is incomplete.
"""

from __future__ import annotations

from dataclasses import dataclass, field

MAX_EVENTS = 20
MAX_HOLES = 100_000
"""Missing stamps remembered (so that a late sample can fill its hole); beyond this a late
sample is counted as a duplicate, never as filling a hole."""


@dataclass
class StampTracker:
    """Follows one topic's stamps; counts gaps and their missing samples, duplicates, reordered
    and off-clock stamps. ``period_ns`` is ``1e9 / fs`` (it need not be a whole number)."""

    period_ns: float
    first_ns: int | None = None
    last_ns: int | None = None
    count: int = 0
    gaps: int = 0
    missing: int = 0
    duplicates: int = 0
    reordered: int = 0
    off_clock: int = 0
    events: list[tuple[int, int]] = field(default_factory=list)  # (stamp after gap, missing)
    holes: set[int] = field(default_factory=set)  # stamps of missing samples (ns)

    @property
    def disorder(self) -> int:
        """Duplicate, reordered and off-clock stamps."""
        return self.duplicates + self.reordered + self.off_clock

    def add(self, stamp: int) -> None:
        """Account for one received stamp (ns)."""
        self.count += 1
        if self.first_ns is None:
            self.first_ns = stamp
        if self.last_ns is None:
            self.last_ns = stamp
            return
        step = stamp - self.last_ns
        if step <= 0:
            if self._fills_hole(stamp):
                self.reordered += 1
            else:
                self.duplicates += 1
            return
        n = round(step / self.period_ns)
        if n < 1 or abs(step - n * self.period_ns) > 1.0:  # 1 ns: sampletime.stamp_ns rounding
            self.off_clock += 1
        elif n > 1:
            self.gaps += 1
            self.missing += n - 1
            if len(self.events) < MAX_EVENTS:
                self.events.append((stamp, n - 1))
            if len(self.holes) + n - 1 <= MAX_HOLES:
                self.holes.update(self.last_ns + round(i * self.period_ns) for i in range(1, n))
        self.last_ns = stamp

    def _fills_hole(self, stamp: int) -> bool:
        for s in (stamp, stamp - 1, stamp + 1):  # the 1 ns of rounding either way
            if s in self.holes:
                self.holes.discard(s)
                self.missing -= 1
                return True
        return False

    def span(self) -> int:
        """Samples a publisher on a free-running sample clock sent from the first stamp seen to
        the last: ``(last - first) / period + 1`` (0 before any)."""
        if self.first_ns is None or self.last_ns is None:
            return 0
        return round((self.last_ns - self.first_ns) / self.period_ns) + 1

    def as_dict(self) -> dict[str, object]:
        """A JSON-able summary."""
        return {
            "received": self.count,
            "gaps": self.gaps,
            "missing": self.missing,
            "disorder": self.disorder,
            "duplicates": self.duplicates,
            "reordered": self.reordered,
            "off_clock": self.off_clock,
            "first_gaps": [{"stamp_ns": s, "missing": m} for s, m in self.events],
        }


def verdict(
    trackers: dict[str, StampTracker], published: dict[str, int | None]
) -> tuple[bool, list[str]]:
    """(clean, problems): clean when no sample is missing, no stamp is out of order or off
    the clock, and every topic's received count is its publisher's."""
    problems = []
    for topic, tr in trackers.items():
        if tr.missing:
            problems.append(f"{topic}: {tr.gaps} gap(s), {tr.missing} sample(s) missing")
        if tr.duplicates:
            problems.append(f"{topic}: {tr.duplicates} duplicate or stale stamp(s)")
        if tr.reordered:
            problems.append(f"{topic}: {tr.reordered} sample(s) received out of order")
        if tr.off_clock:
            problems.append(f"{topic}: {tr.off_clock} stamp(s) off the sample clock")
        pub = published.get(topic)
        if pub is None:
            problems.append(f"{topic}: publisher's count unknown")
        elif pub != tr.count:
            problems.append(f"{topic}: received {tr.count} of {pub} published")
    return not problems, problems
