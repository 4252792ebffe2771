"""Spectral analysis of road profiles: in-band RMS, ISO 8608 fit and class (pure numpy/scipy).

In-band sigma, edge convention: the record's periodogram has bins ``n_k = k / L`` whose cells
are ``[(k - 1/2) / L, (k + 1/2) / L]``. A bin counts with the fraction of its cell that lies
inside the band. Near 0.011 cycles/m one bin of a 200 s record at 10 km/h holds about 16 % of
the class variance, so counting edge bins whole or not at all would bias sigma by several per
cent; the fractional count is unbiased for any smooth PSD.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
from scipy.signal import welch

ISO_CLASS_LETTERS = "ABCDEFGH"
ISO_A_GD_N0_M3 = 16e-6
N0 = 0.1


def periodogram_variance(w_m: np.ndarray) -> np.ndarray:
    """Variance (m^2) carried by each rfft bin of a mean-removed record; bin 0 is zero."""
    x = np.asarray(w_m, dtype=float)
    n = x.size
    spec = sfft.rfft(x - x.mean())
    p = 2.0 * np.abs(spec) ** 2 / n**2
    p[0] = 0.0
    if n % 2 == 0:
        p[-1] /= 2.0
    return p


def band_fractions(n_bins: int, dn: float, n_lo: float, n_hi: float) -> np.ndarray:
    """Fraction of each bin's cell ``[k-1/2, k+1/2] * dn`` inside ``[n_lo, n_hi]``."""
    k = np.arange(n_bins, dtype=float)
    lo = np.maximum((k - 0.5) * dn, n_lo)
    hi = np.minimum((k + 0.5) * dn, n_hi)
    frac = np.clip((hi - lo) / dn, 0.0, 1.0)
    frac[0] = 0.0
    return frac


def band_sigma(
    w_m: np.ndarray, fs_hz: float, speed_mps: float, n_lo: float = 0.011, n_hi: float = 2.83
) -> float:
    """RMS (m) of a road record within the spatial band [n_lo, n_hi] (cycles/m)."""
    p = periodogram_variance(w_m)
    dn = fs_hz / (np.asarray(w_m).size * speed_mps)
    return math.sqrt(float(np.sum(p * band_fractions(p.size, dn, n_lo, n_hi))))


@dataclass(frozen=True)
class IsoFit:
    """A least-squares fit of ``log Gd(n) = log Gd(n0) - w log(n / n0)`` over the band."""

    gd_n0_m3: float
    waviness: float
    road_class: str
    n_c: np.ndarray  # band centres (cycles/m)
    gd_c: np.ndarray  # band-averaged PSD (m^3)


def classify(gd_n0_m3: float) -> str:
    """ISO 8608 class letter whose factor-4 range holds ``gd_n0_m3`` (geometric boundaries)."""
    idx = round(math.log(gd_n0_m3 / ISO_A_GD_N0_M3, 4.0))
    return ISO_CLASS_LETTERS[min(max(idx, 0), len(ISO_CLASS_LETTERS) - 1)]


def fit_iso(
    w_m: np.ndarray,
    fs_hz: float,
    speed_mps: float,
    n_lo: float = 0.011,
    n_hi: float = 2.83,
    bands_per_decade: int = 10,
) -> IsoFit:
    """Fit Gd(n0) and w to a record's PSD in the band.

    The periodogram (variance per bin / bin width) is averaged within log-spaced bands that lie
    fully inside ``[n_lo, n_hi]``; each band counts once in an ordinary least-squares line in
    log-log coordinates, and its abscissa is the mean of ``log n`` over its bins.
    """
    x = np.asarray(w_m, dtype=float)
    p = periodogram_variance(x)
    dn = fs_hz / (x.size * speed_mps)
    n = np.arange(p.size) * dn
    gd = p / dn
    edges = np.logspace(
        math.log10(n_lo), math.log10(n_hi), int(bands_per_decade * math.log10(n_hi / n_lo)) + 1
    )
    cells_in = ((n - 0.5 * dn) >= n_lo) & ((n + 0.5 * dn) <= n_hi)
    n_c, g_c = [], []
    for a, b in itertools.pairwise(edges):
        sel = cells_in & (n >= a) & (n < b)
        if np.any(sel):
            n_c.append(math.exp(float(np.mean(np.log(n[sel])))))
            g_c.append(float(np.mean(gd[sel])))
    if len(n_c) < 3:
        raise ValueError("record too short to fit a PSD over the band")
    ln = np.log(np.asarray(n_c) / N0)
    lg = np.log(np.asarray(g_c))
    slope, intercept = np.polyfit(ln, lg, 1)
    gd_n0 = float(math.exp(intercept))
    return IsoFit(gd_n0, float(-slope), classify(gd_n0), np.asarray(n_c), np.asarray(g_c))


def welch_spatial(
    w_m: np.ndarray, fs_hz: float, speed_mps: float, segments: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """Welch PSD in spatial terms: n (cycles/m) and Gd(n) (m^3), Hann, 50 % overlap."""
    x = np.asarray(w_m, dtype=float)
    nper = max(256, int(2 * x.size / (segments + 1)))
    f, g = welch(x, fs=fs_hz, nperseg=min(nper, x.size), detrend="constant")
    return f / speed_mps, g * speed_mps
