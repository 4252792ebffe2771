"""Compare recorded runs in the shape of the paper's Table 9 (pure numpy/scipy; no ROS).

Each bag is reduced to a :class:`RunSummary`: the indicators over the analysis window of
:mod:`vbench_core.indicators` (the stationary run after a 5 s settle; ramps excluded; means
removed), from the sensor readings only:

- RMS sprung acceleration, and its ISO 2631-1 Wk-weighted RMS (filtered from the start of the
  record, so the filter's transient is outside the window);
- RMS suspension dynamic deflection (pull-wire);
- RMS tyre dynamic load ``k_t Δx_t + c_t Δẋ_t`` from the pull-rod, with k_t and c_t read from
  the run's own metadata;
- peaks, crest factors, and the share of the window in saturation (accelerometer and both
  displacement sensors);
- the road as played (the actuator setpoint) fitted back to an ISO 8608 class;
- the operator's event log (``contract.EVENTS``), its times from the run's first sample.

Runs are grouped by suspension. With repeats (several bags of one suspension), each metric is
the mean with a 95 % confidence interval (Student t, n − 1 degrees of freedom). Change against
the baseline is ``(x − base) / base`` in per cent: negative is a reduction. Runs that are
compared must share the road class and speed, and every suspension must have been run on the
same set of seeds (the study's common-road rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from analysis.recorded import FIELDS_READ, RecordedRun, from_bag, require_window
from analysis.spectra import psd, transmissibility
from analysis.weighting import wk_weighted
from vbench_bag.events import read_events
from vbench_bag.reader import BagReadError, load, recovery_note, require_constants
from vbench_core import contract, iso8608
from vbench_core.errors import VbenchError
from vbench_core.events import Event, level_name, since_s, summary_line
from vbench_core.indicators import (
    SETTLE_S,
    crest_factor,
    peak,
    rms,
    saturation_share,
    tyre_load_from_rod,
    tyre_rate,
)
from vbench_core.iso8608 import IsoFit
from vbench_core.safety import tyre_lifted
from vbench_core.samplegrid import Findings


@dataclass(frozen=True)
class Metric:
    """A row of the table: key, label, unit as printed, scale from SI to that unit."""

    key: str
    label: str
    unit: str
    scale: float = 1.0
    digits: int = 4
    change: bool = True
    """Whether the table shows its change against the baseline (not for the road's fit)."""


METRICS: tuple[Metric, ...] = (
    Metric("rms_accel", "RMS sprung acceleration", "m/s²"),
    Metric("wk_rms_accel", "Wk-weighted RMS acceleration", "m/s²"),
    Metric("rms_deflection", "RMS suspension dynamic deflection", "mm", 1e3),
    Metric("rms_tyre_load", "RMS tyre dynamic load", "N", 1.0, 5),
    Metric("rms_tyre_load_spring", "RMS tyre load, k_t x deflection", "N", 1.0, 5),
    Metric("peak_accel", "Peak sprung acceleration", "m/s²"),
    Metric("crest_accel", "Crest factor, acceleration", "-", 1.0, 3),
    Metric("peak_deflection", "Peak suspension deflection", "mm", 1e3),
    Metric("peak_tyre_load", "Peak tyre dynamic load", "N", 1.0, 5),
    Metric("sat_accel", "Accelerometer saturated", "%", 100.0, 2),
    Metric("sat_wire", "Pull-wire saturated", "%", 100.0, 2),
    Metric("sat_rod", "Pull-rod saturated", "%", 100.0, 2),
    Metric("end_stop", "Specimen on its end stops", "%", 100.0, 2),
    Metric("lift_off", "Tyre lifted off", "%", 100.0, 2),
    Metric("road_gd_n0", "Road Gd(n0), fitted", "1e-6 m³", 1e6, change=False),
)
HEADLINE = ("rms_accel", "rms_deflection", "rms_tyre_load")


SERIES_S = 10.0
"""Time histories kept per run (s from the window's start): the report's span; a run's
memory does not grow with its length beyond it."""


@dataclass
class RunSummary:
    """One bag reduced to its indicators, plus what the report plots (SI units)."""

    path: Path
    suspension: str
    seed: str
    road: str
    speed_kmh: float
    fs_hz: int
    values: dict[str, float]
    road_fit: IsoFit
    window_s: tuple[float, float]
    series: dict[str, np.ndarray] = field(repr=False)
    """The first :data:`SERIES_S` of the window: time (s), road, acceleration, deflection and
    tyre load."""
    spectra: dict[str, np.ndarray] = field(repr=False)
    recovered: str | None = None  # the warning line of a bag that 'bag recover' repaired
    findings: Findings = field(default_factory=dict)
    """Messages left off the run's sample grid, or not numbers (``samplegrid.Findings``)."""
    setup: dict[str, str] = field(default_factory=dict)
    """What sets the road played and the analysis (:data:`SETUP_FIELDS`), as text: runs that
    are compared must agree on every one."""
    events: tuple[Event, ...] = ()
    """The operator's event log, in stamp order (:func:`vbench_bag.events.read_events`)."""
    t0_ns: int = 0
    """The stamp of the run's first sample (ns): the events' times count from it."""

    def event_rows(self) -> list[dict[str, Any]]:
        """The events as JSON-ready rows: ``stamp_s`` (s from the run's first sample; negative
        before it), ``level`` (its name), ``who`` and ``text``."""
        return [
            {
                "stamp_s": since_s(e, self.t0_ns),
                "level": level_name(e.level),
                "who": e.who,
                "text": e.text,
            }
            for e in self.events
        ]


SETUP_FIELDS = (
    ("road_class", "road class", ""),
    ("gd_n0_m3", "Gd(n0)", " m^3"),
    ("speed_kmh", "speed", " km/h"),
    ("highpass_hz", "high-pass", " Hz"),
    ("method", "generation method", ""),
    ("duration_s", "duration", " s"),
    ("band_cpm", "band", " cycles/m"),
    ("drive_sha256", "drive file", ""),
    ("fs_hz", "sample rate", " Hz"),
    ("window_s", "analysis window", " s"),
)
"""The run-metadata fields (and the analysis window) that change the road or the analysis,
with their names and units as the refusal prints them. The seed is apart: suspensions must be
run on the same set of seeds, and repeats differ in it."""
MIN_WINDOW_S = 20.0
"""Below this analysis window (s) the report warns: the RMS values scatter, and Welch segments
of a quarter of the window cannot resolve the body mode (about 1 Hz)."""
MAX_WAVINESS_OFF = 0.3
"""A played road whose fitted waviness w is this far from ISO 8608's 2 is not the class its
label says (the report warns)."""


def summarise(path: str | Path, seg_s: float = 20.0, settle_s: float = SETTLE_S) -> RunSummary:
    """Load one bag and compute its indicators, spectra and road fit; the analysis window is the
    run after ``settle_s`` (s; ramps excluded)."""
    bag = load(path, FIELDS_READ)
    require_constants(bag)
    run, bag_path, recovered = bag.run, bag.path, recovery_note(bag)
    rec = from_bag(bag, settle_s=settle_s, consume=True)  # the messages: from here on, grids
    fs, window, metrics, findings = rec.fs_hz, rec.window, rec.metrics, rec.findings
    t0_ns = int(rec.clock.t0_ns)
    sp_name = contract.ACTUATOR_SETPOINT.name
    require_window(
        bag_path, "setpoint", sp_name, rec.road_m, rec.placements[sp_name], window, findings
    )
    win = window.slice
    saturated = {f"sat_{k}": saturation_share(v[win]) for k, v in rec.saturated.items()}
    specimen = specimen_shares(run, rec.wire_m[win], rec.rod_m[win], fs)
    kt, ct = float(run["tyre_stiffness_n_per_m"]), float(run["tyre_damping_n_s_per_m"])
    speed_kmh = float(run.get("speed_kmh", "nan"))
    a, w, wire = rec.accel_z[win], rec.road_m[win], rec.wire_m[win]
    f_t = tyre_load_from_rod(rec.rod_m[win], fs, kt, ct)
    wk = wk_weighted(_wk_record(bag_path, rec), fs)[win]  # filtered from the record's start
    dz = wire - wire.mean()
    n = a.size
    # what the report plots (one sample past SERIES_S, its cut being t < t[0] + SERIES_S),
    # copied; then only the road and the acceleration are kept, for the spectra (memory)
    head = slice(0, min(n, round(SERIES_S * fs) + 1))
    t = np.arange(head.stop) / fs + window.start / fs
    series = {"road": w, "accel": a, "deflection": dz, "tyre_load": f_t}
    series = {"t": t} | {k: v[head].copy() for k, v in series.items()}
    wk_rms, peak_dz, peak_f_t = rms(wk), peak(dz), peak(f_t)
    del rec, wire, f_t, wk, dz
    seg = min(seg_s, n / fs / 4)  # at least 4 segments (7 with overlap) on short runs
    speed = speed_kmh / 3.6
    # the played road is high-passed (the run's highpass_hz): fit above 3x that corner
    hp = float(run.get("highpass_hz", "0") or 0.0)
    n_lo, n_hi = iso8608.BAND_CPM
    lo = max(n_lo, 3.0 * hp / speed, 1.0 / (seg * speed)) if speed > 0 else n_lo
    road_fit = iso8608.fit(w, fs, speed, band=(lo, n_hi), seg_s=seg)
    f, p_a = psd(a, fs, seg)
    _, p_w = psd(w, fs, seg)
    _, h1, coh = transmissibility(w, a, fs, seg)
    values = {
        "rms_accel": metrics.rms_accel_mps2,
        "wk_rms_accel": wk_rms,
        "rms_deflection": metrics.rms_deflection_m,
        "rms_tyre_load": metrics.rms_tire_load_n,
        "rms_tyre_load_spring": metrics.rms_tire_load_spring_n,
        "peak_accel": peak(a),
        "crest_accel": crest_factor(a),
        "peak_deflection": peak_dz,
        "peak_tyre_load": peak_f_t,
        **saturated,
        **specimen,
        "road_gd_n0": road_fit.gd_n0_m3,
    }
    return RunSummary(
        path=bag_path,
        suspension=run.get("suspension", Path(path).name),
        seed=run.get("seed", "?"),
        road=run.get("road", "?"),
        speed_kmh=speed_kmh,
        fs_hz=fs,
        values=values,
        road_fit=road_fit,
        window_s=(window.start / fs, window.stop / fs),
        series=series,
        spectra={"f": f, "psd_accel": p_a, "psd_road": p_w, "h1": h1, "coherence": coh},
        recovered=recovered,
        findings=findings,
        setup={
            **{k: run.get(k, "") for k, _, _ in SETUP_FIELDS if k != "window_s"},
            "window_s": f"{window.start / fs:g}-{window.stop / fs:g}",
        },
        events=tuple(read_events(path)),
        t0_ns=t0_ns,
    )


def specimen_shares(
    run: dict[str, str], wire_m: np.ndarray, rod_m: np.ndarray, fs_hz: float
) -> dict[str, float]:
    """Share of the window (0-1) with the specimen on its end stops (the pull-wire's travel from
    its static reading beyond ``end_stop_travel_m``) and with the tyre lifted off
    (:func:`vbench_core.safety.tyre_lifted` on the pull-rod's extension and its filtered rate):
    the supervisor's criteria, on the travels and static readings the run's metadata records.
    A check the run did not make (0, or absent: a bag recorded before the metadata carried them)
    gives no value, shown as "–"."""
    out: dict[str, float] = {}
    try:
        stop, lift = float(run["end_stop_travel_m"]), float(run["static_tyre_deflection_m"])
        tau = float(run["tyre_time_constant_s"])
        w0, r0 = float(run["wire_offset_m"]), float(run["rod_offset_m"])
    except (KeyError, ValueError):
        return out
    if stop > 0.0:
        out["end_stop"] = float((np.abs(wire_m - w0) > stop).mean())
    if lift > 0.0:
        ext = rod_m - r0
        out["lift_off"] = float(tyre_lifted(ext, tyre_rate(ext, fs_hz), lift, tau).mean())
    return out


def _wk_record(bag_path: Path, rec: RecordedRun) -> np.ndarray:
    """The accelerometer from the record's start to the end of its samples that follow the
    window without a break, for the causal Wk filter (m/s^2).

    Raises:
        BagReadError: samples missing or NaN before the window's end.
    """
    acc = rec.accel_z
    bad = np.flatnonzero(~np.isfinite(acc))
    early = int(np.count_nonzero(bad < rec.window.stop))
    if early:
        raise BagReadError(
            f"'{bag_path}': {contract.ACCELEROMETER.name}: {early} samples "
            "missing or NaN in the record before the analysis window ends (the "
            "Wk filter runs from its start)"
        )
    after = bad[bad >= rec.window.stop]
    return acc[: int(after[0]) if after.size else acc.size]


@dataclass(frozen=True)
class Stat:
    """Mean over repeats with its 95 % confidence half-width (nan for one run)."""

    mean: float
    ci95: float
    n: int
    values: tuple[float, ...]


def stat(values: list[float]) -> Stat:
    """Mean and Student-t 95 % half-width."""
    from scipy.stats import t as student

    x = np.asarray(values, dtype=float)
    if x.size == 0:  # a metric that no run of the group carries
        return Stat(math.nan, math.nan, 0, ())
    if x.size < 2:
        return Stat(float(x.mean()), math.nan, int(x.size), tuple(x.tolist()))
    half = float(student.ppf(0.975, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size))
    return Stat(float(x.mean()), half, int(x.size), tuple(x.tolist()))


@dataclass
class Comparison:
    """Runs grouped by suspension, with per-metric statistics and changes vs the baseline."""

    runs: list[RunSummary]
    order: list[str]
    baseline: str
    stats: dict[str, dict[str, Stat]]
    change_pct: dict[str, dict[str, float]]
    differences: list[str] = field(default_factory=list)
    """The road or analysis fields the runs differ in (allowed by the caller), as
    :func:`setup_differences` names them; empty when they agree."""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: runs (with their events), groups (mean, ci95, n, values in SI) and
        changes (%)."""
        return {
            "baseline": self.baseline,
            "suspensions": self.order,
            "runs": [
                {
                    "bag": str(r.path),
                    "suspension": r.suspension,
                    "seed": r.seed,
                    "road": r.road,
                    "road_fit_class": r.road_fit.road_class,
                    "recovered": r.recovered,
                    **r.values,
                    "findings": r.findings,
                    "events": r.event_rows(),
                }
                for r in self.runs
            ],
            "groups": {
                s: {
                    k: {
                        "mean": None if math.isnan(v.mean) else v.mean,
                        "ci95": None if math.isnan(v.ci95) else v.ci95,
                        "n": v.n,
                        "values": list(v.values),
                    }
                    for k, v in d.items()
                }
                for s, d in self.stats.items()
            },
            "change_pct_vs_baseline": self.change_pct,
        }


def setup_differences(runs: list[RunSummary]) -> list[str]:
    """Each road or analysis field (:data:`SETUP_FIELDS`) on which the runs differ, as
    ``name (value, value, ...)`` with its unit; empty when they agree."""
    out = []
    for key, name, unit in SETUP_FIELDS:
        vals = sorted({_setup_value(r.setup.get(key, "")) for r in runs})
        if len(vals) > 1:
            shown = ", ".join(v if v else "none" for v in vals)
            out.append(f"{name} ({shown}{unit})")
    return out


def _setup_value(text: str) -> str:
    """A setup field as compared and shown: a number to 9 significant digits (15 km/h is one
    speed, however it was stored), anything else as it is."""
    try:
        return f"{float(text):.9g}"
    except ValueError:
        return text


def warnings(runs: list[RunSummary]) -> list[str]:
    """The lines a careful reader needs before trusting the figures: a short analysis window,
    a played road that does not fit its class's waviness."""
    out = []
    for r in runs:
        span = r.window_s[1] - r.window_s[0]
        if span < MIN_WINDOW_S:
            out.append(
                f"warning: '{r.path}': the analysis window is {span:g} s (under "
                f"{MIN_WINDOW_S:g} s): its RMS values scatter and its spectra cannot resolve the "
                "body mode"
            )
        w = r.road_fit.free_waviness
        if abs(w - 2.0) > MAX_WAVINESS_OFF:
            out.append(
                f"warning: '{r.path}': the played road fits waviness w = {w:.2f}, not ISO "
                f"8608's 2: it is not class {r.road_fit.road_class} in the standard's sense"
            )
    return out


def event_lines(runs: list[RunSummary]) -> list[str]:
    """One line per run that has events, for the text output after the table:
    ``events: N (E errors, F e-stops) in '<bag>'``; none for a run without events."""
    return [f"{summary_line(r.events)} in '{r.path}'" for r in runs if r.events]


def compare(
    runs: list[RunSummary], baseline: str | None = None, allow_different_roads: bool = False
) -> Comparison:
    """Group, check the common-road rule, and compute statistics and changes.

    Raises:
        VbenchError: no runs; a bag given twice; runs that differ in a road or analysis field
            (unless ``allow_different_roads``); suspensions not run on the same seeds; a
            baseline that is not among them.
    """
    if not runs:
        raise VbenchError("nothing to compare")
    seen: dict[Path, Path] = {}
    for r in runs:
        key = Path(r.path).resolve()
        if key in seen:
            raise VbenchError(f"'{r.path}' is given twice: a run counts once (repeats are runs)")
        seen[key] = r.path
    differ = setup_differences(runs)
    if differ and not allow_different_roads:
        raise VbenchError(
            f"runs on different roads or analyses cannot be compared: they differ in "
            f"{'; '.join(differ)} (--allow-different-roads compares them anyway)"
        )
    order: list[str] = []
    for r in runs:
        if r.suspension not in order:
            order.append(r.suspension)
    seeds = {s: sorted(r.seed for r in runs if r.suspension == s) for s in order}
    if len({tuple(v) for v in seeds.values()}) > 1:
        raise VbenchError(f"suspensions were not run on the same road seeds: {seeds}")
    base = baseline or ("hp_original" if "hp_original" in order else order[0])
    if base not in order:
        raise VbenchError(f"baseline {base!r} is not among the runs ({', '.join(order)})")
    stats = {
        s: {
            m.key: stat([r.values[m.key] for r in runs if r.suspension == s and m.key in r.values])
            for m in METRICS
        }
        for s in order
    }
    change = {
        s: {
            m.key: 100.0
            * (stats[s][m.key].mean - stats[base][m.key].mean)
            / stats[base][m.key].mean
            if stats[base][m.key].mean
            else math.nan
            for m in METRICS
            if stats[s][m.key].n and stats[base][m.key].n  # a metric no run carries: none
        }
        for s in order
    }
    return Comparison(runs, order, base, stats, change, differ)


def _fmt(x: float, m: Metric) -> str:
    if math.isnan(x):
        return "–"
    v = x * m.scale
    return f"{v:.{m.digits}g}"


def _fitted_class(f: IsoFit) -> str:
    """The fitted class, with its free waviness where that is not ISO 8608's w = 2 (+/- 0.3):
    the label alone would say more than the road."""
    w = f.free_waviness
    return f.road_class + (f" (w {w:.2f})" if abs(w - 2.0) > MAX_WAVINESS_OFF else "")


def table(c: Comparison, markdown: bool = False) -> str:
    """Table 9 layout: a row per metric, a column per suspension, changes vs the baseline."""
    head = ["metric", *c.order]
    rows = []
    for m in METRICS:
        cells = [f"{m.label} ({m.unit})"]
        for s in c.order:
            st = c.stats[s][m.key]
            cell = _fmt(st.mean, m)
            if not math.isnan(st.ci95):
                cell += f" ± {_fmt(st.ci95, m)}"
            change = c.change_pct[s].get(m.key, math.nan)
            if s != c.baseline and m.change and math.isfinite(change):  # every row with one
                cell += f" ({change:+.1f} %)"
            cells.append(cell)
        rows.append(cells)
    fits = ["Road class, fitted"] + [
        "/".join(sorted({_fitted_class(r.road_fit) for r in c.runs if r.suspension == s}))
        for s in c.order
    ]
    rows.append(fits)
    n = ["Runs (seeds)"] + [
        f"{c.stats[s]['rms_accel'].n} ({', '.join(r.seed for r in c.runs if r.suspension == s)})"
        for s in c.order
    ]
    rows.append(n)
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    out = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
    out.append("  ".join("-" * w for w in widths))
    out += ["  ".join(x.ljust(w) for x, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(out)
