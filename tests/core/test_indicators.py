"""Peak, crest factor and saturation share against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from vbench_core.indicators import crest_factor, peak, saturation_share


def test_sine_peak_and_crest_factor() -> None:
    t = np.arange(4000) / 1000.0  # 4 whole periods of 1 Hz; samples hit the crests
    x = 3.0 + 2.0 * np.sin(2 * np.pi * t)
    assert peak(x) == pytest.approx(2.0, rel=1e-12)
    assert crest_factor(x) == pytest.approx(np.sqrt(2.0), rel=1e-9)


def test_square_wave_crest_factor_is_one() -> None:
    x = np.tile([1.5, 1.5, -0.5, -0.5], 250)  # mean 0.5, amplitude 1
    assert peak(x) == pytest.approx(1.0)
    assert crest_factor(x) == pytest.approx(1.0)


def test_gaussian_crest_factor_is_larger() -> None:
    x = np.random.default_rng(0).standard_normal(100_000)
    assert 3.5 < crest_factor(x) < 6.0


def test_saturation_share_bool_and_float() -> None:
    flags = np.zeros(200, dtype=bool)
    flags[:30] = True
    assert saturation_share(flags) == pytest.approx(0.15)
    assert saturation_share(flags.astype(float)) == pytest.approx(0.15)
    assert saturation_share(np.ones(7)) == 1.0
    assert saturation_share(np.zeros(7, dtype=np.int8)) == 0.0


def test_bad_input_raises() -> None:
    with pytest.raises(ValueError, match="constant signal"):
        crest_factor(np.full(10, 2.0))
    with pytest.raises(ValueError, match="non-empty"):
        peak(np.array([]))
    with pytest.raises(ValueError, match="NaN"):
        peak(np.array([1.0, np.nan]))
    with pytest.raises(ValueError, match="0/1"):
        saturation_share(np.array([0.0, 0.5, 1.0]))
    with pytest.raises(ValueError, match="non-empty"):
        saturation_share(np.array([], dtype=bool))


def test_the_indicators_have_one_home() -> None:
    """Window, RMS, tyre-load formula, rate filter and the three entry points are defined in
    bench_nodes/indicators.py only, and the analysis modules call that one."""
    import re

    from analysis import agreement, compare, frf, paper_comparison, recorded, rerun_view
    from analysis.design import suspension_opt
    from tests.conftest import PACKAGES, source_files
    from vbench_core import indicators

    home = PACKAGES["vbench_core"] / "indicators.py"
    home2 = PACKAGES["analysis"] / "recorded.py"
    defs = re.compile(
        r"^(def (rms|analysis_window|tyre_load_from_rod|tyre_compression_from_rod|"
        r"from_states|from_sensors|from_bag|peak|crest_factor|saturation_share)\(|"
        r"(SETTLE_S|TYRE_RATE_LOWPASS_HZ) = )",
        re.M,
    )
    assert len(defs.findall(home.read_text())) == 11
    assert len(defs.findall(home2.read_text())) == 1
    others = [p for p in source_files() if p not in (home, home2)]
    assert [str(p) for p in others if defs.search(p.read_text())] == []
    assert compare.from_bag is recorded.from_bag and agreement.from_bag is recorded.from_bag
    assert agreement.from_states is indicators.from_states
    assert paper_comparison.from_states is indicators.from_states
    assert suspension_opt.analysis_window is indicators.analysis_window
    assert frf.tyre_load_from_rod is indicators.tyre_load_from_rod
    assert rerun_view.Window is indicators.Window


def test_running_rms_is_the_rms_of_a_sine_even_on_a_large_offset() -> None:
    """One sample at a time, the live RMS is a sine's A / sqrt(2) (closed form, whole periods)
    on top of an offset 10^6 times its amplitude: a sum and a sum of squares cancel there (1e6
    against 5e-7) and miss by 1e-4 of it, 10^5 times the tolerance."""
    import math

    from vbench_core.indicators import RunningRms, rms

    a, offset, n = 1e-3, 1e3, 10_000  # 1 mm of travel on a 1 km offset; 10 periods
    x = offset + a * np.sin(2 * np.pi * 10 * np.arange(n) / n)
    r = RunningRms()
    assert math.isnan(r.value)
    for v in x:
        r.add(float(v))
    assert r.n == n
    assert r.value == pytest.approx(a / math.sqrt(2), rel=1e-9)
    assert r.value == pytest.approx(rms(x), rel=1e-9)
    naive = math.sqrt(max(float(np.mean(x**2)) - float(np.mean(x)) ** 2, 0.0))
    assert abs(naive - a / math.sqrt(2)) > 1e-5 * a  # the formula it replaces, for the record
