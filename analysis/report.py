"""The comparison report: ``report.md`` plus PNG figures (matplotlib, Agg backend).

Figures, one run per line (the first run of each suspension where runs are repeated):

- ``time_histories.png``: road, sprung acceleration, suspension deflection and tyre load over
  the first 10 s of the analysis window;
- ``psd.png``: PSD of the sprung acceleration and of the road, log-log;
- ``transmissibility.png``: |H1| from road displacement to sprung acceleration, and the
  coherence;
- ``comparison.png``: the three headline indicators as bars, normalised to the baseline, with
  the 95 % intervals where there are repeats (none drawn where n = 1);
- ``road.png``: the played road's Gd(n) against the ISO 8608 band of its fitted class.

Each figure has a title or a numbered caption; ``report.md`` opens with one line naming the
class, speed, high-pass, duration, seeds and analysis window, and gives bag paths relative to
the report's folder. Each run with events ends it with an "Event log" section: a table of its
events (time from the run's first sample, level, who, what).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from analysis.compare import HEADLINE, METRICS, SERIES_S, Comparison, RunSummary, table
from vbench_core.errors import VbenchError
from vbench_core.events import summary_line


def _first_runs(c: Comparison) -> list[RunSummary]:
    return [next(r for r in c.runs if r.suspension == s) for s in c.order]


def _fig(rows: int, cols: int = 1, h: float = 2.4):
    # matplotlib is heavy: imported only when a figure is drawn
    import matplotlib

    matplotlib.use("Agg")
    # matplotlib is heavy: imported only when a figure is drawn
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(rows, cols, figsize=(10, h * rows), squeeze=False)
    return plt, fig, ax


def _save(plt: object, fig: object, path: Path) -> Path:
    """Lay out, write (110 dpi) and close a figure; returns its path."""
    fig.tight_layout()  # type: ignore[attr-defined]
    fig.savefig(path, dpi=110)  # type: ignore[attr-defined]
    plt.close(fig)  # type: ignore[attr-defined]
    return path


def time_histories(c: Comparison, out: Path, span_s: float = SERIES_S) -> Path:
    """Road, acceleration, deflection and tyre load over the first ``span_s`` of the window."""
    plt, fig, ax = _fig(4, h=2.0)
    panels = [
        ("road", "road w (mm)", 1e3),
        ("accel", "sprung accel. (m/s²)", 1.0),
        ("deflection", "susp. deflection (mm)", 1e3),
        ("tyre_load", "tyre load (kN)", 1e-3),
    ]
    for r in _first_runs(c):
        t = r.series["t"]
        keep = t < t[0] + span_s
        for i, (key, label, scale) in enumerate(panels):
            ax[i, 0].plot(t[keep], r.series[key][keep] * scale, lw=0.7, label=r.suspension)
            ax[i, 0].set_ylabel(label)
    ax[-1, 0].set_xlabel("time from the first sample (s)")
    ax[0, 0].legend(loc="upper right", ncol=3, fontsize=8)
    for a in ax[:, 0]:
        a.grid(alpha=0.3)
    path = _save(plt, fig, out / "time_histories.png")
    return path


MIN_COHERENCE = 0.5
"""Below this coherence the transmissibility is drawn in grey: the road explains too little of
the response there for the ratio to be read."""


def _hz_ticks(a: object) -> None:
    """Frequency ticks as plain numbers (0.3, 1, 3, 10, 30 Hz), not powers of ten."""
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    a.xaxis.set_major_locator(FixedLocator([0.1, 0.3, 1, 3, 10, 30]))  # type: ignore[attr-defined]
    a.xaxis.set_major_formatter(ScalarFormatter())  # type: ignore[attr-defined]
    a.xaxis.set_minor_formatter(NullFormatter())  # type: ignore[attr-defined]


def spectra(c: Comparison, out: Path) -> tuple[Path, Path]:
    """PSDs, and the transmissibility with its coherence."""
    plt, fig, ax = _fig(2, h=3.0)
    for r in _first_runs(c):
        f, sp = r.spectra["f"], r.spectra
        band = (f > 0.1) & (f < 50)
        ax[0, 0].loglog(f[band], sp["psd_accel"][band], lw=0.8, label=r.suspension)
        ax[1, 0].loglog(f[band], sp["psd_road"][band], lw=0.8, label=r.suspension)
    ax[0, 0].set_ylabel("sprung accel. PSD ((m/s²)²/Hz)")
    ax[1, 0].set_ylabel("road PSD (m²/Hz)")
    ax[1, 0].set_xlabel("frequency (Hz)")
    ax[0, 0].legend(fontsize=8)
    for a in ax[:, 0]:
        a.grid(alpha=0.3, which="both")
        _hz_ticks(a)
    p1 = _save(plt, fig, out / "psd.png")
    plt, fig, ax = _fig(2, h=3.0)
    for r in _first_runs(c):
        f, sp = r.spectra["f"], r.spectra
        band = (f > 0.3) & (f < 30)
        # |H1| from displacement to acceleration over (2 pi f)^2: the dimensionless
        # displacement transmissibility
        tr = np.abs(sp["h1"][band]) / (2 * np.pi * f[band]) ** 2
        coh = sp["coherence"][band]
        (line,) = ax[0, 0].loglog(f[band], np.where(coh >= MIN_COHERENCE, tr, np.nan), lw=0.8)
        line.set_label(r.suspension)
        # where the coherence is low the estimate says little: drawn, but greyed
        ax[0, 0].loglog(f[band], np.where(coh < MIN_COHERENCE, tr, np.nan), lw=0.8, color="0.75")
        ax[1, 0].semilogx(f[band], coh, lw=0.8, label=r.suspension, color=line.get_color())
    ax[1, 0].axhline(MIN_COHERENCE, color="0.5", lw=0.6, ls="--")
    ax[0, 0].set_ylabel("|H1| / (2πf)² (-)")
    ax[1, 0].set_ylabel("coherence γ²")
    ax[1, 0].set_ylim(0, 1.05)
    ax[1, 0].set_xlabel("frequency (Hz)")
    ax[0, 0].legend(fontsize=8)
    for a in ax[:, 0]:
        a.grid(alpha=0.3, which="both")
        _hz_ticks(a)
    p2 = _save(plt, fig, out / "transmissibility.png")
    return p1, p2


def road(c: Comparison, out: Path) -> Path:
    """The played road's Gd(n) (the actuator setpoint's octave means, each run) against the ISO
    8608 band of its fitted class (half to twice the class's geometric mean, w = 2)."""
    from vbench_core import iso8608

    plt, fig, ax = _fig(1, h=3.6)
    a = ax[0, 0]
    r0 = c.runs[0]
    cls = r0.road_fit.road_class
    n = np.geomspace(*iso8608.BAND_CPM, 50)
    lo, hi = iso8608.class_bounds(cls)
    a.fill_between(
        n, iso8608.psd_model(n, lo), iso8608.psd_model(n, hi), color="0.85", label=f"class {cls}"
    )
    for r in _first_runs(c):
        f = r.road_fit
        a.loglog(f.n_octave, f.gd_octave_m3, "o-", ms=3, lw=0.8, label=f"{r.suspension} (played)")
    f0 = r0.road_fit
    a.loglog(n, iso8608.psd_model(n, f0.gd_n0_m3, f0.waviness), "k--", lw=0.7, label="fit")
    a.set_xlabel("spatial frequency n (cycles/m)")
    a.set_ylabel("Gd(n) (m³)")
    a.set_title("The played road against its ISO 8608 class")
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=8)
    path = _save(plt, fig, out / "road.png")
    return path


