"""The integrity verdict (vbench_core.integrity) made to say "incomplete": hand-built stamps."""

from __future__ import annotations

import pytest

from vbench_core import sampletime
from vbench_core.integrity import MAX_EVENTS, StampTracker, verdict

P = 1_000_000  # ns, 1 kHz
T0 = 1_700_000_000_123_456_789


def _track(ks: list[int], fs: int = 1000) -> StampTracker:
    tr = StampTracker(1e9 / fs)
    for k in ks:
        tr.add(sampletime.stamp_ns(T0, k, fs))
    return tr


def test_a_clean_stream_is_clean() -> None:
    tr = _track(list(range(500)))
    assert (tr.count, tr.gaps, tr.missing, tr.disorder) == (500, 0, 0, 0)
    assert verdict({"/a": tr}, {"/a": 500}) == (True, [])


@pytest.mark.parametrize("fs", [1000, 3000, 7])
def test_rates_that_do_not_divide_a_second_are_not_gaps(fs: int) -> None:
    """sampletime.stamp_ns rounds k/fs down to the ns: steps of 333333 and 333334 ns at 3 kHz are
    one period each (a tracker on the integer period saw a gap at every third sample)."""
    tr = _track(list(range(2000)), fs)
    assert (tr.gaps, tr.missing, tr.disorder) == (0, 0, 0)


def test_gaps_count_every_missing_sample() -> None:
    ks = [*range(0, 10), *range(13, 20), *range(30, 40)]  # 3 lost after 9, 10 lost after 19
    tr = _track(ks)
    assert (tr.count, tr.gaps, tr.missing, tr.disorder) == (27, 2, 13, 0)
    assert tr.events == [
        (sampletime.stamp_ns(T0, 13, 1000), 3),
        (sampletime.stamp_ns(T0, 30, 1000), 10),
    ]
    clean, problems = verdict({"/a": tr}, {"/a": 40})
    assert not clean
    assert problems == ["/a: 2 gap(s), 13 sample(s) missing", "/a: received 27 of 40 published"]
    d = tr.as_dict()
    assert d["first_gaps"] == [{"stamp_ns": s, "missing": m} for s, m in tr.events]


def test_gap_events_are_capped_but_counts_are_not() -> None:
    ks = [2 * i for i in range(MAX_EVENTS + 10)]  # one lost sample between every two
    tr = _track(ks)
    assert tr.gaps == MAX_EVENTS + 9 and tr.missing == MAX_EVENTS + 9
    assert len(tr.events) == MAX_EVENTS


def test_a_duplicate_is_disorder_not_a_gap() -> None:
    tr = _track([0, 1, 2, 2, 3, 4])
    assert (tr.count, tr.gaps, tr.missing, tr.duplicates, tr.reordered) == (6, 0, 0, 1, 0)
    clean, problems = verdict({"/a": tr}, {"/a": 5})
    assert not clean
    assert problems == ["/a: 1 duplicate or stale stamp(s)", "/a: received 6 of 5 published"]


def test_a_late_sample_fills_its_hole() -> None:
    """0 1 3 2 4: nothing is lost, one sample came late. The verdict says so, and does not
    report a loss that did not happen."""
    tr = _track([0, 1, 3, 2, 4])
    assert (tr.count, tr.gaps, tr.missing, tr.duplicates, tr.reordered) == (5, 1, 0, 0, 1)
    clean, problems = verdict({"/a": tr}, {"/a": 5})
    assert not clean and problems == ["/a: 1 sample(s) received out of order"]
    # the same late sample again is a duplicate: its hole is already filled
    tr.add(sampletime.stamp_ns(T0, 2, 1000))
    assert (tr.missing, tr.duplicates, tr.reordered) == (0, 1, 1)


def test_a_stale_sample_from_before_the_stream_is_a_duplicate() -> None:
    tr = _track([5, 6, 7, 1, 8])
    assert (tr.missing, tr.duplicates, tr.reordered, tr.gaps) == (0, 1, 0, 0)


def test_a_step_off_the_sample_clock_is_disorder() -> None:
    tr = StampTracker(P)
    # steps of 1, 1, 1/2, 1 and 3/2 periods: the half and the one and a half are off the clock
    for s in (0, P, 2 * P, 2 * P + P // 2, 3 * P + P // 2, 5 * P):
        tr.add(T0 + s)
    assert tr.off_clock == 2 and tr.gaps == 0 and tr.missing == 0
    clean, problems = verdict({"/a": tr}, {"/a": 6})
    assert not clean and problems == ["/a: 2 stamp(s) off the sample clock"]


def test_counts_that_disagree_with_the_publisher() -> None:
    tr = _track(list(range(100)))
    # a clean sequence whose tail was lost (no later stamp shows a gap): only the count says so
    assert verdict({"/a": tr}, {"/a": 120}) == (False, ["/a: received 100 of 120 published"])
    assert verdict({"/a": tr}, {"/a": None}) == (False, ["/a: publisher's count unknown"])
    assert verdict({"/a": tr}, {}) == (False, ["/a: publisher's count unknown"])
    ok = _track(list(range(7)))
    clean, problems = verdict({"/a": tr, "/b": ok}, {"/a": 100, "/b": 8})
    assert not clean and problems == ["/b: received 7 of 8 published"]


def test_an_empty_stream_with_a_publisher_that_sent_is_incomplete() -> None:
    tr = StampTracker(P)
    assert verdict({"/a": tr}, {"/a": 0}) == (True, [])
    assert verdict({"/a": tr}, {"/a": 3}) == (False, ["/a: received 0 of 3 published"])
