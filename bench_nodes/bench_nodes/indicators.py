"""The study's indicators, in one place (pure numpy/scipy): from true states, from sensor
readings and from a recorded bag, over one analysis window, with one tyre-load formula and one
rate filter. ``vbench simulate --json``, ``compare``, the agreement check (``python -m
analysis.agreement``), the optimiser and the viewer call it.

Analysis window: the stationary run segment, minus a settle time at its start (default 5 s,
for the suspension's transient after the ramp-in); the ramps are excluded. Every RMS is taken
after removing the window's mean; peak and crest factor are taken about the mean too.

Tyre dynamic load from the pull-rod sensor: ``F = k_t dx_t + c_t dx_t'`` with ``dx_t`` the tyre
compression (minus the rod's mean-removed reading). It is also reported as the spring term
alone, ``k_t dx_t`` (``rms_tire_load_spring_n``): what the study converts from its pull-rod
("the tire dynamic displacement was converted into tire dynamic load", section 3.3). The rate
is the derivative of the reading after a zero-phase 4th-order Butterworth low-pass at 30 Hz
(above wheel hop at 7 Hz and the road band at 15 km/h), so that sensor noise is not
differentiated into the load.

Entry points: :func:`from_states` (the simulator's true states), :func:`from_sensors` (sensor
readings on the sample grid), :func:`from_bag` (a loaded bag: its streams put on the run's own
sample grid by their stamps, :mod:`bench_nodes.samplegrid`, with what was left off it as
findings; k_t and c_t from the run's own metadata).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from scipy.signal import butter, sosfiltfilt

from bench_nodes import contract
from bench_nodes.errors import BagReadError
from bench_nodes.samplegrid import (
    NS,
    Findings,
    Placement,
    SampleClock,
    describe,
    find_origin,
    place,
)

SETTLE_S = 5.0
TYRE_RATE_LOWPASS_HZ = 30.0


@dataclass(frozen=True)
class Window:
    """Sample range [start, stop) of the analysis window."""

    start: int
    stop: int

    @property
    def slice(self) -> slice:
        """As a slice."""
        return slice(self.start, self.stop)


def analysis_window(ramp_in: int, n_run: int, fs_hz: float, settle_s: float = SETTLE_S) -> Window:
    """The run segment after ``settle_s`` (samples counted from the first ramp-in sample)."""
    if not settle_s >= 0.0:  # also NaN: a negative settle would reach back into the ramp-in
        raise ValueError(f"settle time must be >= 0 s, got {settle_s:g}")
    settle = round(settle_s * fs_hz)
    if settle >= n_run:
        raise ValueError(f"settle time {settle_s:g} s is not shorter than the run")
    return Window(ramp_in + settle, ramp_in + n_run)


def rms(x: np.ndarray) -> float:
    """Mean-removed RMS."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean((x - x.mean()) ** 2)))


@dataclass
class RunningRms:
    """:func:`rms` of a stream, one sample at a time (Welford's update: no cancellation when
    the mean is large against the spread): the live figures of a run (the supervisor's status,
    the progress line), in the samples' units."""

    n: int = 0
    mean: float = 0.0
    m2: float = 0.0  # sum of squared deviations from the running mean

    def add(self, x: float) -> None:
        """Add one sample."""
        self.n += 1
        d = x - self.mean
        self.mean += d / self.n
        self.m2 += d * (x - self.mean)

    @property
    def value(self) -> float:
        """The mean-removed RMS of the samples so far (``nan`` before the first)."""
        return math.sqrt(self.m2 / self.n) if self.n else math.nan


def tyre_compression_from_rod(rod_m: np.ndarray) -> np.ndarray:
    """Dynamic tyre compression (m) from a pull-rod reading (tyre extension + offset, m)."""
    return -(np.asarray(rod_m, dtype=float) - np.mean(rod_m))


def tyre_load_from_rod(rod_m: np.ndarray, fs_hz: float, k_t: float, c_t: float) -> np.ndarray:
    """Dynamic tyre load (N) from a pull-rod reading (tyre extension + offset, m)."""
    comp = tyre_compression_from_rod(rod_m)
    sos = butter(4, TYRE_RATE_LOWPASS_HZ, fs=fs_hz, output="sos")
    rate = np.gradient(sosfiltfilt(sos, comp), 1.0 / fs_hz)
    return k_t * comp + c_t * rate


