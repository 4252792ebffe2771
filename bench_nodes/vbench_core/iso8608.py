"""ISO 8608 road roughness: the classes, the band, the in-band RMS and the one fit (pure numpy).

The standard describes a road by its displacement PSD ``Gd(n) = Gd(n0) (n / n0)^-w`` (m^3)
over spatial frequency ``n`` (cycles/m), ``n0 = 0.1`` cycles/m, waviness ``w = 2``. Classes
A-H have geometric-mean ``Gd(n0)`` 16e-6 m^3 (A) times 4 per class; a class's range runs from
half to twice its mean (the geometric means of its neighbours: A < 32e-6, B 32e-6-128e-6, ...).
The band is 0.011-2.83 cycles/m; over it class D's RMS is 30.45 mm.

Everything that names a class, a class bound, the band or the fit imports it from here: road
generation (:mod:`vbench_core.road`), ``road check``, the envelope's suggestions, ``compare``, the
plots and the tests.

The fit (:func:`fit`): the temporal Welch PSD ``G(f)`` (m^2/Hz; Hann, 50 % overlap, segments of
``seg_s``) becomes ``Gd(n) = v G(f)`` at ``n = f / v``. A record that is periodic in its length (a
generated spectral road, :mod:`vbench_core.road`) has an exact periodogram instead (``seg_s=None``:
no window, no leakage, every bin from the first); a measured record needs Welch's Hann window,
whose leakage stays far below an ``n^-2`` slope. The band is cut into octaves on the grid
``n0 2^k`` and each octave's variance (the sum of its bins' ``Gd dn``) is compared in log with
the model's integral over the same bins, so each octave counts once (the fit is weighted evenly
in ``log n``, not by the many bins at high ``n``) and a steep power law is not biased by being
sampled at a band centre. Bins below :data:`MIN_BIN` are left out: there the Hann kernel smears
the ``n^-2`` slope into a positive bias (about ``1/k^2`` of the PSD at bin ``k``). The class is
that of the fit with ``w`` fixed at 2 (the standard's definition); a fit with ``w`` free is
reported beside it.

In-band RMS of a record (:func:`band_sigma`), edge convention: the record's periodogram has bins
``n_k = k / L`` whose cells are ``[(k - 1/2) / L, (k + 1/2) / L]``; a bin counts with the
fraction of its cell inside the band. Near 0.011 cycles/m one bin of a 200 s record at 10 km/h
holds about 16 % of the class variance, so counting edge bins whole or not at all would bias
sigma by several per cent; the fractional count is unbiased for any smooth PSD.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft
from scipy.optimize import minimize_scalar
from scipy.signal import welch

CLASSES = "ABCDEFGH"
"""The ISO 8608 class letters, smoothest first."""
N0_CPM = 0.1
"""Reference spatial frequency n0 (cycles/m)."""
WAVINESS = 2.0
"""The standard's waviness w (dimensionless)."""
CLASS_A_GD_N0_M3 = 16e-6
GD_N0_M3: dict[str, float] = {c: CLASS_A_GD_N0_M3 * 4.0**i for i, c in enumerate(CLASSES)}
"""Geometric-mean Gd(n0) of each class (m^3): A = 16e-6 ... H = 262144e-6."""
BAND_CPM = (0.011, 2.83)
"""The standard's band (cycles/m)."""
MIN_BIN = 4
"""Lowest Welch bin index used in the fit (Hann bias below ~6 % on an n^-2 PSD)."""
WAVINESS_BOUNDS = (0.5, 4.0)
"""Search range of the free-waviness fit (dimensionless)."""


def class_bounds(road_class: str) -> tuple[float, float]:
    """The range of Gd(n0) (m^3) of a class: half to twice its geometric mean."""
    gm = GD_N0_M3[road_class]
    return gm / 2.0, gm * 2.0


def classify(gd_n0_m3: float) -> str:
    """The class letter whose range holds ``gd_n0_m3`` (below A is A, above H is H)."""
    idx = round(math.log(gd_n0_m3 / CLASS_A_GD_N0_M3, 4.0))
    return CLASSES[min(max(idx, 0), len(CLASSES) - 1)]


def psd_model(n: np.ndarray | float, gd_n0_m3: float, waviness: float = WAVINESS) -> np.ndarray:
    """The displacement PSD Gd(n) (m^3) at spatial frequency n (cycles/m)."""
    return gd_n0_m3 * (np.asarray(n, dtype=float) / N0_CPM) ** (-waviness)


