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


BLOCK = 1 << 20
"""Messages placed at a time: the work arrays of a long stream stay small (memory)."""


def _on_clock(s_ns: np.ndarray, t0_ns: int, fs_hz: int) -> tuple[np.ndarray, np.ndarray]:
    """Per stamp ``s_ns`` (ns), the nearest sample index of the clock from ``t0_ns``, and
    whether its offset is within ``TOLERANCE_NS`` of that sample's stamp; computed
    :data:`BLOCK` stamps at a time (memory). Indices are int32, those beyond its range clipped
    to it (such a stamp is outside any grid: ``SampleClock.n < 2**31``)."""
    k = np.empty(s_ns.size, dtype=np.int32)
    on = np.empty(s_ns.size, dtype=bool)
    lim = np.iinfo(np.int32)
    for a in range(0, s_ns.size, BLOCK):
        d = s_ns[a : a + BLOCK] - np.int64(t0_ns)
        kb = nearest_index(d, fs_hz)
        on[a : a + BLOCK] = np.abs(d - offset_ns(kb, fs_hz)) <= TOLERANCE_NS
        k[a : a + BLOCK] = np.clip(kb, lim.min, lim.max)
    return k, on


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


def _residual(
    s_ns: np.ndarray, t0_ns: int, k: np.ndarray, sel: np.ndarray, fs_hz: int
) -> np.ndarray:
    """``s_ns - t0_ns - offset_ns(k)`` (ns) where ``sel``, :data:`BLOCK` stamps at a time: at
    most half a sample from the nearest, so int32 (fs >= 1 Hz)."""
    out = np.empty(int(np.count_nonzero(sel)), dtype=np.int32)
    at = 0
    for a in range(0, s_ns.size, BLOCK):
        m = sel[a : a + BLOCK]
        r = s_ns[a : a + BLOCK][m] - np.int64(t0_ns) - offset_ns(k[a : a + BLOCK][m], fs_hz)
        out[at : at + r.size] = r
        at += r.size
    return out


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
    u = np.asarray(stamps_ns, dtype=np.int64)
    if u.size > 1 and not np.all(u[1:] > u[:-1]):  # else unique already: no sorted copy
        u = np.unique(u)
    if u.size == 0:
        raise ValueError("no setpoint stamps")
    span = int(offset_ns(np.array([n - 1]), fs_hz)[0]) + TOLERANCE_NS

    def end(i: int) -> int:  # one past the last stamp within the span from stamp i
        return int(np.searchsorted(u, u[i] + span, side="right"))

    first, most = 0, -1
    for a in range(0, u.size, BLOCK):  # the densest span's first stamp (the first of ties)
        held = np.searchsorted(u, u[a : a + BLOCK] + span, side="right") - np.arange(
            a, min(a + BLOCK, u.size)
        )
        i = int(np.argmax(held))
        if held[i] > most:
            first, most = a + i, int(held[i])
    best, best_score = int(u[first]), -1
    for i in range(first, min(first + CANDIDATES, end(first))):
        stop = end(i)  # u[i:stop]: the n samples from candidate i on
        score = 0
        for a in range(i, stop, BLOCK):
            k, ok = _on_clock(u[a : min(a + BLOCK, stop)], int(u[i]), fs_hz)
            score += int(np.count_nonzero(ok & (k < n)))
        if score >= best_score:
            best, best_score = int(u[i]), score
        if score == stop - i and i == first:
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
    if not 0 <= clock.n < 2**31 or clock.fs_hz < 1:
        raise ValueError(f"a sample grid needs 0 <= n < 2**31 and fs >= 1 Hz, got {clock}")
    s = np.asarray(stamps_ns, dtype=np.int64)
    k, on = _on_clock(s, clock.t0_ns, clock.fs_hz)
    margin = 0 if own else clock.around
    near = (k >= -margin) & (k < clock.n + margin)
    if not own and np.any(near):  # the stream's own phase (ns), its median off the grid
        off_grid = _residual(s, clock.t0_ns, k, near, clock.fs_hz)
        phase = int(np.median(off_grid, overwrite_input=True))
        del off_grid
        if phase:
            del k, on
            k, on = _on_clock(s, clock.t0_ns + phase, clock.fs_hz)
            near = (k >= -margin) & (k < clock.n + margin)
    off = near & ~on
    inside = near & on & (k >= 0) & (k < clock.n)
    at = k[inside]
    dup = np.zeros_like(inside)  # two or more messages on one sample: none of them is placed
    if at.size > 1 and not np.all(at[1:] > at[:-1]):  # else on distinct samples
        dup[inside] = np.bincount(at, minlength=clock.n)[at] > 1
    del at
    ok = inside & ~dup
    counts = {
        "outside": int(np.count_nonzero(~near)),
        "off_clock": int(np.count_nonzero(off)),
        "duplicate": int(np.count_nonzero(dup)),
    }
    around = near & on & ~inside  # none for the road's own stream (no margin)
    k[~ok] = -1
    return Placement(clock.n, k, around, {a: b for a, b in counts.items() if b})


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
