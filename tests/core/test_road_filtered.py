"""Eq. 7 filtered white noise: the (alpha, beta) correction, the exact discretisation, ensembles."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad

from vbench_core.iso8608 import band_sigma, band_variance
from vbench_core.road import (
    FILTER_OCTAVE_TOL_DB,
    filter_coefficients,
    filter_correction,
    filter_octave_db,
    filtered_psd,
    generate,
    iso_sigma,
    make_spec,
    octave_edges,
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
    dev = filter_octave_db(alpha, beta, N_LO, N_HI)
    assert float(np.max(np.abs(dev))) == pytest.approx(FILTER_OCTAVE_TOL_DB, abs=1e-9)
    # the lowest octave holds the deficit, the others the small lift that restores sigma
    assert dev[0] < 0 and np.all(dev[1:] > 0)
    assert 0.2 < alpha < 0.35 and 1.0 < beta < 1.02


def test_octave_means_by_quadrature() -> None:
    """filter_octave_db (closed form) against numerical quadrature of R(n) over each octave."""
    alpha, beta = filter_correction(N_LO, N_HI)
    nc = alpha * N_LO
    pairs = list(itertools.pairwise(octave_edges(N_LO, N_HI)))
    for (a, b), d in zip(pairs, filter_octave_db(alpha, beta, N_LO, N_HI), strict=True):
        v, _ = quad(lambda n: beta**2 / (n * n + nc * nc), a, b)
        assert 10 * math.log10(v / (1 / a - 1 / b)) == pytest.approx(d, abs=1e-9)


def test_octaves_of_the_iso_band() -> None:
    """0.011-2.83 cycles/m is 8 octaves from 0.011 (2.83 / 0.011 = 257.3 = 2^8.007)."""
    e = octave_edges(N_LO, N_HI)
    assert e.tolist() == pytest.approx(
        [0.011, 0.022, 0.044, 0.088, 0.176, 0.352, 0.704, 1.408, 2.83], rel=1e-12
    )
    assert octave_edges(0.05, 0.12).tolist() == pytest.approx([0.05, 0.12])  # 1.26 octaves: one


def test_old_edge_rule_lifted_the_upper_octaves_half_a_db() -> None:
    """The issue's finding, by hand: alpha 0.648, beta 1.062 put the top octave at
    10 log10(1.062^2 * (1 - ~1e-5)) = +0.52 dB, outside +/-0.5 dB; the new pair does not."""
    old = filter_octave_db(0.6476, 1.0618, N_LO, N_HI)
    assert old[-1] == pytest.approx(10 * math.log10(1.0618**2), abs=0.002)
    assert old[-1] > 0.5
    assert np.all(np.abs(filter_octave_db(*filter_correction(N_LO, N_HI), N_LO, N_HI)) <= 0.1001)


@pytest.mark.parametrize("kmh", [10, 40])
def test_octaves_of_discretised_process(kmh: float) -> None:
    """The exact PSD of the AR(1) process, integrated over each octave, is the design's.

    Sampling adds ``x^2 / 12`` in PSD at ``x = 2 pi f / fs`` (aliasing of the sampled
    covariance): +0.014 dB at 31 Hz, the top of the band at 40 km/h and 1 kHz."""
    spec = make_spec(road_class="D", speed_kmh=kmh, duration_s=200, method="filtered")
    u = spec.speed_mps
    design = filter_octave_db(*filter_correction(N_LO, N_HI), N_LO, N_HI)
    for (a, b), d in zip(itertools.pairwise(octave_edges(N_LO, N_HI)), design, strict=True):
        v, _ = quad(lambda f: float(filtered_psd(spec, 1000, np.array(f))), a * u, b * u)
        iso = band_variance(spec.gd_n0_m3, 2.0, a, b)
        assert 10 * math.log10(v / iso) == pytest.approx(d, abs=0.02)


def _octave_ensemble(kmh: float, seeds: range, whole: bool) -> tuple[np.ndarray, np.ndarray]:
    """Mean in-band PSD per octave over seeds, relative to ISO (dB), and its standard error
    (dB). ``whole``: the whole generated (periodic) record, padding included; else the 200 s
    record that is played between the ramps."""
    spec = make_spec(road_class="D", speed_kmh=kmh, duration_s=200, method="filtered")
    edges = list(itertools.pairwise(octave_edges(N_LO, N_HI)))
    iso = np.array([band_variance(spec.gd_n0_m3, 2.0, a, b) for a, b in edges])
    rows = []
    for s in seeds:
        prof = generate(spec, 1000, s)
        if whole:
            pad = prof.pad_samples
            w, _ = prof.extended(np.arange(-pad, prof.n_samples + pad))
        else:
            w = prof.w_m
        rows.append([band_sigma(w, 1000, spec.speed_mps, a, b) ** 2 for a, b in edges])
    r = np.array(rows) / iso
    mean = r.mean(axis=0)
    return 10 * np.log10(mean), 10 / math.log(10) * r.std(axis=0, ddof=1) / math.sqrt(
        len(seeds)
    ) / mean


@pytest.mark.parametrize("kmh", [10, 40])
def test_every_octave_within_half_db_over_seeds_and_on_the_design(kmh: float) -> None:
    """100 seeds, the whole generated record (periodic, so its periodogram has no window
    leakage): every octave within +/-0.5 dB of ISO 8608, and within 3 standard errors of the
    design. Without the chord removal the upper octaves at 10 km/h sit +0.27 dB above the
    design (leakage of the period's end jump, about 1 / (a T) = 7 % in PSD), 10-20 sd."""
    mean_db, se_db = _octave_ensemble(kmh, range(100), whole=True)
    design = filter_octave_db(*filter_correction(N_LO, N_HI), N_LO, N_HI)
    print(f"filtered {kmh} km/h, octave dB {np.round(mean_db, 2)}, se {np.round(se_db, 2)}")
    assert np.all(np.abs(mean_db) < 0.5)
    assert np.all(np.abs(mean_db - design) < 3 * se_db + 0.01)


def test_every_octave_of_the_played_record_within_half_db() -> None:
    """The 200 s record itself, 100 seeds at 40 km/h: every octave within +/-0.5 dB of ISO.
    (A record's periodogram adds its own window leakage, about 1 / (pi^2 T f_lo) in PSD: 0.4 %
    here, 1.7 % at 10 km/h; see docs/road.md.)"""
    mean_db, se_db = _octave_ensemble(40, range(100), whole=False)
    print(f"played record 40 km/h, octave dB {np.round(mean_db, 2)}, se {np.round(se_db, 2)}")
    assert np.all(np.abs(mean_db) < 0.5)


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
    # the spread of one realisation: docs/road.md's 5.9 % at 40 km/h (a golden value), held to
    # 4 standard errors of a standard deviation from 200 seeds, sd / sqrt(2 (n - 1)) = 0.003
    spread = float(np.std(np.sqrt(rel), ddof=1))
    print(f"filtered 40 km/h, 200 seeds: sigma spread (1 sd) {spread:.3f}")
    assert 0.059 - 0.012 < spread < 0.059 + 0.012


def test_single_realisation_spread_is_larger_at_low_speed() -> None:
    """Long wavelengths dominate: at 10 km/h a 200 s record holds fewer of them."""
    s10 = np.std(_ensemble(10, range(100)), ddof=1)
    s40 = np.std(_ensemble(40, range(100)), ddof=1)
    print(f"filtered sigma spread (1 sd): 10 km/h {s10:.3f}, 40 km/h {s40:.3f}")
    assert s10 > 1.5 * s40
    # docs/road.md's 12.7 % at 10 km/h (golden), to 4 standard errors from 100 seeds (0.009 each)
    assert 0.127 - 0.036 < s10 < 0.127 + 0.036