def band_variance(gd_n0_m3: float, waviness: float, n_a: float, n_b: float) -> float:
    """Closed-form integral of Gd(n) over [n_a, n_b] cycles/m (m^2)."""
    c = gd_n0_m3 * N0_CPM**waviness
    if abs(waviness - 1.0) < 1e-12:
        return c * math.log(n_b / n_a)
    return c * (n_a ** (1.0 - waviness) - n_b ** (1.0 - waviness)) / (waviness - 1.0)


def class_sigma(road_class: str, band: tuple[float, float] = BAND_CPM) -> float:
    """The standard in-band RMS (m) of a class's mean PSD: B 7.61 mm, D 30.45 mm, F 121.80 mm."""
    return math.sqrt(band_variance(GD_N0_M3[road_class], WAVINESS, *band))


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
    w_m: np.ndarray,
    fs_hz: float,
    speed_mps: float,
    n_lo: float = BAND_CPM[0],
    n_hi: float = BAND_CPM[1],
) -> float:
    """RMS (m) of a road record within the spatial band [n_lo, n_hi] (cycles/m)."""
    p = periodogram_variance(w_m)
    dn = fs_hz / (np.asarray(w_m).size * speed_mps)
    return math.sqrt(float(np.sum(p * band_fractions(p.size, dn, n_lo, n_hi))))


def signal_1d(name: str, x: np.ndarray) -> np.ndarray:
    """``x`` as a finite 1-D float array (ValueError naming ``name`` otherwise)."""
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D signal, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite samples")
    return a


def segment_samples(n: int, fs_hz: float, seg_s: float) -> int:
    """Samples per Welch segment of ``seg_s`` (s) for a record of ``n`` samples at ``fs_hz``."""
    if not math.isfinite(fs_hz) or fs_hz <= 0.0:
        raise ValueError(f"sample rate must be a finite number > 0 Hz, got {fs_hz!r}")
    if not math.isfinite(seg_s) or seg_s <= 0.0:
        raise ValueError(f"segment length must be a finite number > 0 s, got {seg_s!r}")
    nper = round(seg_s * fs_hz)
    if nper < 8:
        raise ValueError(f"a {seg_s:g} s segment at {fs_hz:g} Hz has fewer than 8 samples")
    if n < nper:
        raise ValueError(
            f"record of {n} samples ({n / fs_hz:g} s) is shorter than one "
            f"{seg_s:g} s Welch segment ({nper} samples)"
        )
    return nper


