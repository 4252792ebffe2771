"""ISO 2631-1 frequency weighting Wk (vertical whole-body vibration), pure numpy/scipy.

The analogue filter is ISO 2631-1:1997 Annex A / ISO 8041-1:2017 Annex B: the product of
band-limiting ``Hh * Hl``, the a-v transition ``Ht`` and the upward step ``Hs``, gain K = 1,
with the Wk parameters of ISO 8041 Table B.1 (:data:`WK_PARAMS`).

Digital realisation (:func:`wk_sos`): each of the four analogue biquads is mapped by the bilinear
transform, pre-warped at its own corner (f1, f2, f4 and f6), so that every section is exact at
its corner frequency. Against the analogue |Wk| at the one-third-octave centres 0.5-80 Hz the
largest deviation is 0.51 dB at fs = 500 Hz, 0.12 dB at fs = 1000 Hz and 0.03 dB at 2000 Hz,
always at 80 Hz, where the warped a-v transition and the low-pass zero at Nyquist pull the gain
down. Against the ISO 2631-1 Table 3 values it is 0.10 dB at fs = 1000 Hz.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import bilinear, sosfilt, tf2sos

from vbench_core.indicators import rms


@dataclass(frozen=True)
class WeightingParams:
    """Parameters of an ISO 8041 weighting (Hz and dimensionless Q)."""

    f1_hz: float
    q1: float
    f2_hz: float
    q2: float
    f3_hz: float
    f4_hz: float
    q4: float
    f5_hz: float
    q5: float
    f6_hz: float
    q6: float
    gain: float


WK_PARAMS = WeightingParams(
    f1_hz=0.4,
    q1=1.0 / math.sqrt(2.0),
    f2_hz=100.0,
    q2=1.0 / math.sqrt(2.0),
    f3_hz=12.5,
    f4_hz=12.5,
    q4=0.63,
    f5_hz=2.37,
    q5=0.91,
    f6_hz=3.35,
    q6=0.91,
    gain=1.0,
)
"""Wk, ISO 8041-1:2017 Table B.1 (= ISO 2631-1:1997 Table A.1)."""

MIN_FS_HZ = 2.0 * WK_PARAMS.f2_hz
"""Lowest sample rate for which the 100 Hz band limit can be pre-warped (Hz)."""


def _sections(p: WeightingParams) -> list[tuple[list[float], list[float], float]]:
    """Analogue biquads ``(b, a)`` in s (descending powers), each with its pre-warp frequency."""
    w1, w2, w3, w4, w5, w6 = (
        2.0 * math.pi * f for f in (p.f1_hz, p.f2_hz, p.f3_hz, p.f4_hz, p.f5_hz, p.f6_hz)
    )
    g = p.gain * (w5 / w6) ** 2
    return [
        # Band-limiting high-pass Hh = s^2 / (s^2 + w1 s / Q1 + w1^2)
        ([1.0, 0.0, 0.0], [1.0, w1 / p.q1, w1 * w1], p.f1_hz),
        # Band-limiting low-pass Hl = w2^2 / (s^2 + w2 s / Q2 + w2^2)
        ([0.0, 0.0, w2 * w2], [1.0, w2 / p.q2, w2 * w2], p.f2_hz),
        # a-v transition Ht = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)
        ([0.0, 1.0 / w3, 1.0], [1.0 / w4**2, 1.0 / (p.q4 * w4), 1.0], p.f4_hz),
        # Upward step with the gain, K Hs = K (w5 / w6)^2 (1 + s / (Q5 w5) + s^2 / w5^2)
        # / (1 + s / (Q6 w6) + s^2 / w6^2)
        ([g / w5**2, g / (p.q5 * w5), g], [1.0 / w6**2, 1.0 / (p.q6 * w6), 1.0], p.f6_hz),
    ]


def wk_response(f_hz: np.ndarray) -> np.ndarray:
    """Complex analogue frequency response of Wk at frequencies ``f_hz`` (Hz), dimensionless.

    Args:
        f_hz: frequencies (Hz), any shape.

    Returns:
        ``Hh * Hl * Ht * Hs`` at ``s = j 2 pi f``, same shape as ``f_hz``; |Wk(1 Hz)| = 0.482.
    """
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    h = np.ones_like(s)
    for b, a, _ in _sections(WK_PARAMS):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


def _check_fs(fs_hz: float) -> float:
    fs = float(fs_hz)
    if not math.isfinite(fs) or fs <= MIN_FS_HZ:
        raise ValueError(
            f"sample rate {fs_hz!r} Hz must exceed {MIN_FS_HZ:g} Hz, twice the Wk band limit "
            f"f2 = {WK_PARAMS.f2_hz:g} Hz"
        )
    return fs


def wk_sos(fs_hz: float) -> np.ndarray:
    """Digital Wk at sample rate ``fs_hz`` (Hz) as second-order sections.

    Bilinear transform of each analogue biquad, pre-warped at its own corner (see the module
    docstring for the accuracy: 0.12 dB worst case from the analogue up to 80 Hz at 1000 Hz).

    Args:
        fs_hz: sample rate (Hz), above 200 Hz; 1000 Hz or more keeps 0.5-80 Hz within 0.15 dB.

    Returns:
        Array of shape (4, 6) for :func:`scipy.signal.sosfilt`.

    Raises:
        ValueError: if ``fs_hz`` is not above 200 Hz.
    """
    fs = _check_fs(fs_hz)
    out = []
    for b, a, f_warp in _sections(WK_PARAMS):
        # Pre-warping at f_warp: the bilinear map s = 2 fs' (z - 1) / (z + 1) with
        # fs' = pi f_warp / tan(pi f_warp / fs) is exact at f_warp.
        fs_warp = math.pi * f_warp / math.tan(math.pi * f_warp / fs)
        bz, az = bilinear(b, a, fs=fs_warp)
        out.append(tf2sos(bz, az))
    return np.vstack(out)


def _signal(x: np.ndarray) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise ValueError(f"expected a 1-D signal of at least 2 samples, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("signal contains NaN or infinite samples")
    return a


def wk_weighted(x: np.ndarray, fs_hz: float) -> np.ndarray:
    """Wk-weighted signal: causal filtering of ``x`` with :func:`wk_sos`, zero initial state.

    The input's mean is removed first, so that a static offset (gravity on an accelerometer)
    does not start the 0.4 Hz high-pass ringing.

    Args:
        x: acceleration samples (any unit, e.g. m/s^2).
        fs_hz: sample rate (Hz).

    Returns:
        Weighted signal, same unit and length as ``x``.
    """
    a = _signal(x)
    return sosfilt(wk_sos(fs_hz), a - a.mean())


def wk_rms(x: np.ndarray, fs_hz: float, settle_s: float = 0.0) -> float:
    """Frequency-weighted RMS a_w (ISO 2631-1 Eq. 1) of ``x``, mean removed.

    Args:
        x: acceleration samples (e.g. m/s^2).
        fs_hz: sample rate (Hz).
        settle_s: leading time excluded from the RMS (s), for the filter's start-up transient.

    Returns:
        a_w in the unit of ``x``.

    Raises:
        ValueError: on a bad signal or sample rate, or a settle time not shorter than ``x``.
    """
    y = wk_weighted(x, fs_hz)
    skip = round(settle_s * float(fs_hz))
    if skip < 0 or skip >= y.size - 1:
        raise ValueError(
            f"settle time {settle_s:g} s is not within the {y.size / fs_hz:g} s record"
        )
    return rms(y[skip:])
