"""Recorded runs side by side in the Rerun viewer (``vbench view``): builds and logs; no ROS.

Every bag goes into one recording (application id ``vbench``) with a blueprint that overlays
the runs. ``<run>`` is the run's name (``run_names``): the suspension name by default, with
``_seed<seed>`` added where two runs would share a name (then ``_2``, ``_3``, ... if needed),
reduced to ``[A-Za-z0-9_.-]``.

| entity path | archetype | index | content (unit) |
| --- | --- | --- | --- |
| /runs/<run>/road | Scalars | sample_time | road w: actuator setpoint position (m) |
| /runs/<run>/actuator | Scalars | sample_time | actuator feedback position (m) |
| /runs/<run>/sprung_accel | Scalars | sample_time | sprung-mass vertical acceleration (m/s²) |
| /runs/<run>/deflection | Scalars | sample_time | pull-wire, window mean removed (m) |
| /runs/<run>/tyre_load | Scalars | sample_time | tyre load from the pull-rod, mean removed (N) |
| /runs/<run>/psd/sprung_accel | BarChart | f (Hz) | PSD of the sprung accel. ((m/s²)²/Hz) |
| /runs/<run>/psd/road | BarChart | f (Hz) | PSD of the road setpoint (m²/Hz) |
| /runs/<run>/transmissibility | BarChart | f (Hz) | abs(H1), road to sprung acceleration (1) |
| /runs/<run>/events | TextLog | sample_time | the operator's event log: ``who: what``, its level |
| /info/<run> | TextDocument | static | the run's metadata (markdown) |
| /comparison | TextDocument | static | the three RMS indicators per run (markdown) |

Each time-series entity also holds a static SeriesLines (the run's name and colour, the same
colour in every view). Means are removed over the analysis window, so the RMS of a plotted
series over that window is its indicator in ``/comparison``. The tyre load is
``vbench_core.indicators.tyre_load_from_rod`` with k_t and c_t from the run's metadata.

Blueprint (sent with the recording): one TimeSeriesView per time-series quantity, the runs
overlaid; a BarChartView per spectrum; tabs with the comparison and each run's info page, and,
when a run has events, an event-log TextLogView of every run's.

Events (``contract.EVENTS``, read by :func:`vbench_bag.events.read_events`) are logged at
their own stamps on ``sample_time``, so a press lines up with the samples around it (one before
the run's first sample has a negative time); the Log levels map to Rerun's (``LEVELS``: fatal,
an e-stop, is CRITICAL). A run without events has no ``events`` entity.

Output: with ``--rrd`` an .rrd file; without, the native viewer (``rerun`` beside this
interpreter, else on PATH) is started detached on port ``VIEWER_PORT``, or the one already
listening there is reused. No display, or a viewer that exits at start, is a ``ViewerError``.

Indexes. ``sample_time`` is a duration timeline: the sample stamp minus the stamp of the run's
first setpoint sample (sample index 0), so runs recorded at different times overlay. Spectra are
not put on a timeline: a Rerun 0.41 TimeSeriesView plots against the one timeline selected in the
time panel, so a ``frequency_hz`` timeline would blank either the time views or the spectrum
views. They are static BarCharts whose abscissa is the frequency (Hz), one bar per Welch bin
(bar width = bin spacing), from 2 Δf (outside the Hann main lobe around 0 Hz) to
``SPECTRUM_MAX_HZ``.

Spectra and the transmissibility are taken over the analysis window of ``vbench_core.indicators``
(the stationary run after the settle time), on full-rate data: Welch, Hann window, 50 % overlap,
segments of ``SEGMENT_SAMPLES`` or the largest power of two that is at most half the window.
The transmissibility is the H1 estimate ``S_xa / S_xx`` from the road acceleration x (the second
difference of the road setpoint w) to the sprung acceleration a: dimensionless, 1 for a rigid
link; only bins with coherence >= ``MIN_COHERENCE`` are kept (so none above the road's band).
The setpoint is the noise-free input H1 assumes; the estimate includes the actuator's tracking.

Decimation (``--decimate N``) keeps every Nth sample of the time series only (no anti-alias
filter: it is for display). Default: 1 with ``--rrd``; for the live viewer, the smallest N that
keeps each series at or under ``LIVE_MAX_POINTS`` points.
"""

from __future__ import annotations

import contextlib
import math
import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np

