"""Welch PSD, H1 transmissibility and ISO 8608 fit against closed forms and the road generator."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import bilinear, freqz, lfilter

from analysis.spectra import psd, transmissibility
from vbench_core.iso8608 import GD_N0_M3, classify
from vbench_core.iso8608 import fit as fit_iso_class
from vbench_core.road import generate, iso_sigma, make_spec

FS_HZ = 1000.0
SEEDS = (1, 2, 3, 11, 12345)


def _base_excited_oscillator(fs_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear 1-DOF base-excitation transmissibility (2 Hz, zeta 0.2), numerator and denominator.

    ``H(s) = (2 zeta wn s + wn^2) / (s^2 + 2 zeta wn s + wn^2)``.
    """
    wn, zeta = 2 * np.pi * 2.0, 0.2
    return bilinear([2 * zeta * wn, wn**2], [1.0, 2 * zeta * wn, wn**2], fs=fs_hz)


def test_white_noise_psd_integrates_to_its_variance() -> None:
    sigma = 0.3
    x = np.random.default_rng(7).normal(5.0, sigma, size=round(600 * FS_HZ))
    f, pxx = psd(x, FS_HZ)
    df = f[1] - f[0]
    assert df == pytest.approx(1 / 20.0)
    assert np.sum(pxx) * df == pytest.approx(sigma**2, rel=0.02)
    # one-sided level of white noise: 2 sigma^2 / fs
    assert np.median(pxx[1:-1]) == pytest.approx(2 * sigma**2 / FS_HZ, rel=0.05)


def test_transmissibility_of_a_known_filter_is_its_frequency_response() -> None:
    b, a = _base_excited_oscillator(FS_HZ)
    x = np.random.default_rng(3).standard_normal(round(600 * FS_HZ))
    y = lfilter(b, a, x)
    f, h1, coh = transmissibility(x, y, FS_HZ)
    _, h_true = freqz(b, a, worN=f, fs=FS_HZ)
    good = coh > 0.95
    assert good.mean() > 0.99
    # Up to fs/4: the bilinear filter has a zero at Nyquist, and next to a zero of H the H1
    # relative error from the segment window (~ |H'| / (|H| T)) grows without bound.
    good &= (f > 0.0) & (f <= FS_HZ / 4)
    np.testing.assert_allclose(np.abs(h1[good]), np.abs(h_true[good]), rtol=0.03)
    band = (f > 0.1) & (f < 100.0)
    assert coh[band].min() > 0.99  # noise-free: coherence ~ 1 (resolution bias at 2 Hz only)
    assert np.median(coh[band]) > 0.9999


@pytest.mark.parametrize("noise_to_signal", [0.25, 1.0, 4.0])
def test_output_noise_lowers_coherence_as_predicted(noise_to_signal: float) -> None:
    """Noise of the output's own spectrum shape at ratio N/S: gamma^2 = 1 / (1 + N/S) everywhere."""
    b, a = _base_excited_oscillator(FS_HZ)
    rng = np.random.default_rng(11)
    x = rng.standard_normal(round(600 * FS_HZ))
    noise = lfilter(b, a, rng.standard_normal(x.size)) * np.sqrt(noise_to_signal)
    f, h1, coh = transmissibility(x, lfilter(b, a, x) + noise, FS_HZ)
    band = (f > 0.2) & (f < 50.0)
    expected = 1.0 / (1.0 + noise_to_signal)
    assert np.mean(coh[band]) == pytest.approx(expected, abs=0.02)
    assert np.median(coh[band]) == pytest.approx(expected, abs=0.05)
    # H1 stays unbiased by output noise: the band-average gain error is small
    _, h_true = freqz(b, a, worN=f[band], fs=FS_HZ)
    assert np.mean(np.abs(h1[band]) / np.abs(h_true)) == pytest.approx(1.0, abs=0.03)


@pytest.mark.parametrize("cls", ["B", "D", "F"])
def test_generated_road_is_fitted_to_its_class(cls: str) -> None:
    spec = make_spec(road_class=cls, speed_kmh=15, duration_s=200)
    for seed in SEEDS:
        prof = generate(spec, int(FS_HZ), seed)
        fit = fit_iso_class(prof.w_m, FS_HZ, spec.speed_mps)
        assert fit.road_class == cls, seed
        assert fit.gd_n0_m3 == pytest.approx(GD_N0_M3[cls], rel=0.15), seed
        assert fit.free_waviness == pytest.approx(2.0, abs=0.1), seed
        assert fit.free_gd_n0_m3 == pytest.approx(GD_N0_M3[cls], rel=0.15), seed
        assert fit.rms_in_band_m == pytest.approx(iso_sigma(spec), rel=0.02), seed


def test_free_fit_recovers_another_waviness() -> None:
    spec = make_spec(gd_n0_m3=300e-6, waviness=2.5, speed_kmh=20, duration_s=200)
    prof = generate(spec, int(FS_HZ), 4)
    fit = fit_iso_class(prof.w_m, FS_HZ, spec.speed_mps, waviness=None)
    assert fit.waviness == pytest.approx(2.5, abs=0.1)
    assert fit.gd_n0_m3 == pytest.approx(300e-6, rel=0.15)
    assert fit.road_class == "C"  # 128e-6 <= 300e-6 < 512e-6
    assert fit.free_waviness == fit.waviness


def test_class_limits_are_geometric_means_of_neighbours() -> None:
    assert classify(31.9e-6) == "A"
    assert classify(32.1e-6) == "B"
    assert classify(127.9e-6) == "B"
    assert classify(128.1e-6) == "C"
    assert classify(1024e-6) == "D"
    assert classify(1e-9) == "A"
    assert classify(1.0) == "H"


def test_too_short_or_unresolvable_input_raises() -> None:
    with pytest.raises(ValueError, match=r"shorter than one 20 s Welch segment"):
        psd(np.zeros(1000), FS_HZ)
    with pytest.raises(ValueError, match=r"shorter than one 20 s Welch segment"):
        fit_iso_class(np.zeros(5000), FS_HZ, 4.0)
    with pytest.raises(ValueError, match="differ in length"):
        transmissibility(np.zeros(30000), np.zeros(29999), FS_HZ)
    spec = make_spec(road_class="D", speed_kmh=15, duration_s=30)
    prof = generate(spec, int(FS_HZ), 1)
    with pytest.raises(ValueError, match=r"resolves \d octave"):
        fit_iso_class(prof.w_m, FS_HZ, spec.speed_mps, band=(1.0, 1.5))
    with pytest.raises(ValueError, match="speed"):
        fit_iso_class(prof.w_m, FS_HZ, 0.0)
    with pytest.raises(ValueError, match="NaN"):
        psd(np.full(30000, np.nan), FS_HZ)
