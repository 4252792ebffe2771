"""Sample time: the one home of the arithmetic between a sample index and its stamp (ns).

Every sample message carries ``header.stamp = t0 + k / fs`` on the bench's sample clock
(:mod:`vbench_core.contract`), rounded down to the nanosecond and exact in integer arithmetic
at any integer rate. :func:`stamp_ns` makes a stamp, :func:`offset_ns` the same for arrays of
indices, :func:`nearest_index` inverts it, and :func:`period_ns` is the whole-nanosecond sample
period of a rate that divides a second (1 kHz: 1 000 000 ns). Pure Python and numpy.
"""

from __future__ import annotations

import numpy as np

NS = 1_000_000_000
"""Nanoseconds per second."""


def stamp_ns(t0_ns: int, k: int, fs_hz: int) -> int:
    """Sample-clock stamp of sample ``k`` in ns: ``t0 + k / fs``, exact in integer arithmetic."""
    return t0_ns + (k * NS) // fs_hz


def period_ns(fs_hz: int) -> int:
    """The sample period (ns) of a rate ``fs_hz`` (Hz), rounded down to the nanosecond: exact
    for the rates that divide a second, as the bench's 1 kHz does."""
    return NS // fs_hz


def offset_ns(k: np.ndarray, fs_hz: int) -> np.ndarray:
    """``sampletime.stamp_ns(0, k, fs_hz)`` (ns) for every sample index in ``k`` (int64), exact
    and without overflow for any index a ROS stamp can give."""
    a, b = np.divmod(np.asarray(k, dtype=np.int64), fs_hz)
    return a * NS + (b * NS) // fs_hz


def nearest_index(d_ns: np.ndarray, fs_hz: int) -> np.ndarray:
    """The sample index nearest to each offset ``d_ns`` (ns) from the origin (int64); exact for
    the offsets of :func:`offset_ns` (the inverse of ``sampletime.stamp_ns``)."""
    q, r = np.divmod(np.asarray(d_ns, dtype=np.int64), NS)
    return q * fs_hz + (2 * r * fs_hz + NS) // (2 * NS)
