"""Eq. 7 filtered white noise: the (alpha, beta) correction, the exact discretisation, ensembles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from analysis.road_spectrum import band_sigma
from bench_nodes.road import (
    FILTER_EDGE_TOL_DB,
    filter_coefficients,
    filter_correction,
    filtered_psd,
    generate,
    iso_sigma,
    make_spec,
)

N_LO, N_HI = 0.011, 2.83


def _continuous_band_var(alpha: float, beta: float, n_d0: float = N_LO) -> float:
    """In-band variance of Eq. 7 over the ISO line, Gd(n0) n0^2 = 1 (numerical quadrature)."""
    nc = alpha * n_d0
    v, _ = quad(lambda n: beta**2 / (n * n + nc * nc), N_LO, N_HI, limit=400, points=[0.02, 0.1])
    return v


def test_uncorrected_eq7_puts_89_percent_of_sigma_in_band() -> None:
    ratio = math.sqrt(_continuous_band_var(1.0, 1.0) / (1 / N_LO - 1 / N_HI))
    assert ratio == pytest.approx(0.886, abs=0.002)


def test_correction_meets_both_of_its_conditions() -> None:
    alpha, beta = filter_correction(N_LO, N_HI)
    assert _continuous_band_var(alpha, beta) == pytest.approx(1 / N_LO - 1 / N_HI, rel=1e-9)
    nc = alpha * N_LO
    edge_db = 10 * math.log10(beta**2 * N_LO**2 / (N_LO**2 + nc**2))
    assert edge_db == pytest.approx(-FILTER_EDGE_TOL_DB, abs=1e-9)
    top_db = 10 * math.log10(beta**2 * N_HI**2 / (N_HI**2 + nc**2))
    assert 0.0 < top_db < 0.6  # the in-band PSD stays within -1/+0.6 dB of the ISO line
    assert 0.55 < alpha < 0.75 and 1.0 < beta < 1.1


@pytest.mark.parametrize("kmh", [10, 40])
@pytest.mark.parametrize("fs", [500, 1000, 2000])
def test_expected_band_sigma_of_discretised_process_within_1_percent(kmh: float, fs: int) -> None:
    """The exact PSD of the AR(1) process, integrated over the band, gives the standard sigma."""
    spec = make_spec(road_class="D", speed_kmh=kmh, duration_s=200, method="filtered")
    f_lo, f_hi = spec.f_lo_hz, spec.f_hi_hz
    var, _ = quad(
        lambda f: float(filtered_psd(spec, fs, np.array(f))),
        f_lo,
        f_hi,
        limit=400,
        points=[2 * f_lo, 10 * f_lo],
    )
    assert math.sqrt(var) == pytest.approx(iso_sigma(spec), rel=0.01)


def test_discretisation_is_exact_not_euler() -> None:
    """phi = exp(-a dt) and the innovation variance give the continuous stationary variance."""
    spec = make_spec(road_class="D", speed_kmh=40, duration_s=10, method="filtered")
    c = filter_coefficients(spec, 100)
    assert c.phi == pytest.approx(math.exp(-c.a_per_s / 100), rel=1e-15)
    assert c.innovation_std_m**2 / (1 - c.phi**2) == pytest.approx(c.variance_m2, rel=1e-12)
    # PSD at f -> 0 of the AR(1) equals the continuous b^2 / a^2 (one-sided, q of unit PSD)
    assert float(filtered_psd(spec, 100, np.array(1e-9))) == pytest.approx(
        c.b**2 / c.a_per_s**2, rel=1e-4
    )


def _ensemble(kmh: float, seeds: range) -> np.ndarray:
    spec = make_spec(road_class="D", speed_kmh=kmh, duration_s=200, method="filtered")
    return np.array(
        [band_sigma(generate(spec, 1000, s).w_m, 1000, spec.speed_mps) for s in seeds]
    ) / iso_sigma(spec)


def test_ensemble_of_200_seeds_agrees_with_the_theory() -> None:
    """200 seeds x 200 s at 40 km/h: mean in-band variance within 3 standard errors."""
    spec = make_spec(road_class="D", speed_kmh=40, duration_s=200, method="filtered")
    var, _ = quad(
        lambda f: float(filtered_psd(spec, 1000, np.array(f))),
        spec.f_lo_hz,
        spec.f_hi_hz,
        limit=400,
        points=[2 * spec.f_lo_hz],
    )
    rel = _ensemble(40, range(200)) ** 2 * iso_sigma(spec) ** 2 / var
    se = rel.std(ddof=1) / math.sqrt(rel.size)
    assert abs(rel.mean() - 1.0) < 3 * se
    # the spread of one realisation, reported: about +/-5 % in sigma at 40 km/h
    spread = float(np.std(np.sqrt(rel), ddof=1))
    print(f"filtered 40 km/h, 200 seeds: sigma spread (1 sd) {spread:.3f}")
    assert 0.02 < spread < 0.10


def test_single_realisation_spread_is_larger_at_low_speed() -> None:
    """Long wavelengths dominate: at 10 km/h a 200 s record holds fewer of them."""
    s10 = np.std(_ensemble(10, range(100)), ddof=1)
    s40 = np.std(_ensemble(40, range(100)), ddof=1)
    print(f"filtered sigma spread (1 sd): 10 km/h {s10:.3f}, 40 km/h {s40:.3f}")
    assert s10 > 1.5 * s40
    assert 0.06 < s10 < 0.25