from analysis import spectra
from analysis.recorded import FIELDS_READ, accel_z, column, from_bag, require_window
from analysis.rerun_viewer import VIEWER_BIND as VIEWER_BIND  # re-exported: `vbench run` too
from analysis.rerun_viewer import (
    VIEWER_PORT,
    VIEWER_START_S,
    ViewerError,
    spawn_viewer,
    viewer_executable,
)
from vbench_bag.events import read_events
from vbench_bag.reader import Bag, load, recovery_note
from vbench_core import contract, events
from vbench_core.events import Event
from vbench_core.indicators import RunMetrics, Window, tyre_load_from_rod
from vbench_core.samplegrid import Findings, describe

if TYPE_CHECKING:
    import rerun as rr
    import rerun.blueprint as rrb

APPLICATION_ID = "vbench"
TIMELINE = "sample_time"
SPECTRUM_MAX_HZ = 30.0  # above wheel hop (~10 Hz) and the road band at bench speeds
SEGMENT_SAMPLES = 4096  # 4.1 s at 1 kHz: 0.24 Hz bins
MIN_COHERENCE = 0.5  # transmissibility bins below it are dropped
LIVE_MAX_POINTS = 200_000
NAME_BY = ("suspension", "road", "seed", "bag")

# Time-series quantities: (entity leaf, view title)
QUANTITIES: tuple[tuple[str, str], ...] = (
    ("road", "Road setpoint w (m)"),
    ("actuator", "Actuator feedback position (m)"),
    ("sprung_accel", "Sprung-mass acceleration (m/s²)"),
    ("deflection", "Suspension dynamic deflection (m)"),
    ("tyre_load", "Tyre dynamic load (N)"),
)
SPECTRA: tuple[tuple[str, str], ...] = (
    ("psd/sprung_accel", "PSD sprung acceleration ((m/s²)²/Hz) vs f (Hz)"),
    ("psd/road", "PSD road setpoint (m²/Hz) vs f (Hz)"),
    ("transmissibility", "Transmissibility road → sprung acceleration (1) vs f (Hz)"),
)
PALETTE: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
)
_LONG_KEYS = ("suspension_yaml",)  # shown as a YAML block on the info page
EVENTS_LEAF = "events"
LEVELS: dict[int, str] = {
    events.DEBUG: "DEBUG",
    events.INFO: "INFO",
    events.WARN: "WARN",
    events.ERROR: "ERROR",
    events.FATAL: "CRITICAL",
}
"""The Log levels as Rerun's ``TextLogLevel`` names; a level between two takes the lower."""


@dataclass(frozen=True)
class Spectrum:
    """A one-sided spectrum: bin frequencies (Hz) and values (unit of the quantity)."""

    freq_hz: np.ndarray
    value: np.ndarray


@dataclass(frozen=True)
class RunView:
    """One run, ready to log: time series on their sample stamps, spectra and metadata."""

    name: str
    bag_path: Path
    run: dict[str, str]
    fs_hz: int
    window: Window
    metrics: RunMetrics
    series: dict[str, tuple[np.ndarray, np.ndarray]]  # leaf -> (time since t0 (ns), values)
    spectra: dict[str, Spectrum]  # leaf -> spectrum
    findings: Findings = field(default_factory=dict)  # left off the grid (samplegrid)
    events: tuple[Event, ...] = ()  # the operator's event log, in stamp order
    t0_ns: int = 0  # the stamp of the run's first sample (ns): sample_time 0


@dataclass(frozen=True)
class _Named:
    path: Path
    run: dict[str, str]