def psd(x: np.ndarray, fs_hz: float, seg_s: float = 20.0) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch PSD of ``x`` (Hann, 50 % overlap, mean removed).

    Args:
        x: samples (unit U).
        fs_hz: sample rate (Hz).
        seg_s: Welch segment length (s); the resolution is ``1 / seg_s`` Hz.

    Returns:
        ``(f_hz, pxx)``: frequencies (Hz) and PSD (U^2/Hz); ``sum(pxx) * df`` is the variance.

    Raises:
        ValueError: on a non-1-D or non-finite signal, or one shorter than a segment.
    """
    a = signal_1d("x", x)
    nper = segment_samples(a.size, fs_hz, seg_s)
    return welch(
        a - a.mean(),
        fs=fs_hz,
        window="hann",
        nperseg=nper,
        noverlap=nper // 2,
        detrend="constant",
        scaling="density",
    )


@dataclass(frozen=True)
class IsoFit:
    """The ISO 8608 fit of a road record.

    Attributes:
        gd_n0_m3: Gd(n0) of the fit that sets the class (m^3), n0 = 0.1 cycles/m.
        waviness: the waviness w of that fit: the fixed value, or the free fit's.
        road_class: the class letter A-H whose range holds ``gd_n0_m3``.
        rms_in_band_m: RMS of the record within the band (m), from its full-length
            periodogram (:func:`band_sigma`).
        free_waviness: w of the fit with both Gd(n0) and w free.
        free_gd_n0_m3: Gd(n0) of the fit with both free (m^3).
        n_octave: geometric centres of the octaves used (cycles/m).
        gd_octave_m3: mean measured Gd(n) in each octave (m^3).
    """

    gd_n0_m3: float
    waviness: float
    road_class: str
    rms_in_band_m: float
    free_waviness: float
    free_gd_n0_m3: float
    n_octave: np.ndarray
    gd_octave_m3: np.ndarray


def _power_law_cells(lo: np.ndarray, hi: np.ndarray, w: float) -> np.ndarray:
    """Integrals of ``(n / n0)^-w`` over cells ``[lo, hi]`` (cycles/m)."""
    if abs(w - 1.0) < 1e-9:
        return N0_CPM * np.log(hi / lo)
    return N0_CPM**w * (lo ** (1.0 - w) - hi ** (1.0 - w)) / (w - 1.0)


def _resolution(seg_s: float | None) -> str:
    if seg_s is None:
        return "the periodogram"
    return f"{seg_s:g} s segments, bins from {MIN_BIN / seg_s:g} Hz up"


def fit(
    w_m: np.ndarray,
    fs_hz: float,
    speed_mps: float,
    band: tuple[float, float] = BAND_CPM,
    waviness: float | None = WAVINESS,
    seg_s: float | None = 20.0,
) -> IsoFit:
    """The ISO 8608 fit and class of a road displacement record (module docstring).

    Fits ``log Gd(n) = log Gd(n0) - w log(n / n0)`` over the band once with ``w`` fixed at
    ``waviness`` and once with ``w`` free; the class comes from the fixed fit, or from the
    free fit if ``waviness`` is None.

    Args:
        w_m: road displacement (m) at ``fs_hz``.
        fs_hz: sample rate (Hz).
        speed_mps: vehicle speed v (m/s) that turns time into distance.
        band: spatial band ``(n_lo, n_hi)`` (cycles/m).
        waviness: fixed w of the classifying fit (2 for ISO 8608), or None to use the free fit.
        seg_s: Welch segment length (s), or None for the periodogram of a periodic record.

    Raises:
        ValueError: on bad arguments, or a record too short for two (free fit: three) octaves
            of resolved bins inside the band.
    """
    if not math.isfinite(speed_mps) or speed_mps <= 0.0:
        raise ValueError(f"speed must be a finite number > 0 m/s, got {speed_mps!r}")
    n_lo, n_hi = (float(v) for v in band)
    if not 0.0 < n_lo < n_hi:
        raise ValueError(f"band must satisfy 0 < n_lo < n_hi, got {band!r} cycles/m")
    if waviness is not None and not WAVINESS_BOUNDS[0] <= waviness <= WAVINESS_BOUNDS[1]:
        raise ValueError(f"waviness {waviness!r} is outside {WAVINESS_BOUNDS}")
    if seg_s is None:  # a periodic record: its exact periodogram (bin variance / bin width)
        x = signal_1d("w_m", w_m)
        dn = fs_hz / (x.size * speed_mps)
        gd = periodogram_variance(x) / dn
        n = np.arange(gd.size) * dn
        first = 1
    else:
        f, g = psd(w_m, fs_hz, seg_s)
        n, gd, dn = f / speed_mps, g * speed_mps, (f[1] - f[0]) / speed_mps
        first = MIN_BIN
    lo, hi = n - 0.5 * dn, n + 0.5 * dn
    usable = (np.arange(n.size) >= first) & (lo >= n_lo) & (hi <= n_hi)
    octave = np.floor(np.log2(n[usable] / N0_CPM)).astype(int) if np.any(usable) else np.array([])
    keys = np.unique(octave)
    min_octaves = 2 if waviness is not None else 3
    if keys.size < min_octaves:
        raise ValueError(
            f"record resolves {keys.size} octave(s) of {band[0]:g}-{band[1]:g} cycles/m at "
            f"{speed_mps:g} m/s ({_resolution(seg_s)}); need {min_octaves}: use a longer "
            "record, or a narrower band"
        )
    idx = np.nonzero(usable)[0]
    groups = [idx[octave == k] for k in keys]
    log_var = np.array([math.log(float(np.sum(gd[i])) * dn) for i in groups])
    if not np.all(np.isfinite(log_var)):
        raise ValueError("record has no power in part of the band; cannot fit ISO 8608")

    def offsets(w: float) -> np.ndarray:
        # log(measured octave variance) - log(model variance at Gd(n0) = 1)
        model = np.array([float(np.sum(_power_law_cells(lo[i], hi[i], w))) for i in groups])
        return log_var - np.log(model)

    def sse(w: float) -> float:
        r = offsets(w)
        return float(np.sum((r - r.mean()) ** 2))

    res = minimize_scalar(sse, bounds=WAVINESS_BOUNDS, method="bounded", options={"xatol": 1e-6})
    w_free = float(res.x)
    gd_free = math.exp(float(offsets(w_free).mean()))
    if waviness is None:
        w_fit, gd_fit = w_free, gd_free
    else:
        w_fit, gd_fit = float(waviness), math.exp(float(offsets(float(waviness)).mean()))
    n_c = np.array([math.sqrt(float(lo[i[0]] * hi[i[-1]])) for i in groups])
    gd_c = np.array([float(np.mean(gd[i])) for i in groups])
    return IsoFit(
        gd_n0_m3=gd_fit,
        waviness=w_fit,
        road_class=classify(gd_fit),
        rms_in_band_m=band_sigma(w_m, fs_hz, speed_mps, n_lo, n_hi),
        free_waviness=w_free,
        free_gd_n0_m3=gd_free,
        n_octave=n_c,
        gd_octave_m3=gd_c,
    )
