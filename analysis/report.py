"""The comparison report: ``report.md`` plus PNG figures (matplotlib, Agg backend).

Figures, one run per line (the first run of each suspension where runs are repeated):

- ``time_histories.png``: road, sprung acceleration, suspension deflection and tyre load over
  the first 10 s of the analysis window;
- ``psd.png``: PSD of the sprung acceleration and of the road, log-log;
- ``transmissibility.png``: |H1| from road displacement to sprung acceleration, and the
  coherence;
- ``comparison.png``: the three headline indicators as bars, normalised to the baseline, with
  the 95 % intervals where there are repeats.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from analysis.compare import HEADLINE, METRICS, SERIES_S, Comparison, RunSummary, table
from vbench_core.errors import VbenchError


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
    fig.tight_layout()
    path = out / "time_histories.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    fig.tight_layout()
    p1 = out / "psd.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)
    plt, fig, ax = _fig(2, h=3.0)
    for r in _first_runs(c):
        f, sp = r.spectra["f"], r.spectra
        band = (f > 0.3) & (f < 30)
        # |H1| from displacement to acceleration over (2 pi f)^2: the dimensionless
        # displacement transmissibility
        tr = np.abs(sp["h1"][band]) / (2 * np.pi * f[band]) ** 2
        ax[0, 0].loglog(f[band], tr, lw=0.8, label=r.suspension)
        ax[1, 0].semilogx(f[band], sp["coherence"][band], lw=0.8, label=r.suspension)
    ax[0, 0].set_ylabel("|H1| / (2πf)² (-)")
    ax[1, 0].set_ylabel("coherence γ²")
    ax[1, 0].set_ylim(0, 1.05)
    ax[1, 0].set_xlabel("frequency (Hz)")
    ax[0, 0].legend(fontsize=8)
    for a in ax[:, 0]:
        a.grid(alpha=0.3, which="both")
    fig.tight_layout()
    p2 = out / "transmissibility.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    return p1, p2


def bars(c: Comparison, out: Path) -> Path:
    """The headline indicators normalised to the baseline."""
    plt, fig, ax = _fig(1, h=3.6)
    metrics = [m for m in METRICS if m.key in HEADLINE]
    x = np.arange(len(metrics))
    width = 0.8 / len(c.order)
    for i, s in enumerate(c.order):
        base = [c.stats[c.baseline][m.key].mean for m in metrics]
        vals = [c.stats[s][m.key].mean / b for m, b in zip(metrics, base, strict=True)]
        err = [
            c.stats[s][m.key].ci95 / b if not math.isnan(c.stats[s][m.key].ci95) else 0.0
            for m, b in zip(metrics, base, strict=True)
        ]
        ax[0, 0].bar(x + i * width, vals, width, yerr=err, capsize=3, label=s)
    ax[0, 0].axhline(1.0, color="k", lw=0.6)
    ax[0, 0].set_xticks(x + width * (len(c.order) - 1) / 2, [m.label for m in metrics])
    ax[0, 0].set_ylabel(f"relative to {c.baseline}")
    ax[0, 0].legend(fontsize=8)
    fig.tight_layout()
    path = out / "comparison.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_report(c: Comparison, out: Path) -> Path:
    """Write ``report.md`` and its figures into ``out`` (created; existing files refused)."""

    out.mkdir(parents=True, exist_ok=True)
    md = out / "report.md"
    if md.exists():
        raise VbenchError(f"'{md}' exists; refusing to overwrite it")
    th = time_histories(c, out)
    p_psd, p_tr = spectra(c, out)
    bar = bars(c, out)
    r0 = c.runs[0]
    lines = [
        "# vbench comparison",
        "",
        f"Road: {r0.road} (ISO 8608), seeds {', '.join(sorted({r.seed for r in c.runs}))}; "
        f"baseline `{c.baseline}`. Analysis window {r0.window_s[0]:g}–{r0.window_s[1]:g} s "
        "from the first sample (the run after a 5 s settle; ramps excluded), means removed. "
        "Changes are (x − baseline) / baseline; ± is the 95 % confidence half-width over "
        "repeats.",
        "",
        table(c, markdown=True),
        "",
        *[f"> **{r.recovered}**\n" for r in c.runs if r.recovered],
        f"![comparison]({bar.name})",
        "",
        "## Time histories",
        "",
        f"![time histories]({th.name})",
        "",
        "## Spectra",
        "",
        f"![PSD]({p_psd.name})",
        "",
        "Transmissibility from the road displacement (actuator setpoint) to the sprung "
        "acceleration, H1 = Pxy / Pxx, shown as |H1| / (2πf)², with the coherence:",
        "",
        f"![transmissibility]({p_tr.name})",
        "",
        "## Runs",
        "",
        "| bag | suspension | seed | fitted road class | Gd(n0) (1e-6 m³) | free w |",
        "|---|---|---|---|---|---|",
    ]
    for r in c.runs:
        f = r.road_fit
        lines.append(
            f"| `{r.path}` | {r.suspension} | {r.seed} | {f.road_class} | "
            f"{f.gd_n0_m3 * 1e6:.0f} | {f.free_waviness:.2f} |"
        )
    md.write_text("\n".join(lines) + "\n")
    return md
