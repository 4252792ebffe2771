"""ISO 8608 has one home (`vbench_core.iso8608`): the standard's numbers, and every user bound to
it; no other module of the tree writes a class table, a class letter string, the band or n0."""

from __future__ import annotations

import io
import math
import tokenize
from pathlib import Path

import pytest

from tests.conftest import PACKAGES, REPO, source_files
from vbench_core import iso8608
from vbench_core.road import fit_segment_s, generate, make_spec


@pytest.mark.parametrize(("cls", "mm"), [("B", 7.61), ("D", 30.45), ("F", 121.80)])
def test_class_sigma_is_the_standards(cls: str, mm: float) -> None:
    """The in-band RMS of the class means over 0.011-2.83 cycles/m (the brief's numbers), and
    by hand: sigma^2 = Gd(n0) n0^2 (1/n_lo - 1/n_hi) for w = 2."""
    assert iso8608.class_sigma(cls) * 1e3 == pytest.approx(mm, abs=0.01)  # as printed, 0.01 mm
    gd = 16e-6 * 4 ** "ABCDEFGH".index(cls)
    assert iso8608.class_sigma(cls) == pytest.approx(math.sqrt(gd * 0.01 * (1 / 0.011 - 1 / 2.83)))


def test_class_bounds_are_the_neighbours_geometric_means_and_classify_follows_them() -> None:
    for a, b in zip(iso8608.CLASSES, iso8608.CLASSES[1:], strict=False):
        edge = math.sqrt(iso8608.GD_N0_M3[a] * iso8608.GD_N0_M3[b])
        assert iso8608.class_bounds(a)[1] == pytest.approx(edge)
        assert iso8608.class_bounds(b)[0] == pytest.approx(edge)
        assert iso8608.classify(edge * 0.999) == a and iso8608.classify(edge * 1.001) == b
    assert iso8608.classify(1e-9) == "A" and iso8608.classify(1.0) == "H"


def _literals(path: Path) -> set[str]:
    """The numeric and string literals in a module's code (docstrings and comments aside)."""
    out = set()
    toks = list(tokenize.generate_tokens(io.StringIO(path.read_text()).readline))
    for i, t in enumerate(toks):
        if t.type == tokenize.NUMBER:
            try:
                out.add(repr(float(t.string)))
            except ValueError:  # hex, complex: not the standard's numbers
                out.add(t.string)
        elif t.type == tokenize.STRING and not (
            i and toks[i - 1].type in (tokenize.INDENT, tokenize.NEWLINE, tokenize.NL)
        ):
            out.add(t.string.strip("\"'rbf"))
    return out


def test_no_other_module_writes_the_standard_again() -> None:
    """The class table (16e-6), the letters, the band (0.011, 2.83) and n0 appear as code
    literals in vbench_core/iso8608.py only, across every package of the tree."""
    standard = {repr(16e-6), "ABCDEFGH", repr(0.011), repr(2.83)}
    home = PACKAGES["vbench_core"] / "iso8608.py"
    assert standard <= _literals(home)
    files = [p for p in source_files() if p != home]
    assert len(files) > 40
    offenders = {str(p.relative_to(REPO)): sorted(standard & _literals(p)) for p in files}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_every_user_takes_the_standard_from_the_one_module() -> None:
    from analysis import compare, road_plot, spectra
    from vbench_cli import road as cli_road
    from vbench_cli.main import build_parser
    from vbench_core import campaign, envelope, road

    assert road.GD_N0_M3 is iso8608.GD_N0_M3 and road.BAND_CPM is iso8608.BAND_CPM
    assert envelope.GD_N0_M3 is iso8608.GD_N0_M3 and envelope.CLASSES is iso8608.CLASSES
    assert campaign.CAMPAIGN_SCHEMA["road_class"] == tuple(iso8608.CLASSES)
    assert compare.iso8608 is iso8608 and road_plot.iso8608 is iso8608
    assert cli_road.iso8608 is iso8608
    assert spectra.psd is iso8608.psd and spectra.IsoFit is iso8608.IsoFit
    spec = make_spec(road_class="E", speed_kmh=20, duration_s=10)
    assert (spec.gd_n0_m3, spec.n_lo, spec.n_hi) == (iso8608.GD_N0_M3["E"], *iso8608.BAND_CPM)
    args = build_parser().parse_args(
        ["road", "check", "--class", "D", "--speed-kmh", "10", "--duration-s", "5"]
    )
    assert (args.band_lo, args.band_hi) == iso8608.BAND_CPM


@pytest.mark.parametrize("method", ["spectral", "filtered"])
def test_one_fit_both_estimators_name_the_class(method: str) -> None:
    """A spectral road is periodic: its periodogram and Welch's Hann estimate give the same
    class through the one fit; a filtered road (not periodic) is fitted by Welch."""
    spec = make_spec(road_class="D", speed_kmh=20, duration_s=200, method=method)
    w = generate(spec, 1000, 3).w_m
    seg = fit_segment_s(spec)
    assert (seg is None) == (method == "spectral")
    fits = [iso8608.fit(w, 1000, spec.speed_mps, seg_s=s) for s in {seg, 20.0}]
    for f in fits:
        assert f.road_class == "D"
        assert f.free_waviness == pytest.approx(2.0, abs=0.15)
        assert f.gd_n0_m3 == pytest.approx(iso8608.GD_N0_M3["D"], rel=0.15)
