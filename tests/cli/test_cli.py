"""The ``vbench road`` commands as a user runs them: output, files, and bad input."""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import vbench_exe, vbench_inprocess
from vbench_core.iso8608 import band_sigma
from vbench_core.playback import played
from vbench_core.road import generate, make_spec

run = vbench_inprocess  # main() in this process: the console script is run once, below


def test_road_check_json_has_the_documented_keys() -> None:
    r = subprocess.run(
        [
            vbench_exe(),
            "road",
            "check",
            "--class",
            "D",
            "--speed-kmh",
            "10",
            "--duration-s",
            "200",
            "--seed",
            "1",
            "--highpass-hz",
            "0.1",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in (
        "sigma_band_m",
        "sigma_iso_m",
        "fitted_gd_n0_m3",
        "fitted_w",
        "fitted_class",
        "peak_stroke_m",
        "peak_velocity_mps",
        "preflight_ok",
    ):
        assert key in d
    assert d["sigma_iso_m"] == pytest.approx(0.03045, abs=5e-6)
    assert d["sigma_band_m"] == pytest.approx(d["sigma_iso_m"], rel=0.02)
    assert d["fitted_class"] == "D" and abs(d["fitted_w"] - 2) < 0.1
    assert d["preflight_ok"] is True
    # the peak is that of the played (high-passed, ramped) profile
    spec = make_spec(road_class="D", speed_kmh=10, duration_s=200, highpass_hz=0.1)
    w, wd, _ = played(generate(spec, 1000, 1), 2.0, 2.0)
    assert d["peak_stroke_m"] == pytest.approx(np.max(np.abs(w)), rel=1e-12)
    assert d["peak_velocity_mps"] == pytest.approx(np.max(np.abs(wd)), rel=1e-12)
    # the played road: its sigma, and its fit above 3x the high-pass corner (compare's rule),
    # recomputed here from the played profile
    from vbench_core import iso8608
    from vbench_core.road import fit_segment_s

    prof = generate(spec, 1000, 1)
    u = 10 / 3.6
    assert d["sigma_band_played_m"] == pytest.approx(
        iso8608.band_sigma(prof.w_m, 1000, u, *iso8608.BAND_CPM), rel=1e-12
    )
    band = (max(iso8608.BAND_CPM[0], 3 * 0.1 / u), iso8608.BAND_CPM[1])
    assert d["played_fit_band_cpm"] == pytest.approx(band, rel=1e-12)
    fit = iso8608.fit(prof.w_m, 1000, u, band, seg_s=fit_segment_s(spec))
    assert d["played_fit_gd_n0_m3"] == pytest.approx(fit.free_gd_n0_m3, rel=1e-12)
    assert d["played_fit_class"] == "D"
    text = run(*r.args[1:-1])
    line = next(ln for ln in text.stdout.splitlines() if ln.startswith("played "))
    assert f"sigma in band {d['sigma_band_played_m'] * 1e3:.2f} mm" in line
    assert f"Gd(n0) {fit.free_gd_n0_m3 * 1e6:.1f}e-6 m^3, w {fit.free_waviness:.3f}" in line


def test_road_check_refuses_d_at_40kmh_and_names_the_fix(tmp_path: Path) -> None:
    png = tmp_path / "psd.png"
    r = run(
        "road",
        "check",
        "--class",
        "D",
        "--speed-kmh",
        "40",
        "--duration-s",
        "200",
        "--plot",
        str(png),
    )
    assert r.returncode == 1
    assert "pre-flight FAIL" in r.stdout and "would fit:" in r.stdout
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_road_generate_is_reproducible_and_correct(tmp_path: Path) -> None:
    args = [
        "road",
        "generate",
        "--class",
        "D",
        "--speed-kmh",
        "10",
        "--duration-s",
        "200",
        "--fs",
        "1000",
        "--seed",
        "1",
        "--highpass-hz",
        "0.1",
    ]
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert run(*args, "--csv", str(a)).returncode == 0
    assert run(*args, "--csv", str(b)).returncode == 0
    assert hashlib.sha256(a.read_bytes()).digest() == hashlib.sha256(b.read_bytes()).digest()
    assert a.read_text().splitlines()[0] == "t_s,w_m,w_dot_mps"
    data = np.loadtxt(a, delimiter=",", skiprows=1)
    assert data.shape == (200_000, 3)
    np.testing.assert_allclose(data[:, 0], np.arange(200_000) / 1000, atol=1e-9)
    spec = make_spec(road_class="D", speed_kmh=10, duration_s=200, highpass_hz=0.1)
    prof = generate(spec, 1000, 1)
    np.testing.assert_allclose(data[:, 1], prof.w_m, rtol=1e-8, atol=1e-12)
    # refuses to overwrite
    r = run(*args, "--csv", str(a))
    assert r.returncode == 2 and "refusing to overwrite" in r.stderr
    # with ramps: 2 s either side, starting and ending at rest
    c = tmp_path / "c.csv"
    assert run(*args, "--with-ramps", "--csv", str(c)).returncode == 0
    ramped = np.loadtxt(c, delimiter=",", skiprows=1)
    assert ramped.shape == (204_000, 3)
    assert ramped[0, 1] == 0.0 and ramped[-1, 1] == 0.0 and ramped[-1, 2] == 0.0
    np.testing.assert_allclose(ramped[2000:202_000, 1], data[:, 1])
    # a drive file that would leave the envelope is never written
    bad = tmp_path / "bad.csv"
    r = run(
        "road",
        "generate",
        "--class",
        "D",
        "--speed-kmh",
        "40",
        "--duration-s",
        "200",
        "--csv",
        str(bad),
    )
    assert r.returncode == 2 and "pre-flight refused" in r.stderr and "would fit" in r.stderr
    assert not bad.exists()
    # the file's own record, read back, holds the class sigma (before the high-pass: plain)
    plain = tmp_path / "plain.csv"
    assert (
        run(
            "road",
            "generate",
            "--class",
            "C",
            "--speed-kmh",
            "10",
            "--duration-s",
            "200",
            "--csv",
            str(plain),
        ).returncode
        == 0
    )
    w_plain = np.loadtxt(plain, delimiter=",", skiprows=1)[:, 1]
    iso = make_spec(road_class="C", speed_kmh=10, duration_s=200)
    assert band_sigma(w_plain, 1000, iso.speed_mps) == pytest.approx(0.015225, rel=1e-3)


BAD = [
    (["--class", "Z", "--speed-kmh", "10", "--duration-s", "10"], "unknown ISO 8608 road class"),
    (["--class", "D", "--speed-kmh", "0", "--duration-s", "10"], "speed must be"),
    (["--class", "D", "--speed-kmh", "-5", "--duration-s", "10"], "speed must be"),
    (["--class", "D", "--speed-kmh", "nan", "--duration-s", "10"], "speed must be"),
    (["--class", "D", "--speed-kmh", "10", "--duration-s", "0"], "duration must be"),
    (["--class", "D", "--speed-kmh", "10", "--duration-s", "-1"], "duration must be"),
    (
        ["--class", "D", "--speed-kmh", "40", "--duration-s", "10", "--fs", "50"],
        "must exceed twice the band's top frequency",
    ),
    (["--class", "D", "--speed-kmh", "ten", "--duration-s", "10"], "invalid float value"),
    (["--speed-kmh", "10", "--duration-s", "10"], "give a road class"),
    (["--class", "D", "--speed-kmh", "10", "--duration-s", "10", "--seed", "-3"], "--seed"),
    (
        ["--class", "D", "--speed-kmh", "10", "--duration-s", "10", "--envelope", "/nope.yaml"],
        "not found",
    ),
]


@pytest.mark.parametrize(("args", "needle"), BAD)
def test_bad_input_is_one_line_and_exit_2(args: list[str], needle: str) -> None:
    for cmd in ("check", "generate"):
        extra = ["--csv", "/tmp/vbench-never-written.csv"] if cmd == "generate" else []
        r = run("road", cmd, *args, *extra)
        assert r.returncode == 2, (cmd, r.stdout, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], r.stderr
        assert "Traceback" not in r.stderr
    assert not Path("/tmp/vbench-never-written.csv").exists()


def test_malformed_envelope_yaml(tmp_path: Path) -> None:
    bad = tmp_path / "env.yaml"
    bad.write_text("stroke_m: [0.1\n")
    r = run(
        "road",
        "check",
        "--class",
        "D",
        "--speed-kmh",
        "10",
        "--duration-s",
        "10",
        "--envelope",
        str(bad),
    )
    assert r.returncode == 2 and "YAML syntax error" in r.stderr and str(bad) in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def _subcommands() -> list[list[str]]:
    """Every command path of the parser: [], ["road"], ["road", "check"], ..."""
    import argparse

    from vbench_cli.main import build_parser

    out: list[list[str]] = []

    def walk(p: argparse.ArgumentParser, path: list[str]) -> None:
        out.append(path)
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sub in a.choices.items():
                    walk(sub, [*path, name])

    walk(build_parser(), [])
    return out


SUBCOMMANDS = _subcommands()


def test_the_subcommands_are_all_there() -> None:
    names = {" ".join(p) for p in SUBCOMMANDS}
    for cmd in (
        "road check",
        "road generate",
        "simulate",
        "run",
        "campaign",
        "bag recover",
        "compare",
        "view",
        "replay",
        "optimise suspension",
        "optimise bench-zdt",
    ):
        assert cmd in names, names


@pytest.mark.parametrize("argv", SUBCOMMANDS, ids=[" ".join(p) or "vbench" for p in SUBCOMMANDS])
def test_every_subcommand_has_help(argv: list[str]) -> None:
    r = run(*argv, "--help")
    # each prints its own usage line (bench-zdt's is analysis/bench/bench_zdt.py's, named so)
    assert r.returncode == 0 and r.stdout.startswith(f"usage: {' '.join(['vbench', *argv])} ")
    assert r.stderr == ""


def test_version_is_what_the_bags_record() -> None:
    """``vbench --version`` is the checkout's ``git describe`` (what a run writes as
    ``software`` in its metadata), asked of git here independently."""
    repo = Path(__file__).resolve().parents[2]
    want = subprocess.run(
        ["git", "describe", "--always", "--dirty", "--tags"],
        cwd=repo,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    r = vbench_inprocess("--version")
    assert r.returncode == 0 and r.stdout == f"vbench {want}\n" and want


def test_every_subcommand_is_in_the_command_page() -> None:
    """docs/cli.md lists every leaf subcommand of the parser."""
    page = (Path(__file__).resolve().parents[2] / "docs" / "cli.md").read_text()
    leaves = [
        p for p in SUBCOMMANDS if p and not any(q[: len(p)] == p and q != p for q in SUBCOMMANDS)
    ]
    assert len(leaves) >= 15
    assert [p for p in leaves if f"| `vbench {' '.join(p)}` |" not in page] == []


def test_road_check_warns_of_a_record_shorter_than_the_longest_wavelength() -> None:
    """11.1 m of road (4 s at 10 km/h) cannot hold the ISO band's 90.9 m wavelength: the
    in-band sigma falls short (14.96 mm of 30.45) and road check says why; 200 s does not."""
    short = json.loads(
        vbench_inprocess(
            "road", "check", "--class", "D", "--speed-kmh", "10", "--duration-s", "4", "--json"
        ).stdout
    )
    assert short["sigma_band_m"] < 0.6 * short["sigma_iso_m"]
    assert any(
        "shorter than the band's longest wavelength (1/n_lo = 90.9 m)" in w
        for w in short["warnings"]
    )
    full = json.loads(
        vbench_inprocess(
            "road", "check", "--class", "D", "--speed-kmh", "10", "--duration-s", "200", "--json"
        ).stdout
    )
    assert full["sigma_band_m"] == pytest.approx(full["sigma_iso_m"], rel=1e-9)
    assert not any("longest wavelength" in w for w in full["warnings"])


def test_a_command_imports_only_its_own_module() -> None:
    """``vbench compare`` registers compare alone: it does not load ROS (start time, memory);
    ``vbench --help`` still lists every command."""
    import sys

    code = (
        "import sys\nfrom vbench_cli.main import main\n"
        "try:\n    main(['compare', '--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('rclpy', 'vbench_cli.run', 'vbench_cli.drive') "
        "if m in sys.modules))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip().splitlines()[-1] == "[]"
    from vbench_cli.main import COMMANDS, build_parser

    listed = build_parser().format_help()
    assert all(c in listed for c in COMMANDS)
    only = build_parser(["compare", "a.mcap"])
    assert only.parse_args(["compare", "a.mcap"]).command == "compare"