def bars(c: Comparison, out: Path) -> Path:
    """The headline indicators normalised to the baseline."""
    plt, fig, ax = _fig(1, h=3.6)
    metrics = [m for m in METRICS if m.key in HEADLINE]
    x = np.arange(len(metrics))
    width = 0.8 / len(c.order)
    for i, s in enumerate(c.order):
        base = [c.stats[c.baseline][m.key].mean for m in metrics]
        vals = [c.stats[s][m.key].mean / b for m, b in zip(metrics, base, strict=True)]
        ci = [c.stats[s][m.key].ci95 / b for m, b in zip(metrics, base, strict=True)]
        # an interval only where there are repeats: no bar of zero width passed off as one
        err = ci if all(math.isfinite(e) for e in ci) else None
        ax[0, 0].bar(x + i * width, vals, width, yerr=err, capsize=3 if err else 0, label=s)
    ax[0, 0].axhline(1.0, color="k", lw=0.6)
    ax[0, 0].set_xticks(x + width * (len(c.order) - 1) / 2, [m.label for m in metrics])
    ax[0, 0].set_ylabel(f"relative to {c.baseline}")
    ax[0, 0].set_title(f"The headline indicators relative to {c.baseline}")
    ax[0, 0].legend(fontsize=8)
    path = _save(plt, fig, out / "comparison.png")
    return path


def header_line(r0: RunSummary, c: Comparison) -> str:
    """One line with what sets the comparison: class, speed, high-pass, duration, seeds and the
    analysis window (the runs agree on all but the seeds: analysis.compare refuses otherwise)."""
    st = r0.setup
    road = st.get("road_class") or f"Gd(n0) {st.get('gd_n0_m3', '?')} m³"
    seeds = ", ".join(sorted({r.seed for r in c.runs}))
    hp = st.get("highpass_hz", "")
    return (
        f"**Class {road}, {r0.speed_kmh:g} km/h, high-pass {float(hp or 0):g} Hz, "
        f"{float(st.get('duration_s') or 'nan'):g} s, seed(s) {seeds}, analysis window "
        f"{r0.window_s[0]:g}–{r0.window_s[1]:g} s.**"
    )


