"""A run's sample grid: message stamps (ns) to sample indices on the run's own clock (numpy).

The road node stamps setpoint ``k`` with ``sampletime.stamp_ns(t0, k, fs)``; the bench stamps its
samples on its own clock, to which the road's origin is aligned (the hardware path), or with
the setpoint's stamp (lockstep). The grid has one slot per sample of the run, ``n = ramp-in +
run + ramp-out`` samples from the run record, so an array built on it is bounded by the run's
duration times its rate, whatever a stamp says.

Stamps are evidence, not the grid. The origin ``t0`` is the first stamp of the road's own
setpoints (:func:`find_origin`), never simply the smallest one, which a second publisher with an
unset (zero) stamp would make. A message is not placed on the grid, but counted
(:func:`place`), when its stamp

- lies outside the run: for the road's setpoints, outside its ``n`` samples; for a bench stream,
  more than ``max(n, AROUND_S * fs)`` samples before or after them (a free-running bench
  publishes before and after the run: those samples are not placed, and not counted either);
- is off the sample clock: more than ``TOLERANCE_NS`` from a sample's stamp, once the stream's
  own constant phase (its median) is taken off;
- falls on the same sample as another message: none of them is placed, since which one is the
  run's own cannot be told.

An on-clock stamp just before the road's first one (a second publisher stamping on the road's
own clock) cannot be told from the road's own first sample; it can shift the origin by a few
samples, never lead to a grid larger than ``n``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vbench_core.sampletime import nearest_index, offset_ns

TOLERANCE_NS = 1
"""``sampletime.stamp_ns`` rounds down to the nanosecond: two clocks with a common rate agree
within 1 ns once their constant phase is taken off (``integrity.StampTracker`` allows as much)."""
AROUND_S = 60.0
"""A bench stream's samples within this long (s) of the run, or the run's own length if that
is longer, are its own, recorded before or after the run; samples further away are counted."""
CANDIDATES = 8
"""Stamps at the start of the densest span of the setpoints tried as the road's origin."""
KINDS = {
    "outside": "outside the run",
    "off_clock": "off the sample clock",
    "duplicate": "on a sample another message has",
    "nonfinite": "NaN or empty",
}
"""Kinds of findings (:data:`Findings`), as a warning line words them."""

Findings = dict[str, dict[str, int]]
"""Per topic, counts of messages by kind (keys of :data:`KINDS`; only nonzero counts)."""


def _on_clock(d_ns: np.ndarray, fs_hz: int) -> tuple[np.ndarray, np.ndarray]:
    """(nearest sample index, whether the offset is within ``TOLERANCE_NS`` of its stamp)."""
    k = nearest_index(d_ns, fs_hz)
    return k, np.abs(d_ns - offset_ns(k, fs_hz)) <= TOLERANCE_NS


@dataclass(frozen=True)
class SampleClock:
    """A run's sample clock: the stamp of sample 0 (ns), the rate (Hz), samples in the run."""

    t0_ns: int
    fs_hz: int
    n: int

    @property
    def around(self) -> int:
        """Samples before and after the run that are a bench stream's own (``AROUND_S``)."""
        return max(self.n, round(AROUND_S * self.fs_hz))


