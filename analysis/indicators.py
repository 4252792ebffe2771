"""Signal indicators of a run: peak, crest factor, saturation share (pure numpy).

Peak and crest factor are taken about the record's mean, like every RMS in :mod:`analysis`.
"""

from __future__ import annotations

import numpy as np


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