def _relative(path: Path, out: Path) -> str:
    """``path`` as seen from the report's folder ``out`` (the report moves with its bags)."""
    try:
        return os.path.relpath(Path(path).resolve(), Path(out).resolve())
    except ValueError:  # another drive (Windows)
        return str(path)


def _cell(text: str) -> str:
    """Text as one markdown table cell: pipes escaped, line breaks as spaces."""
    return " ".join(text.split()).replace("|", "\\|")


def event_log(r: RunSummary, out: Path) -> list[str]:
    """A run's "Event log" section (markdown lines; none for a run without events): a table of
    time (s from the run's first sample), level, who and what."""
    if not r.events:
        return []
    lines = [
        "",
        f"## Event log: {r.suspension}, seed {r.seed}",
        "",
        f"`{_relative(r.path, out)}`: {summary_line(r.events)}; times from the run's first sample.",
        "",
        "| time (s) | level | who | what |",
        "|---:|---|---|---|",
    ]
    for row in r.event_rows():
        lines.append(
            f"| {row['stamp_s']:.3f} | {row['level']} | {_cell(row['who'])} | "
            f"{_cell(row['text'])} |"
        )
    return lines


def write_report(c: Comparison, out: Path) -> Path:
    """Write ``report.md`` and its figures into ``out`` (created; existing files refused)."""

    out.mkdir(parents=True, exist_ok=True)
    md = out / "report.md"
    if md.exists():
        raise VbenchError(f"'{md}' exists; refusing to overwrite it")
    th = time_histories(c, out)
    p_psd, p_tr = spectra(c, out)
    bar = bars(c, out)
    rd = road(c, out)
    r0 = c.runs[0]
    n = {s: c.stats[s]["rms_accel"].n for s in c.order}
    intervals = (
        "± is the 95 % confidence half-width (Student t) over the repeats."
        if all(k >= 2 for k in n.values())
        else "n = "
        + ", ".join(f"{k} ({s})" for s, k in n.items())
        + ": no interval where n = 1 (one run says nothing of the scatter)."
    )
    lines = [
        "# vbench comparison",
        "",
        header_line(r0, c),
        "",
        f"Baseline `{c.baseline}`. Analysis window {r0.window_s[0]:g}–{r0.window_s[1]:g} s "
        "from the first sample (the run after the settle time, `--settle-s`; ramps "
        "excluded), means removed. Changes are (x − baseline) / baseline, on every row that "
        f"has one. {intervals}",
        "",
        table(c, markdown=True),
        "",
        *[f"> **{r.recovered}**\n" for r in c.runs if r.recovered],
        f"![comparison]({bar.name})",
        "",
        f"*Figure 1. The three headline indicators of each suspension relative to "
        f"`{c.baseline}`{'' if intervals.startswith('±') else ' (no interval: n = 1)'}.*",
        "",
        "## The road",
        "",
        f"![road]({rd.name})",
        "",
        f"*Figure 2. The played road's displacement PSD Gd(n) (octave means of the actuator "
        f"setpoint) against ISO 8608's class {r0.road_fit.road_class} band (half to twice its "
        f"Gd(n0), w = 2); fitted Gd(n0) {r0.road_fit.gd_n0_m3 * 1e6:.0f}e-6 m³, free w "
        f"{r0.road_fit.free_waviness:.2f}.*",
        "",
        "## Time histories",
        "",
        f"![time histories]({th.name})",
        "",
        f"*Figure 3. Road, sprung acceleration, suspension deflection and tyre load over the "
        f"first {SERIES_S:g} s of the analysis window (the first run of each suspension).*",
        "",
        "## Spectra",
        "",
        f"![PSD]({p_psd.name})",
        "",
        "*Figure 4. Welch PSD of the sprung acceleration and of the road (actuator setpoint).*",
        "",
        f"![transmissibility]({p_tr.name})",
        "",
        "*Figure 5. Transmissibility from the road displacement (actuator setpoint) to the "
        "sprung acceleration, H1 = Pxy / Pxx, shown as |H1| / (2πf)², with the coherence; "
        f"grey where the coherence is below {MIN_COHERENCE:g}.*",
        "",
        "## Runs",
        "",
        "| bag | suspension | seed | fitted road class | Gd(n0) (1e-6 m³) | free w |",
        "|---|---|---|---|---|---|",
    ]
    for r in c.runs:
        f = r.road_fit
        lines.append(
            f"| `{_relative(r.path, out)}` | {r.suspension} | {r.seed} | {f.road_class} | "
            f"{f.gd_n0_m3 * 1e6:.0f} | {f.free_waviness:.2f} |"
        )
    for r in c.runs:
        lines += event_log(r, out)
    md.write_text("\n".join(lines) + "\n")
    return md
