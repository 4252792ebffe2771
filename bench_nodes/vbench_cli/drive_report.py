"""``vbench drive iterate``'s report: ``errors.csv``, ``report.md`` and its two figures
(the error against iteration; the target and the best drive's response, whole, zoomed, and
their spectra)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from analysis.drive_iteration import rel_rms_error
from analysis.frf import CHANNELS
from analysis.spectra import psd

PSD_BAND_HZ = (0.5, 15.0)
"""Band of the target/response PSD comparison (Hz)."""
PSD_SEG_S = 8.0
"""Welch segment of that comparison (s): 0.125 Hz lines, 15 segments on a 64 s record."""


def write_report(
    args: argparse.Namespace,
    it: Any,
    channel: str,
    target: np.ndarray,
    best_y: np.ndarray,
    rows: list[dict[str, Any]],
) -> dict[str, Any]:
    """Write errors.csv, report.md and its figures (errors.png, overlay.png); return the JSON
    summary."""
    fs = args.fs
    f, p_t = psd(target, fs, PSD_SEG_S)
    _, p_y = psd(best_y, fs, PSD_SEG_S)
    sel = (f >= PSD_BAND_HZ[0]) & (f <= PSD_BAND_HZ[1])
    db = 10.0 * np.log10(p_y[sel] / p_t[sel])
    i_db = int(np.argmax(np.abs(db)))
    best = it.best
    final = rel_rms_error(target, best_y)
    (args.out / "errors.csv").write_text(
        "iteration,rms_error\n" + "".join(f"{i},{e:.6f}\n" for i, e in enumerate(it.errors))
    )
    overlay, err_png = _figures(
        args.out, target, best_y, fs, (f, p_t, p_y), channel, it.errors, best, args.goal
    )
    unit = CHANNELS[channel][1]
    md = [
        f"# Drive iteration: {args.suspension}, target {args.target.name} ({channel}, {unit})",
        "",
        f"Mode: {'offline (simulator)' if args.offline else 'vbench run --drive'}; "
        f"gain {args.gain:g}; inverse band {args.band_lo_hz:g}-{args.band_hi_hz:g} Hz; "
        f"regularisation {args.reg:g}; FRF {args.frf}.",
        "",
        "| iteration | relative RMS error |",
        "|---|---|",
        *[f"| {i}{' (best)' if i == best else ''} | {e:.4f} |" for i, e in enumerate(it.errors)],
        "",
        f"Stopped: {it.stop_reason}.",
        "",
        f"PSD of the response against the target over {PSD_BAND_HZ[0]:g}-{PSD_BAND_HZ[1]:g} "
        f"Hz: within {abs(db[i_db]):.2f} dB (largest at {f[sel][i_db]:.3g} Hz).",
        "",
        f"![Relative RMS error against iteration]({err_png.name})",
        "",
        f"*Figure 1. Relative RMS error of each drive's response against the target; the dashed "
        f"line is the goal ({args.goal:g}), the square the best drive ({best}).*",
        "",
        f"![Target and response]({overlay.name})",
        "",
        f"*Figure 2. Target and the best drive's response: the whole record, a {ZOOM_S:g} s "
        f"window around the target's largest excursion (shaded above), and their PSDs with the "
        f"compared band ({PSD_BAND_HZ[0]:g}-{PSD_BAND_HZ[1]:g} Hz) shaded.*",
        "",
    ]
    report = args.out / "report.md"
    report.write_text("\n".join(md))
    return {
        "target": str(args.target),
        "channel": channel,
        "suspension": args.suspension,
        "mode": "offline" if args.offline else ("hardware" if args.hardware else "ros"),
        "iterations": rows,
        "best_iteration": best,
        "best_drive": str(args.out / "best_drive.csv"),
        "final_rms_error": final,
        "converged": final <= args.goal,
        "stop_reason": it.stop_reason,
        "psd_max_abs_db": float(abs(db[i_db])),
        "psd_band_hz": list(PSD_BAND_HZ),
        "report": str(report),
    }


ZOOM_S = 5.0
"""Length of the overlay's zoomed window (s): centred on the target's largest excursion."""


def zoom_window(target: np.ndarray, fs: int, length_s: float = ZOOM_S) -> tuple[int, int]:
    """Sample range [i0, i1) of the overlay's zoomed window: ``length_s`` (at most the record)
    centred on the target's largest excursion from its mean, kept inside the record."""
    n = min(target.size, max(1, round(length_s * fs)))
    centre = int(np.argmax(np.abs(target - target.mean())))
    i0 = min(max(0, centre - n // 2), target.size - n)
    return i0, i0 + n


def _figures(
    out: Path,
    target: np.ndarray,
    y: np.ndarray,
    fs: int,
    spectra: tuple[np.ndarray, np.ndarray, np.ndarray],
    channel: str,
    errors: list[float],
    best: int,
    goal: float,
) -> tuple[Path, Path]:
    """``overlay.png`` (the whole record, a zoomed window and the spectra, labelled) and
    ``errors.png`` (relative RMS error against iteration, with the goal)."""
    # matplotlib is heavy: imported only when the figures are drawn
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f, p_t, p_y = spectra
    unit = CHANNELS[channel][1]
    t = np.arange(target.size) / fs
    yt, yy = target - target.mean(), y - y.mean()
    i0, i1 = zoom_window(target, fs)
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(9, 10))
    ax1.plot(t, yt, lw=0.6, label="target")
    ax1.plot(t, yy, lw=0.6, alpha=0.8, label=f"response to drive {best} (best)")
    ax1.axvspan(t[i0], t[i1 - 1], color="grey", alpha=0.2, label="zoomed below")
    ax1.set(xlabel="t (s)", ylabel=f"{channel} ({unit})", title="Time history, whole record")
    ax1.legend(loc="upper right", fontsize=8)
    ax2.plot(t[i0:i1], yt[i0:i1], lw=1.0, label="target")
    ax2.plot(t[i0:i1], yy[i0:i1], lw=1.0, ls="--", label=f"response to drive {best} (best)")
    ax2.set(
        xlabel="t (s)",
        ylabel=f"{channel} ({unit})",
        title=f"Zoom: {t[i1 - 1] - t[i0]:.1f} s around the target's largest excursion",
    )
    ax2.legend(loc="upper right", fontsize=8)
    sel = (f > 0) & (f <= 30)
    ax3.semilogy(f[sel], p_t[sel], label="target PSD")
    ax3.semilogy(f[sel], p_y[sel], alpha=0.8, label=f"response PSD (drive {best})")
    ax3.axvspan(*PSD_BAND_HZ, color="grey", alpha=0.12, label="compared band")
    ax3.set(
        xlabel="f (Hz)",
        ylabel=f"PSD ({unit})²/Hz",
        title=f"Spectra (Welch, {PSD_SEG_S:g} s segments)",
    )
    ax3.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    overlay = out / "overlay.png"
    fig.savefig(overlay, dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    k = np.arange(len(errors))
    ax.semilogy(k, errors, "o-", label="relative RMS error")
    ax.semilogy([best], [errors[best]], "s", ms=10, mfc="none", label=f"best (drive {best})")
    ax.axhline(goal, color="k", ls="--", lw=0.8, label=f"goal {goal:g}")
    ax.set(
        xlabel="iteration (drive)",
        ylabel="relative RMS error (-)",
        title="Error against iteration",
        xticks=k,
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    err_png = out / "errors.png"
    fig.savefig(err_png, dpi=110)
    plt.close(fig)
    return overlay, err_png
