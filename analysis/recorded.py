"""A recorded run: a bag's sensor streams on the run's own sample grid, and its metrics.

:func:`from_bag` reads the run's clock and constants from the run record, places every stream
on the grid (:mod:`vbench_core.samplegrid`: foreign and outlier messages are findings, never
the grid), and computes the indicators of :mod:`vbench_core.indicators` over the analysis
window. Pure numpy; no ROS.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from vbench_bag.errors import BagReadError
from vbench_bag.reader import ACCEL_Z
from vbench_core import contract
from vbench_core.drive import MAX_SAMPLES
from vbench_core.indicators import SETTLE_S, RunMetrics, Window, analysis_window, from_sensors
from vbench_core.playback import MAX_RAMP_S
from vbench_core.samplegrid import (
    Findings,
    Placement,
    SampleClock,
    describe,
    find_origin,
    place,
)
from vbench_core.sampletime import NS

FIELDS_READ = {
    contract.ACTUATOR_SETPOINT.name: ("position",),
    contract.ACTUATOR_FEEDBACK.name: ("position",),
    contract.ACCELEROMETER.name: (ACCEL_Z, "cov0"),
    contract.DISPLACEMENT.name: ("position", "effort"),
}
"""The fields :func:`from_bag` reads of each stream: ``load(path, FIELDS_READ)`` loads no
other (memory)."""


@dataclass(frozen=True)
class RecordedRun:
    """A bag's streams on the sample index of the run (its own road's clock), its metrics, and
    what was left off that grid (:mod:`vbench_core.samplegrid`). Grids hold ``clock.n``
    samples, NaN where none was placed; ``road_m`` is the setpoint position (m)."""

    fs_hz: int
    window: Window
    metrics: RunMetrics
    accel_z: np.ndarray
    wire_m: np.ndarray
    rod_m: np.ndarray
    road_m: np.ndarray = field(repr=False)
    clock: SampleClock
    placements: dict[str, Placement] = field(repr=False)
    findings: Findings
    saturated: dict[str, np.ndarray] = field(repr=False)
    """Per sensor (``accel``, ``wire``, ``rod``), the samples it flagged as saturated (grids of
    bool; False where none was placed): the IMU's ``linear_acceleration_covariance[0] = -1``,
    and the displacement efforts' ``1.0``."""


class BagLike(Protocol):
    """What :func:`from_bag` reads of a loaded bag (``vbench_bag.reader.Bag``)."""

    path: Any
    run: dict[str, str]
    stamps: dict[str, np.ndarray]
    fields: dict[str, dict[str, np.ndarray]]


def run_clock(bag: BagLike) -> SampleClock:
    """The run's sample clock: rate and samples (ramp-in + run + ramp-out) from the run
    record, origin at the first stamp of the road's own setpoints
    (:func:`vbench_core.samplegrid.find_origin`).

    Raises:
        BagReadError: the run record lacks a key or is out of range, or there is no setpoint.
    """

    run = bag.run
    try:
        fs = int(run["fs_hz"])
        m_in, n_run = int(run["ramp_in_samples"]), int(run["run_samples"])
        m_out = int(run.get("ramp_out_samples", "0"))
    except (KeyError, ValueError) as exc:
        raise BagReadError(f"'{bag.path}': run metadata lacks {exc}") from None
    ramp_max = MAX_RAMP_S * fs
    if not (
        0 < fs <= NS
        and 0 <= m_in <= ramp_max
        and 0 <= m_out <= ramp_max
        and 0 < n_run <= MAX_SAMPLES
    ):
        raise BagReadError(
            f"'{bag.path}': run metadata out of range (fs_hz {fs}, samples "
            f"{m_in} + {n_run} + {m_out})"
        )
    sp = bag.stamps[contract.ACTUATOR_SETPOINT.name]
    if sp.size == 0:
        raise BagReadError(f"'{bag.path}' holds no setpoint")
    n = m_in + n_run + m_out
    return SampleClock(find_origin(sp, fs, n), fs, n)


def column(bag: BagLike, topic: str, key: str, j: int) -> np.ndarray:
    """Column ``j`` of a field, one value per message; NaN for messages (or a topic) whose
    array is shorter (an empty JointState position)."""
    a = bag.fields[topic][key]
    if a.ndim == 2 and a.shape[1] > j:
        return a[:, j]
    return np.full(a.shape[0], np.nan)  # one row per message, whatever its width


def accel_z(bag: BagLike) -> np.ndarray:
    """The IMU's vertical acceleration (m/s^2), one value per message: ``accel``'s z column, or
    the ``accel_z`` field a lean load kept instead (``vbench_bag.reader.ACCEL_Z``)."""
    f = bag.fields[contract.ACCELEROMETER.name]
    return f[ACCEL_Z] if ACCEL_Z in f else column(bag, contract.ACCELEROMETER.name, "accel", 2)


def _used(bag: BagLike, topic: str) -> np.ndarray:
    """The values of a stream that the analysis uses, one row per message."""
    if topic == contract.ACCELEROMETER.name:
        return accel_z(bag)[:, None]
    if topic == contract.DISPLACEMENT.name:
        return np.stack([column(bag, topic, "position", j) for j in (0, 1)], axis=1)
    return column(bag, topic, "position", 0)[:, None]