def welch_segment(n: int) -> int:
    """Welch segment length (samples) for a record of ``n`` samples."""
    if n < 16:
        raise ValueError(f"{n} samples are too few for a spectrum")
    return min(SEGMENT_SAMPLES, 1 << int(math.log2(n // 2)))


def psd(x: np.ndarray, fs_hz: float) -> Spectrum:
    """One-sided Welch PSD of ``x`` (unit²/Hz) over the bins that ``vbench view`` shows
    (:func:`analysis.spectra.psd` with this view's segment length)."""
    f, p = spectra.psd(x, fs_hz, welch_segment(x.size) / fs_hz)
    keep = _band(f)
    return Spectrum(f[keep], p[keep])


def _band(f: np.ndarray) -> np.ndarray:
    """Bins from 2 Δf (outside the Hann main lobe around 0 Hz) up to ``SPECTRUM_MAX_HZ``."""
    return (f >= 2 * f[1]) & (f <= SPECTRUM_MAX_HZ)


def transmissibility(road_m: np.ndarray, accel_mps2: np.ndarray, fs_hz: float) -> Spectrum:
    """abs(H1), H1 = S_xa / S_xx from road acceleration x to sprung acceleration a: unitless.

    x is the second central difference of the road ``road_m`` (m) times fs², within 0.3 % of the
    true second derivative up to 30 Hz at 1 kHz. (H1 from w itself, divided by (2πf)², scatters
    more at low f on roads whose displacement spectrum falls as 1/f².) Only bins with a
    coherence of at least ``MIN_COHERENCE`` are kept: above the road's band the input carries
    no power and the ratio is noise.
    """
    x = np.diff(road_m, 2) * fs_hz**2
    a = accel_mps2[1:-1]
    f, s_xx, s_aa, s_xa, _ = spectra.cross_spectra(x, a, fs_hz, welch_segment(x.size) / fs_hz)
    h1, coh = spectra.h1_coherence(s_xx, s_aa, s_xa)
    keep = _band(f) & (coh >= MIN_COHERENCE)
    return Spectrum(f[keep], np.abs(h1[keep]))


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "run"


class Named(Protocol):
    """What :func:`run_names` reads of a bag: its path and its run metadata."""

    @property
    def path(self) -> Path: ...

    @property
    def run(self) -> dict[str, str]: ...


def run_names(bags: Sequence[Named], name_by: str = "suspension") -> list[str]:
    """Entity-path names of the runs: ``name_by`` (a metadata key, or ``bag`` for the folder),
    then ``_seed<seed>`` where names clash, then ``_2``, ``_3``, ... where they still do."""
    if name_by not in NAME_BY:
        raise ValueError(f"name_by must be one of {NAME_BY}, got {name_by!r}")

    def base(b: Named) -> str:
        if name_by == "bag":
            folder = b.path.parent if b.path.suffix == ".mcap" else b.path
            return _safe(folder.name)
        return _safe(b.run.get(name_by, "") or "run")

    names = [base(b) for b in bags]
    names = [
        f"{n}_seed{_safe(b.run.get('seed', '?'))}"
        if names.count(n) > 1 and name_by != "seed"
        else n
        for n, b in zip(names, bags, strict=True)
    ]
    out: list[str] = []
    for n in names:
        k, cand = 1, n
        while cand in out:
            k += 1
            cand = f"{n}_{k}"
        out.append(cand)
    return out


def rerun_level(level: int) -> str:
    """A Log level as a Rerun ``TextLogLevel`` name (:data:`LEVELS`; below DEBUG: TRACE)."""
    below = [v for k, v in LEVELS.items() if k <= level]
    return below[-1] if below else "TRACE"


def prepare(bag: Bag, name: str, consume: bool = False, event_log: Sequence[Event] = ()) -> RunView:
    """Everything ``vbench view`` logs for one bag: the time series hold the run's own
    messages (placed on its sample grid, or a bench stream's before and after the run) with
    finite values; what was left off the grid is on the info page. With ``consume``, each
    stream's messages are dropped from ``bag`` once its series is made (memory).
    ``event_log``: the bag's events (:func:`vbench_bag.events.read_events`).

    Raises:
        BagReadError: the bag lacks run metadata or samples in its analysis window.
    """

    rec = from_bag(bag)
    fs, t0, win = rec.fs_hz, rec.clock.t0_ns, rec.window
    kt = float(bag.run["tyre_stiffness_n_per_m"])
    ct = float(bag.run["tyre_damping_n_s_per_m"])

    def own(topic: str, *values: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """(stamps - t0 (ns), in the window, values) of the run's own messages with finite
        values."""
        p = rec.placements[topic]
        keep = (p.placed | p.around) & np.all(np.isfinite(np.stack(values, axis=1)), axis=1)
        k = p.k[keep]
        out = (
            bag.stamps[topic][keep] - t0,
            (k >= win.start) & (k < win.stop),
            [v[keep] for v in values],
        )
        if consume:
            del bag.stamps[topic], bag.fields[topic]
        return out

    sp_name, fb_name = contract.ACTUATOR_SETPOINT.name, contract.ACTUATOR_FEEDBACK.name
    acc_name, d_name = contract.ACCELEROMETER.name, contract.DISPLACEMENT.name
    sp_t, _, (road,) = own(sp_name, column(bag, sp_name, "position", 0))
    fb_t, _, (actuator,) = own(fb_name, column(bag, fb_name, "position", 0))
    acc_t, _, (accel,) = own(acc_name, accel_z(bag))
    d_t, d_win, (wire, rod) = own(d_name, *(column(bag, d_name, "position", j) for j in (0, 1)))
    wire = wire - np.mean(wire[d_win])
    load = tyre_load_from_rod(rod, fs, kt, ct)
    load = load - np.mean(load[d_win])
    series = {
        "road": (sp_t, road),
        "actuator": (fb_t, actuator),
        "sprung_accel": (acc_t, accel),
        "deflection": (d_t, wire),
        "tyre_load": (d_t, load),
    }
    require_window(
        bag.path, "setpoint", sp_name, rec.road_m, rec.placements[sp_name], win, rec.findings
    )
    road_w = rec.road_m[win.slice]
    acc_w = rec.accel_z[win.slice]
    spectra = {
        "psd/sprung_accel": psd(acc_w, fs),
        "psd/road": psd(road_w, fs),
        "transmissibility": transmissibility(road_w, acc_w, fs),
    }
    return RunView(
        name,
        bag.path,
        dict(bag.run),
        fs,
        win,
        rec.metrics,
        series,
        spectra,
        rec.findings,
        tuple(event_log),
        int(t0),
    )


def comparison_markdown(runs: Sequence[RunView]) -> str:
    """The three RMS indicators of each run, then what each run was, as markdown tables."""
    lines = [
        "# RMS indicators (analysis window, mean removed)",
        "",
        "| run | RMS sprung accel (m/s²) | RMS deflection (mm) | RMS tyre load (N) |",
        "| --- | ---: | ---: | ---: |",
    ]
    for r in runs:
        m = r.metrics
        lines.append(
            f"| {r.name} | {m.rms_accel_mps2:.4f} | {m.rms_deflection_m * 1e3:.3f} "
            f"| {m.rms_tire_load_n:.1f} |"
        )
    lines += [
        "",
        "| run | suspension | road | speed (km/h) | seed | window (s) |",
        "| --- | --- | --- | ---: | ---: | --- |",
    ]
    for r in runs:
        speed = r.run.get("speed_kmh", "")
        with contextlib.suppress(ValueError):
            speed = f"{float(speed):.1f}"
        win = f"{r.window.start / r.fs_hz:g}–{r.window.stop / r.fs_hz:g}"
        lines.append(
            f"| {r.name} | {r.run.get('suspension', '')} | {r.run.get('road', '')} | {speed} "
            f"| {r.run.get('seed', '')} | {win} |"
        )
    return "\n".join(lines) + "\n"


def info_markdown(r: RunView) -> str:
    """A run's metadata as markdown: short values in a table, the suspension YAML as a block."""
    short = {k: v for k, v in r.run.items() if "\n" not in v and len(v) <= 120}
    lines = [f"# {r.name}", "", f"bag: `{r.bag_path}`", ""]
    if r.findings:
        lines += [
            f"Not used (left off the sample grid, or not numbers): {describe(r.findings)}.",
            "",
        ]
    lines += ["| key | value |", "| --- | --- |"]
    lines += [f"| {k} | {v.replace('|', '/')} |" for k, v in sorted(short.items())]
    for key in _LONG_KEYS:
        if key in r.run and key not in short:
            lines += ["", f"## {key}", "", "```yaml", r.run[key].rstrip(), "```"]
    rest = sorted(k for k in r.run if k not in short and k not in _LONG_KEYS)
    if rest:
        lines += ["", "Also in the bag's `vbench.run` record: " + ", ".join(rest) + "."]
    return "\n".join(lines) + "\n"


def build_blueprint(names: Sequence[str], with_events: bool = False) -> rrb.Blueprint:
    """Time-series views (runs overlaid), spectrum views, and the text pages (with
    ``with_events``, the event log of every run too).

    View contents list ``/runs/<run>/<quantity>`` for every run: Rerun 0.41 queries support a
    ``/**`` suffix only, no ``*`` inside a path.
    """
    # rerun is heavy and optional: imported only when something is logged
    import rerun.blueprint as rrb

    legend = rrb.PlotLegend(visible=True)
    time_views = [
        rrb.TimeSeriesView(
            origin="/runs",
            contents=[f"/runs/{n}/{leaf}" for n in names],
            name=title,
            plot_legend=legend,
        )
        for leaf, title in QUANTITIES
    ]
    spectrum_views = [
        rrb.BarChartView(
            origin="/runs",
            contents=[f"/runs/{n}/{leaf}" for n in names],
            name=title,
            plot_legend=legend,
        )
        for leaf, title in SPECTRA
    ]
    texts = [rrb.TextDocumentView(origin="/comparison", name="RMS comparison")]
    texts += [rrb.TextDocumentView(origin=f"/info/{n}", name=f"info: {n}") for n in names]
    if with_events:
        texts.append(
            rrb.TextLogView(
                origin="/runs",
                contents=[f"/runs/{n}/{EVENTS_LEAF}" for n in names],
                name="event log",
            )
        )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*time_views, name="time histories"),
            rrb.Vertical(*spectrum_views, rrb.Tabs(*texts, active_tab=0), name="spectra"),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="paused"),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
    )


def log_runs(rec: rr.RecordingStream, runs: Sequence[RunView], decimate: int) -> None:
    """Log every run (columnar, every ``decimate``-th sample) and the comparison page."""
    # rerun is heavy and optional: imported only when something is logged
    import rerun as rr

    if decimate < 1:
        raise ValueError(f"decimate must be >= 1, got {decimate}")
    for i, r in enumerate(runs):
        color = PALETTE[i % len(PALETTE)]
        for leaf, _ in QUANTITIES:
            path = f"/runs/{r.name}/{leaf}"
            t_ns, values = r.series[leaf]
            rec.log(path, rr.SeriesLines(colors=[color], names=[r.name]), static=True)
            rec.send_columns(
                path,
                indexes=[rr.TimeColumn(TIMELINE, duration=t_ns[::decimate].astype("m8[ns]"))],
                columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values[::decimate])),
            )
        for leaf, _ in SPECTRA:
            s = r.spectra[leaf]
            width = float(np.median(np.diff(s.freq_hz))) if s.freq_hz.size > 1 else 1.0
            rec.log(
                f"/runs/{r.name}/{leaf}",
                rr.BarChart(
                    s.value, abscissa=s.freq_hz, widths=np.full(s.value.size, width), color=color
                ),
                static=True,
            )
        if r.events:
            rec.send_columns(
                f"/runs/{r.name}/{EVENTS_LEAF}",
                indexes=[
                    rr.TimeColumn(
                        TIMELINE,
                        duration=np.array([e.stamp_ns - r.t0_ns for e in r.events], "m8[ns]"),
                    )
                ],
                columns=rr.TextLog.columns(
                    text=[f"{e.who}: {e.text}" for e in r.events],
                    level=[rerun_level(e.level) for e in r.events],
                ),
            )
        rec.log(
            f"/info/{r.name}",
            rr.TextDocument(info_markdown(r), media_type=rr.MediaType.MARKDOWN),
            static=True,
        )
    rec.log(
        "/comparison",
        rr.TextDocument(comparison_markdown(runs), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )


def default_decimate(runs: Sequence[RunView], save: bool) -> int:
    """1 with --rrd; else the smallest N keeping each series <= ``LIVE_MAX_POINTS`` points."""
    if save or not runs:
        return 1
    longest = max(t.size for r in runs for t, _ in r.series.values())
    return max(1, math.ceil(longest / LIVE_MAX_POINTS))


def view(
    bags: Sequence[str | Path],
    save: Path | None = None,
    decimate: int | None = None,
    name_by: str = "suspension",
    force: bool = False,
) -> list[RunView]:
    """Load the bags and log them as one recording to ``save`` (.rrd) or a spawned viewer.

    Raises:
        BagReadError: a bag is missing, corrupt or lacks run metadata.
        ViewerError: no viewer can be started, or ``save`` cannot be written.
    """

    if name_by not in NAME_BY:
        raise ValueError(f"name_by must be one of {NAME_BY}, got {name_by!r}")
    runs: list[RunView] = []
    for p in bags:  # one bag in memory at a time, with only the fields the view reads
        b = load(p, FIELDS_READ)
        note = recovery_note(b)
        if note:
            print(note, file=sys.stderr)
        runs.append(prepare(b, "", consume=True, event_log=read_events(p)))
        del b
    named = [_Named(r.bag_path, r.run) for r in runs]
    runs = [replace(r, name=n) for r, n in zip(runs, run_names(named, name_by), strict=True)]
    n = decimate if decimate is not None else default_decimate(runs, save is not None)
    if save is not None:
        if save.exists() and not force:
            raise ViewerError(f"'{save}' exists; refusing to overwrite it (use --force)")
        if not save.parent.is_dir():
            raise ViewerError(f"cannot write '{save}': no folder '{save.parent}'")
    else:
        spawn_viewer(viewer_executable())

    # rerun is heavy and optional: imported only when something is logged
    import rerun as rr

    rec = rr.RecordingStream(APPLICATION_ID)
    if save is not None:
        rec.save(save)
    else:
        rec.connect_grpc(f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy")
    rec.send_recording_name(" vs ".join(r.name for r in runs))
    rec.send_blueprint(build_blueprint([r.name for r in runs], any(r.events for r in runs)))
    log_runs(rec, runs, n)
    try:
        rec.flush(timeout_sec=VIEWER_START_S)
    except RuntimeError as exc:  # the bindings' error when the viewer does not take the data
        raise ViewerError(f"the Rerun viewer did not take the recording: {exc}") from None
    if save is not None:
        rec.disconnect()  # closes the file sink: writes the footer
    return runs
