"""Welch spectra and H1 transmissibility with coherence (numpy/scipy).

All estimates are one-sided Welch averages: Hann window, 50 % overlap, segments of ``seg_s``
seconds, mean removed from the record and from each segment.

The ISO 8608 fit and the Welch PSD it rests on live in :mod:`vbench_core.iso8608`
(one home for the standard); :func:`psd` and :class:`IsoFit` are re-exported here.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import csd, welch

from vbench_core.iso8608 import IsoFit, psd, segment_samples, signal_1d

__all__ = ["IsoFit", "cross_spectra", "h1_coherence", "psd", "transmissibility"]


def cross_spectra(
    x: np.ndarray, y: np.ndarray, fs_hz: float, seg_s: float = 20.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Welch auto and cross spectra of input ``x`` (unit U) and output ``y`` (unit V).

    Returns:
        ``(f_hz, pxx, pyy, pxy, n_segments)``: one-sided densities (U^2/Hz, V^2/Hz and the
        complex ``E[conj(X) Y]`` in U V/Hz) and the number of Welch segments averaged.

    Raises:
        ValueError: on bad signals, different lengths, or a record shorter than a segment.
    """
    a = signal_1d("x", x)
    b = signal_1d("y", y)
    if a.size != b.size:
        raise ValueError(f"x and y differ in length: {a.size} and {b.size} samples")
    nper = segment_samples(a.size, fs_hz, seg_s)
    kw = {"fs": fs_hz, "window": "hann", "nperseg": nper, "noverlap": nper // 2}
    a = a - a.mean()
    b = b - b.mean()
    f, pxx = welch(a, detrend="constant", **kw)
    _, pyy = welch(b, detrend="constant", **kw)
    _, pxy = csd(a, b, detrend="constant", **kw)  # E[conj(X) Y]
    return f, pxx, pyy, pxy, 1 + (a.size - nper) // (nper - nper // 2)


def h1_coherence(
    pxx: np.ndarray, pyy: np.ndarray, pxy: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``H1 = Pxy / Pxx`` and ``gamma^2 = |Pxy|^2 / (Pxx Pyy)`` (clipped to [0, 1])."""
    with np.errstate(divide="ignore", invalid="ignore"):
        h1 = pxy / pxx
        coh = np.abs(pxy) ** 2 / (pxx * pyy)
    return h1, np.clip(np.nan_to_num(coh), 0.0, 1.0)


def transmissibility(
    x: np.ndarray, y: np.ndarray, fs_hz: float, seg_s: float = 20.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """H1 estimate of the transfer function from input ``x`` to output ``y``, with coherence.

    ``H1 = Pxy / Pxx`` (unbiased by noise on ``y``) and ``gamma^2 = |Pxy|^2 / (Pxx Pyy)``.

    Args:
        x: input samples (unit U), e.g. road displacement (m).
        y: output samples (unit V), same length, e.g. body displacement (m).
        fs_hz: sample rate (Hz).
        seg_s: Welch segment length (s).

    Returns:
        ``(f_hz, h1, coherence)``: frequencies (Hz), complex H1 (V/U), coherence in [0, 1].

    Raises:
        ValueError: on bad signals, different lengths, or a record shorter than a segment.
    """
    f, pxx, pyy, pxy, _ = cross_spectra(x, y, fs_hz, seg_s)
    h1, coh = h1_coherence(pxx, pyy, pxy)
    return f, h1, coh