def find_origin(stamps_ns: np.ndarray, fs_hz: int, n: int) -> int:
    """The stamp of the road's sample 0 (ns) among the setpoint stamps ``stamps_ns``.

    The road's ``n`` setpoints lie on one clock within ``(n - 1) / fs``: the span of that length
    that holds the most stamps is theirs, and their origin is the stamp, among the first
    ``CANDIDATES`` of that span, with the most stamps on its clock in the ``n`` samples from it
    (on a tie, the later: an on-clock stamp just before the road's own first one is not taken
    for it when the road played all its samples).

    Raises:
        ValueError: on no stamps, a rate that is not positive, or ``n < 1``.
    """
    if fs_hz <= 0 or n < 1:
        raise ValueError(f"a sample clock needs fs > 0 and n >= 1, got {fs_hz} Hz, {n}")
    u = np.unique(np.asarray(stamps_ns, dtype=np.int64))
    if u.size == 0:
        raise ValueError("no setpoint stamps")
    span = int(offset_ns(np.array([n - 1]), fs_hz)[0]) + TOLERANCE_NS
    ends = np.searchsorted(u, u + span, side="right")
    first = int(np.argmax(ends - np.arange(u.size)))
    best, best_score = int(u[first]), -1
    for i in range(first, min(first + CANDIDATES, ends[first])):
        span_i = u[i : ends[i]]  # the n samples from candidate i on
        k, ok = _on_clock(span_i - u[i], fs_hz)
        score = int(np.count_nonzero(ok & (k < n)))
        if score >= best_score:
            best, best_score = int(u[i]), score
        if score == span_i.size and i == first:
            break  # every stamp of the densest span is on its first one's clock
    return best


@dataclass(frozen=True)
class Placement:
    """Where one topic's messages go on the grid, and what was left off it.

    ``k`` holds, per message (in the order given), its sample index, or -1 where it is not
    placed; ``around`` marks the messages of a bench stream recorded before or after the run
    (not placed, not counted); ``counts`` the messages left off by kind (nonzero only).
    """

    n: int
    k: np.ndarray = field(repr=False)
    around: np.ndarray = field(repr=False)
    counts: dict[str, int]

    @property
    def placed(self) -> np.ndarray:
        """Per message: placed on the grid."""
        return self.k >= 0

    @property
    def present(self) -> np.ndarray:
        """Per sample of the grid: a message was placed there."""
        out = np.zeros(self.n, dtype=bool)
        out[self.k[self.placed]] = True
        return out

    def grid(self, values: np.ndarray) -> np.ndarray:
        """``values`` (one per message) on the grid: ``n`` floats, NaN where none was placed."""
        out = np.full(self.n, np.nan)
        m = self.placed
        out[self.k[m]] = np.asarray(values, dtype=float)[m]
        return out


def place(stamps_ns: np.ndarray, clock: SampleClock, own: bool) -> Placement:
    """Place a topic's messages by their stamps (ns) on ``clock``'s grid (see the module).

    Args:
        stamps_ns: one stamp per message (any order).
        clock: the run's sample clock.
        own: the road's own stream (the setpoints): on the clock with no phase, nothing
            outside the run is its own; else a bench stream, with its own constant phase and
            samples before and after the run.
    """
    s = np.asarray(stamps_ns, dtype=np.int64)
    d = s - np.int64(clock.t0_ns)
    k, on = _on_clock(d, clock.fs_hz)
    margin = 0 if own else clock.around
    near = (k >= -margin) & (k < clock.n + margin)
    if not own and np.any(near):  # the stream's own phase (ns), its median off the grid
        phase = int(np.median(d[near] - offset_ns(k[near], clock.fs_hz)))
        if phase:
            d = d - phase
            k, on = _on_clock(d, clock.fs_hz)
            near = (k >= -margin) & (k < clock.n + margin)
    off = near & ~on
    inside = near & on & (k >= 0) & (k < clock.n)
    slots, count = np.unique(k[inside], return_counts=True)
    dup = inside & np.isin(k, slots[count > 1])
    ok = inside & ~dup
    counts = {
        "outside": int(np.count_nonzero(~near)),
        "off_clock": int(np.count_nonzero(off)),
        "duplicate": int(np.count_nonzero(dup)),
    }
    around = near & on & ~inside  # none for the road's own stream (no margin)
    return Placement(clock.n, np.where(ok, k, -1), around, {a: b for a, b in counts.items() if b})


def describe(findings: Findings) -> str:
    """One line of what was left off the grid or is not a number, per topic (empty if none)."""
    parts = []
    for topic, counts in findings.items():
        what = ", ".join(
            f"{counts[kind]} {text}" for kind, text in KINDS.items() if counts.get(kind)
        )
        if what:
            parts.append(f"{topic} {what}")
    return "; ".join(parts)
