"""The ETA of a long job: wall time left at the pace measured so far, and its display."""

from __future__ import annotations


def remaining_s(
    first: tuple[float, float] | None, done: float, total: float, now: float
) -> float | None:
    """Wall time (s) to ``total`` units of work at the pace since ``first`` = (wall time s,
    units done then); None before there is a pace (nothing done since ``first``)."""
    if first is None or not total:
        return None
    t0, d0 = first
    if now <= t0 or done <= d0:
        return None
    return max(0.0, (total - done) * (now - t0) / (done - d0))


def fmt_duration(s: float) -> str:
    """``42 s``, ``3 min 05 s``, ``1 h 02 min``."""
    s = max(0.0, s)
    if s < 60:
        return f"{s:.0f} s"
    if s < 3600:
        return f"{int(s // 60)} min {int(s % 60):02d} s"
    return f"{int(s // 3600)} h {int(s % 3600 // 60):02d} min"
