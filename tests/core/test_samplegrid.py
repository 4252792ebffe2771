"""The sample grid's placement, worked in blocks (for memory), against the whole-array reading
it replaced: the same indices, marks and counts on stamps with every kind of fault."""

from __future__ import annotations

import numpy as np
import pytest

from vbench_core import samplegrid
from vbench_core.samplegrid import (
    CANDIDATES,
    TOLERANCE_NS,
    SampleClock,
    find_origin,
    place,
)
from vbench_core.sampletime import nearest_index, offset_ns

FS = 1000
T0 = 1_790_000_000_123_456_789


def _on_clock_ref(d: np.ndarray, fs: int) -> tuple[np.ndarray, np.ndarray]:
    k = nearest_index(d, fs)
    return k, np.abs(d - offset_ns(k, fs)) <= TOLERANCE_NS


def _place_ref(stamps: np.ndarray, clock: SampleClock, own: bool) -> tuple:
    """The whole-array placement (vbench before the blocks): k, around, counts."""
    d = np.asarray(stamps, dtype=np.int64) - np.int64(clock.t0_ns)
    k, on = _on_clock_ref(d, clock.fs_hz)
    margin = 0 if own else clock.around
    near = (k >= -margin) & (k < clock.n + margin)
    if not own and np.any(near):
        phase = int(np.median(d[near] - offset_ns(k[near], clock.fs_hz)))
        if phase:
            d = d - phase
            k, on = _on_clock_ref(d, clock.fs_hz)
            near = (k >= -margin) & (k < clock.n + margin)
    inside = near & on & (k >= 0) & (k < clock.n)
    slots, count = np.unique(k[inside], return_counts=True)
    dup = inside & np.isin(k, slots[count > 1])
    ok = inside & ~dup
    counts = {
        "outside": int(np.count_nonzero(~near)),
        "off_clock": int(np.count_nonzero(near & ~on)),
        "duplicate": int(np.count_nonzero(dup)),
    }
    return np.where(ok, k, -1), near & on & ~inside, {a: b for a, b in counts.items() if b}


def _origin_ref(stamps: np.ndarray, fs: int, n: int) -> int:
    u = np.unique(np.asarray(stamps, dtype=np.int64))
    span = int(offset_ns(np.array([n - 1]), fs)[0]) + TOLERANCE_NS
    ends = np.searchsorted(u, u + span, side="right")
    first = int(np.argmax(ends - np.arange(u.size)))
    best, best_score = int(u[first]), -1
    for i in range(first, min(first + CANDIDATES, ends[first])):
        span_i = u[i : ends[i]]
        k, ok = _on_clock_ref(span_i - u[i], fs)
        score = int(np.count_nonzero(ok & (k < n)))
        if score >= best_score:
            best, best_score = int(u[i]), score
        if score == span_i.size and i == first:
            break
    return best


def _stamps(rng: np.random.Generator, n: int, phase_ns: int, faults: bool) -> np.ndarray:
    """A bench stream's stamps on the clock from T0 with a phase, ramps either side, and (with
    ``faults``) duplicates, off-clock stamps, foreign ones far away, and shuffled order."""
    k = np.arange(-50, n + 50)
    s = T0 + offset_ns(k, FS) + phase_ns
    if not faults:
        return s
    s = np.concatenate(
        [
            s,
            s[rng.integers(0, s.size, 7)],  # duplicates
            s[rng.integers(0, s.size, 5)] + 250_000,  # off the clock
            np.array([T0 - 10**12, T0 + 10**13, 5]),  # foreign: outside any grid
        ]
    )
    return s[rng.permutation(s.size)]


@pytest.mark.parametrize("block", [samplegrid.BLOCK, 97])
@pytest.mark.parametrize("own", [True, False])
@pytest.mark.parametrize("faults", [False, True])
def test_placement_in_blocks_equals_the_whole_array_reading(
    monkeypatch: pytest.MonkeyPatch, block: int, own: bool, faults: bool
) -> None:
    monkeypatch.setattr(samplegrid, "BLOCK", block)
    rng = np.random.default_rng(block + 2 * own + 4 * faults)
    n = 3000
    clock = SampleClock(T0, FS, n)
    s = _stamps(rng, n, 0 if own else 312_345, faults)
    p = place(s, clock, own)
    k, around, counts = _place_ref(s, clock, own)
    assert p.k.dtype == np.int32
    np.testing.assert_array_equal(p.k, k)
    np.testing.assert_array_equal(p.around, around)
    assert p.counts == counts
    if faults:
        assert counts["duplicate"] and counts["off_clock"] and counts["outside"]


@pytest.mark.parametrize("block", [samplegrid.BLOCK, 13])
def test_origin_in_blocks_equals_the_whole_array_reading(
    monkeypatch: pytest.MonkeyPatch, block: int
) -> None:
    monkeypatch.setattr(samplegrid, "BLOCK", block)
    rng = np.random.default_rng(7)
    n = 800
    own = T0 + offset_ns(np.arange(n), FS)
    cases = {
        "clean": own,
        "shuffled, with duplicates": rng.permutation(np.concatenate([own, own[:40]])),
        "an earlier run's tail": np.concatenate([own[:300] - 10**9 - 7, own]),
        "on-clock stamp before": np.concatenate([[own[0] - offset_ns(np.array([1]), FS)[0]], own]),
    }
    for name, s in cases.items():
        assert find_origin(s, FS, n) == _origin_ref(s, FS, n), name


def test_a_grid_too_large_for_int32_indices_is_refused() -> None:
    with pytest.raises(ValueError, match="2\\*\\*31"):
        place(np.array([T0]), SampleClock(T0, FS, 2**31), own=True)
