"""ISO 2631-1 Wk weighting: analogue and digital response against the standard's table."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import sosfreqz

from analysis.weighting import wk_response, wk_rms, wk_sos, wk_weighted

FS_HZ = 1000.0

# ISO 2631-1:1997 Table 3, Wk column (factor x 1000 in the standard), one-third-octave nominal
# centres 0.5-80 Hz. Checked against several independent transcriptions of Table 3, which agree,
# and against the Annex A transfer function evaluated at the nominal frequencies, which
# reproduces every entry to its three-figure rounding (<= 0.3 %).
NOMINAL_HZ, WK_TABLE = np.array(
    [
        (0.5, 0.418),
        (0.63, 0.459),
        (0.8, 0.477),
        (1.0, 0.482),
        (1.25, 0.484),
        (1.6, 0.494),
        (2.0, 0.531),
        (2.5, 0.631),
        (3.15, 0.804),
        (4.0, 0.967),
        (5.0, 1.039),
        (6.3, 1.054),
        (8.0, 1.036),
        (10.0, 0.988),
        (12.5, 0.902),
        (16.0, 0.768),
        (20.0, 0.636),
        (25.0, 0.513),
        (31.5, 0.405),
        (40.0, 0.314),
        (50.0, 0.246),
        (63.0, 0.186),
        (80.0, 0.132),
    ]
).T

# Weighting-filter tolerance applied here: +/-1 dB over the whole tested band 0.5-80 Hz (the
# ISO 8041 passband tolerance for weighting filters as prescribed for this project).
TOL_DB = 1.0


def _db(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(a) / np.abs(b))


def _wk_without_step(f_hz: np.ndarray) -> np.ndarray:
    """Independent closed form of Hh * Hl * Ht only (the upward step left out)."""
    s = 2j * np.pi * f_hz
    w1, w2, w3 = 2 * np.pi * 0.4, 2 * np.pi * 100.0, 2 * np.pi * 12.5
    q = 1 / np.sqrt(2)
    hh = s**2 / (s**2 + w1 * s / q + w1**2)
    hl = w2**2 / (s**2 + w2 * s / q + w2**2)
    ht = (1 + s / w3) / (1 + s / (0.63 * w3) + s**2 / w3**2)
    return hh * hl * ht


def test_analogue_response_reproduces_table_3() -> None:
    """The Annex A transfer function gives Table 3 to its rounding, well inside +/-1 dB."""
    h = wk_response(NOMINAL_HZ)
    assert np.all(np.abs(_db(h, WK_TABLE)) < TOL_DB)
    np.testing.assert_allclose(np.abs(h), WK_TABLE, rtol=0.004)
    assert abs(wk_response(np.array(1.0))) == pytest.approx(0.482, abs=5e-4)


def test_digital_response_at_1khz_within_tolerance() -> None:
    """The pre-warped bilinear realisation at 1 kHz: within +/-1 dB, in fact within 0.15 dB."""
    _, h = sosfreqz(wk_sos(FS_HZ), worN=NOMINAL_HZ, fs=FS_HZ)
    dev_table = np.abs(_db(h, WK_TABLE))
    dev_analogue = np.abs(_db(h, wk_response(NOMINAL_HZ)))
    assert np.all(dev_table < TOL_DB)
    assert dev_table.max() < 0.15
    assert dev_analogue.max() < 0.15
    # below 20 Hz the warping is negligible
    assert dev_analogue[NOMINAL_HZ <= 20].max() < 0.01


def test_a_filter_without_the_step_fails_the_check() -> None:
    """The table discriminates: leaving out the upward step is off by > 10 % (and > 1 dB)."""
    wrong = np.abs(_wk_without_step(NOMINAL_HZ))
    rel = np.abs(wrong / WK_TABLE - 1.0)
    assert rel.max() > 0.10
    assert rel[NOMINAL_HZ == 1.0][0] > 0.10  # about twice the table value at 1 Hz
    assert np.any(np.abs(_db(wrong, WK_TABLE)) > TOL_DB)


def test_sine_rms_is_amplitude_over_root_two_times_wk() -> None:
    amp = 2.5
    t = np.arange(round(120 * FS_HZ)) / FS_HZ
    x = 0.7 + amp * np.sin(2 * np.pi * 1.0 * t)  # the offset must not matter
    expected = amp / np.sqrt(2) * abs(wk_response(np.array(1.0)))
    assert wk_rms(x, FS_HZ) == pytest.approx(expected, rel=0.01)
    assert wk_rms(x, FS_HZ, settle_s=5.0) == pytest.approx(expected, rel=1e-4)


def test_weighted_signal_shape_and_bad_input() -> None:
    x = np.random.default_rng(0).standard_normal(5000)
    assert wk_weighted(x, FS_HZ).shape == x.shape
    with pytest.raises(ValueError, match="must exceed 200 Hz"):
        wk_sos(200.0)
    with pytest.raises(ValueError, match="NaN"):
        wk_rms(np.array([0.0, np.nan, 1.0]), FS_HZ)
    with pytest.raises(ValueError, match="1-D signal"):
        wk_rms(np.zeros((10, 2)), FS_HZ)
    with pytest.raises(ValueError, match="settle time"):
        wk_rms(x, FS_HZ, settle_s=10.0)
