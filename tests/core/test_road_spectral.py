"""Spectral-synthesis road: ISO 8608 closed forms, in-band sigma for every class, fit back."""

from __future__ import annotations

import itertools
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad

from vbench_core.iso8608 import GD_N0_M3, band_sigma, fit, psd_model
from vbench_core.road import fit_segment_s, generate, iso_sigma, make_spec

SEEDS = (1, 2, 3, 11, 12345)


@pytest.mark.parametrize(("cls", "sigma_mm"), [("B", 7.61), ("D", 30.45), ("F", 121.80)])
def test_iso_standard_sigma_matches_paper_table_2(cls: str, sigma_mm: float) -> None:
    """Table 2 standard values: closed form and numerical quadrature of Gd(n) agree with them."""
    spec = make_spec(road_class=cls, speed_kmh=40, duration_s=100)
    assert iso_sigma(spec) * 1e3 == pytest.approx(sigma_mm, abs=0.006)
    var, _ = quad(lambda n: float(psd_model(n, GD_N0_M3[cls])), 0.011, 2.83, limit=200)
    assert np.sqrt(var) * 1e3 == pytest.approx(sigma_mm, abs=0.006)


def test_class_table() -> None:
    assert GD_N0_M3["A"] == pytest.approx(16e-6)
    assert GD_N0_M3["H"] == pytest.approx(262144e-6)
    ratios = [GD_N0_M3[b] / GD_N0_M3[a] for a, b in itertools.pairwise("ABCDEFGH")]
    assert ratios == [4.0] * 7


@pytest.mark.parametrize("cls", list("ABCDEFGH"))
@pytest.mark.parametrize("kmh", [10, 40])
def test_every_class_speed_and_seed_is_exact(cls: str, kmh: float) -> None:
    """200 s profiles: the spectral road's in-band sigma is the standard's (exact: its lines
    carry the ISO 8608 variance by construction); the fit gives the class and w=2."""
    spec = make_spec(road_class=cls, speed_kmh=kmh, duration_s=200)
    for seed in SEEDS:
        prof = generate(spec, 1000, seed)
        u = spec.speed_mps
        sig = band_sigma(prof.w_m, 1000, u)
        assert sig == pytest.approx(iso_sigma(spec), rel=1e-9)
        # An independent reader: the plain time-domain variance (nothing lies outside the band)
        assert np.var(prof.w_m) == pytest.approx(iso_sigma(spec) ** 2, rel=1e-9)
        f = fit(prof.w_m, 1000, u, seg_s=fit_segment_s(spec))  # the periodogram: periodic
        assert f.road_class == cls
        assert f.free_waviness == pytest.approx(2.0, abs=0.1)


def test_custom_gd_and_waviness_are_fitted_back() -> None:
    spec = make_spec(gd_n0_m3=300e-6, waviness=2.5, speed_kmh=20, duration_s=200)
    prof = generate(spec, 1000, 4)
    f = fit(prof.w_m, 1000, spec.speed_mps, seg_s=None)
    assert f.free_waviness == pytest.approx(2.5, abs=0.1)
    assert f.free_gd_n0_m3 == pytest.approx(300e-6, rel=0.1)
    assert band_sigma(prof.w_m, 1000, spec.speed_mps) == pytest.approx(iso_sigma(spec), rel=1e-9)


def test_band_limits_are_settable() -> None:
    spec = make_spec(road_class="D", speed_kmh=20, duration_s=200, n_lo=0.05, n_hi=1.0)
    prof = generate(spec, 1000, 1)
    u = spec.speed_mps
    assert band_sigma(prof.w_m, 1000, u, 0.05, 1.0) == pytest.approx(iso_sigma(spec), rel=1e-9)
    # nothing outside the band (beyond the edge cells)
    assert band_sigma(prof.w_m, 1000, u, 1.01, 2.83) < 1e-12
    assert band_sigma(prof.w_m, 1000, u, 0.011, 0.049) < 1e-12


def test_velocity_is_the_derivative_of_position() -> None:
    spec = make_spec(road_class="D", speed_kmh=10, duration_s=20)
    prof = generate(spec, 1000, 5)
    fd = (np.roll(prof.w_m, -1) - np.roll(prof.w_m, 1)) / 2e-3  # periodic central difference
    assert np.max(np.abs(fd - prof.w_dot_mps)) < 1e-3 * np.max(np.abs(prof.w_dot_mps))


def test_same_seed_same_output_in_another_process() -> None:
    """A fixed seed gives identical output, across processes; other seeds differ."""
    spec = make_spec(road_class="C", speed_kmh=10, duration_s=30)
    a = generate(spec, 1000, 9).w_m
    code = (
        "from vbench_core.road import generate, make_spec;"
        "import sys;"
        "p = generate(make_spec(road_class='C', speed_kmh=10, duration_s=30), 1000, 9);"
        "sys.stdout.write(p.w_m.tobytes().hex())"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert bytes.fromhex(out.stdout) == a.tobytes()
    assert not np.array_equal(a, generate(spec, 1000, 10).w_m)
    # golden values (m, to 1e-9): guards the seed -> profile mapping across machines
    np.testing.assert_allclose(a[[0, 1000, 20000]], GOLDEN_C_10KMH_SEED9, atol=1e-9)


GOLDEN_C_10KMH_SEED9 = [-0.0016166369, 0.0014503314, 0.0064818447]