def findings_of(bag: BagLike, placements: dict[str, Placement]) -> Findings:
    """Per topic, the messages left off the grid and the run's own messages whose used values
    are NaN, infinite or missing (:data:`vbench_core.samplegrid.Findings`)."""
    out: Findings = {}
    for topic, p in placements.items():
        counts = _finding(bag, topic, p)
        if counts:
            out[topic] = counts
    return out


def _finding(bag: BagLike, topic: str, p: Placement) -> dict[str, int]:
    """One topic's :func:`findings_of` (nonzero counts only)."""
    kept = p.placed | p.around
    bad = ~np.all(np.isfinite(_used(bag, topic)), axis=1)
    counts = {**p.counts, "nonfinite": int(np.count_nonzero(bad & kept))}
    return {k: v for k, v in counts.items() if v}


def from_bag(bag: BagLike, settle_s: float = SETTLE_S, consume: bool = False) -> RecordedRun:
    """Indicators over the documented window, k_t and c_t read from the run's own metadata.

    Every stream is put on the run's own grid (:func:`run_clock`); the window ends early where
    the road's setpoints or the accelerometer's samples do (a run that stopped). With
    ``consume``, each stream's stamps and fields are dropped from ``bag`` once they are on the
    grid, so that a long run is never held twice (memory); ``bag`` is then empty.

    Raises:
        BagReadError: bad run metadata; samples missing, or NaN, in the analysis window.
        ValueError: a run not longer than the settle time.
    """
    run = bag.run
    clock = run_clock(bag)
    try:
        kt, ct = float(run["tyre_stiffness_n_per_m"]), float(run["tyre_damping_n_s_per_m"])
    except (KeyError, ValueError) as exc:
        raise BagReadError(f"'{bag.path}': run metadata lacks {exc}") from None
    fs, m_in, n_run = clock.fs_hz, int(run["ramp_in_samples"]), int(run["run_samples"])
    sp_name = contract.ACTUATOR_SETPOINT.name
    places: dict[str, Placement] = {}
    findings: Findings = {}
    for t in list(bag.stamps):  # one stream at a time: with consume, memory holds one more
        p = places[t] = place(bag.stamps[t], clock, own=t == sp_name)
        if consume:
            del bag.stamps[t]
        counts = _finding(bag, t, p)
        if counts:
            findings[t] = counts
    acc_name, disp_name = contract.ACCELEROMETER.name, contract.DISPLACEMENT.name

    def grid(topic: str, key: str, j: int) -> np.ndarray:
        return places[topic].grid(column(bag, topic, key, j))

    def done(topic: str) -> None:
        if consume:
            bag.fields.pop(topic, None)

    road = grid(sp_name, "position", 0)
    done(sp_name)
    acc = places[acc_name].grid(accel_z(bag))
    saturated = {"accel": places[acc_name].grid(bag.fields[acc_name]["cov0"]) == -1.0}
    done(acc_name)
    wire, rod = grid(disp_name, "position", 0), grid(disp_name, "position", 1)
    saturated |= {"wire": grid(disp_name, "effort", 0) > 0.5}
    saturated |= {"rod": grid(disp_name, "effort", 1) > 0.5}
    if consume:
        bag.fields.clear()
    win = analysis_window(m_in, n_run, fs, settle_s)
    played = np.flatnonzero(places[sp_name].present)
    stop = min(
        win.stop,
        int(np.count_nonzero(places[acc_name].present)),
        int(played[-1]) + 1 if played.size else 0,
    )
    win = Window(win.start, max(stop, win.start + 1))
    for name, topic, arr in (
        ("accelerometer", acc_name, acc),
        ("pull-wire", disp_name, wire),
        ("pull-rod", disp_name, rod),
    ):
        require_window(bag.path, name, topic, arr, places[topic], win, findings)
    m = from_sensors(acc, wire, rod, fs, kt, ct, win)
    return RecordedRun(fs, win, m, acc, wire, rod, road, clock, places, findings, saturated)


def require_window(
    path: Any,
    name: str,
    topic: str,
    grid: np.ndarray,
    p: Placement,
    win: Window,
    findings: Findings,
) -> None:
    """Refuse a stream with samples missing, or NaN, in the window (one line: the bag, the
    stream, the count, and what was left off the grid).

    Raises:
        BagReadError: if any sample of ``grid[win]`` is missing or not finite.
    """
    present = p.present[win.slice]
    missing = int(np.count_nonzero(~present))
    if missing:
        left = describe({topic: findings[topic]}) if topic in findings else ""
        raise BagReadError(
            f"'{path}': {name} samples missing in the analysis window "
            f"({missing} of {present.size}" + (f"; {left})" if left else ")")
        )
    bad = int(np.count_nonzero(~np.isfinite(grid[win.slice])))
    if bad:
        raise BagReadError(
            f"'{path}': {topic}: {bad} {name} samples NaN or empty in the analysis window"
        )