@dataclass(frozen=True)
class RunMetrics:
    """The three indicators (SI units)."""

    rms_accel_mps2: float
    rms_deflection_m: float
    rms_tire_load_n: float
    rms_tire_load_spring_n: float = float("nan")
    """k_t times the tyre's dynamic compression alone (no damper term)."""

    def as_dict(self, suffix: str = "") -> dict[str, float]:
        """Keys ``rms_accel_mps2``, ``rms_deflection_m``, ``rms_tire_load_n``,
        ``rms_tire_load_spring_n`` (+ suffix)."""
        return {
            f"rms_accel_mps2{suffix}": self.rms_accel_mps2,
            f"rms_deflection_m{suffix}": self.rms_deflection_m,
            f"rms_tire_load_n{suffix}": self.rms_tire_load_n,
            f"rms_tire_load_spring_n{suffix}": self.rms_tire_load_spring_n,
        }


def spring_tyre_load(k_t: float, tyre_deflection_m: np.ndarray) -> np.ndarray:
    """The tyre load's spring term (N) from the simulator's tyre deflection (m, extension
    positive): ``k_t`` times the compression, for :func:`from_states`'s ``tyre_spring_n``."""
    return -k_t * np.asarray(tyre_deflection_m, dtype=float)


def from_states(
    a_s: np.ndarray,
    deflection: np.ndarray,
    f_tyre: np.ndarray,
    w: Window,
    tyre_spring_n: np.ndarray | None = None,
) -> RunMetrics:
    """Indicators from true states over the window; ``tyre_spring_n`` is k_t times the tyre
    compression (N), for the spring-only tyre load."""
    s = w.slice
    spring = rms(tyre_spring_n[s]) if tyre_spring_n is not None else float("nan")
    return RunMetrics(rms(a_s[s]), rms(deflection[s]), rms(f_tyre[s]), spring)


def from_sensors(
    accel_z: np.ndarray,
    wire_m: np.ndarray,
    rod_m: np.ndarray,
    fs_hz: float,
    k_t: float,
    c_t: float,
    w: Window,
) -> RunMetrics:
    """Indicators from sensor readings over the window (tyre load via the pull-rod)."""
    s = w.slice
    load = tyre_load_from_rod(rod_m[s], fs_hz, k_t, c_t)
    spring = k_t * tyre_compression_from_rod(rod_m[s])
    return RunMetrics(rms(accel_z[s]), rms(wire_m[s]), rms(load), rms(spring))


def _signal(x: np.ndarray) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"expected a non-empty 1-D signal, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("signal contains NaN or infinite samples")
    return a


def peak(x: np.ndarray) -> float:
    """Largest absolute deviation from the mean, ``max |x - mean(x)|``, in the unit of ``x``.

    Raises:
        ValueError: on an empty, non-1-D or non-finite signal.
    """
    a = _signal(x)
    return float(np.max(np.abs(a - a.mean())))


def crest_factor(x: np.ndarray) -> float:
    """Crest factor ``peak(x) / rms(x - mean(x))`` (dimensionless): sqrt(2) for a sine.

    Raises:
        ValueError: on a bad signal, or a constant one (zero RMS, crest factor undefined).
    """
    a = _signal(x)
    d = a - a.mean()
    rms = float(np.sqrt(np.mean(d * d)))
    if rms == 0.0:
        raise ValueError("crest factor is undefined for a constant signal (zero RMS)")
    return float(np.max(np.abs(d))) / rms


def saturation_share(flags: np.ndarray) -> float:
    """Fraction of samples flagged as saturated (dimensionless, 0-1).

    Args:
        flags: one flag per sample, bool or 0/1 numbers.

    Raises:
        ValueError: if ``flags`` is empty, not 1-D, or holds values other than 0 and 1.
    """
    f = np.asarray(flags)
    if f.ndim != 1 or f.size == 0:
        raise ValueError(f"expected a non-empty 1-D flag array, got shape {f.shape}")
    if f.dtype != bool:
        v = f.astype(float)
        if not np.all((v == 0.0) | (v == 1.0)):
            raise ValueError("saturation flags must be bool or 0/1, found other values")
        f = v == 1.0
    return float(np.count_nonzero(f)) / f.size


@dataclass(frozen=True)
class RecordedRun:
    """A bag's streams on the sample index of the run (its own road's clock), its metrics, and
    what was left off that grid (:mod:`bench_nodes.samplegrid`). Grids hold ``clock.n``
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


class BagLike(Protocol):
    """What :func:`from_bag` reads of a loaded bag (``analysis.bagread.Bag``)."""

    path: Any
    run: dict[str, str]
    stamps: dict[str, np.ndarray]
    fields: dict[str, dict[str, np.ndarray]]


def run_clock(bag: BagLike) -> SampleClock:
    """The run's sample clock: rate and samples (ramp-in + run + ramp-out) from the run
    record, origin at the first stamp of the road's own setpoints
    (:func:`bench_nodes.samplegrid.find_origin`).

    Raises:
        BagReadError: the run record lacks a key or is out of range, or there is no setpoint.
    """
    from bench_nodes.drive import MAX_SAMPLES
    from bench_nodes.road import MAX_RAMP_S

    run = bag.run
    try:
        fs = int(run["fs_hz"])
        m_in, n_run = int(run["ramp_in_samples"]), int(run["run_samples"])
        m_out = int(run.get("ramp_out_samples", "0"))
    except (KeyError, ValueError) as exc:
        raise BagReadError(f"'{bag.path}': run metadata lacks {exc}") from None
    ramp_max = MAX_RAMP_S * fs
    if not (0 < fs <= NS and 0 <= m_in <= ramp_max and 0 <= m_out <= ramp_max
            and 0 < n_run <= MAX_SAMPLES):  # fmt: skip
        raise BagReadError(f"'{bag.path}': run metadata out of range (fs_hz {fs}, samples "
                           f"{m_in} + {n_run} + {m_out})")  # fmt: skip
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
    return np.full(bag.stamps[topic].size, np.nan)


def _used(bag: BagLike, topic: str) -> np.ndarray:
    """The values of a stream that the analysis uses, one row per message."""
    if topic == contract.ACCELEROMETER.name:
        return column(bag, topic, "accel", 2)[:, None]
    if topic == contract.DISPLACEMENT.name:
        return np.stack([column(bag, topic, "position", j) for j in (0, 1)], axis=1)
    return column(bag, topic, "position", 0)[:, None]


def findings_of(bag: BagLike, placements: dict[str, Placement]) -> Findings:
    """Per topic, the messages left off the grid and the run's own messages whose used values
    are NaN, infinite or missing (:data:`bench_nodes.samplegrid.Findings`)."""
    out: Findings = {}
    for topic, p in placements.items():
        kept = p.placed | p.around
        bad = ~np.all(np.isfinite(_used(bag, topic)), axis=1)
        counts = {**p.counts, "nonfinite": int(np.count_nonzero(bad & kept))}
        counts = {k: v for k, v in counts.items() if v}
        if counts:
            out[topic] = counts
    return out


def from_bag(bag: BagLike, settle_s: float = SETTLE_S) -> RecordedRun:
    """Indicators over the documented window, k_t and c_t read from the run's own metadata.

    Every stream is put on the run's own grid (:func:`run_clock`); the window ends early where
    the road's setpoints or the accelerometer's samples do (a run that stopped).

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
    places = {t: place(s, clock, own=t == sp_name) for t, s in bag.stamps.items()}
    findings = findings_of(bag, places)
    acc_name, disp_name = contract.ACCELEROMETER.name, contract.DISPLACEMENT.name
    road = places[sp_name].grid(column(bag, sp_name, "position", 0))
    acc = places[acc_name].grid(column(bag, acc_name, "accel", 2))
    wire = places[disp_name].grid(column(bag, disp_name, "position", 0))
    rod = places[disp_name].grid(column(bag, disp_name, "position", 1))
    win = analysis_window(m_in, n_run, fs, settle_s)
    played = np.flatnonzero(places[sp_name].present)
    stop = min(win.stop, int(np.count_nonzero(places[acc_name].present)),
               int(played[-1]) + 1 if played.size else 0)  # fmt: skip
    win = Window(win.start, max(stop, win.start + 1))
    for name, topic, arr in (("accelerometer", acc_name, acc), ("pull-wire", disp_name, wire),
                             ("pull-rod", disp_name, rod)):  # fmt: skip
        require_window(bag.path, name, topic, arr, places[topic], win, findings)
    m = from_sensors(acc, wire, rod, fs, kt, ct, win)
    return RecordedRun(fs, win, m, acc, wire, rod, road, clock, places, findings)


def require_window(path: Any, name: str, topic: str, grid: np.ndarray, p: Placement,
                   win: Window, findings: Findings) -> None:  # fmt: skip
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
        raise BagReadError(f"'{path}': {topic}: {bad} {name} samples NaN or empty in the "
                           "analysis window")  # fmt: skip
