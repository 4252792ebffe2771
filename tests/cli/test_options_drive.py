"""The options of ``vbench drive make`` and ``vbench drive iterate`` on a command line.

In process, no ROS; the shared checks and how each test works: tests/cli/option_checks.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.cli.option_checks import (
    csv,
    ok,
    one_line_exit_2,
    run,
)

# --- drive make, drive iterate ------------------------------------------------------------


def test_sweep_amplitude_options_set_displacement_or_acceleration(tmp_path: Path) -> None:
    """A 0.5-10 Hz log sweep, 20 s at 1 kHz, 1 s fades. --displacement-m 0.005: |w| peaks at
    5 mm (far under the caps: 80 % of 100 mm, and of 1.387 m/s / (2 pi 10 Hz) = 22 mm).
    --accel-mps2 2: its acceleration peaks at 2 m/s^2 where the stroke cap does not bind (it
    binds where 2 / (2 pi f)^2 > 0.08 m, i.e. below 0.8 Hz)."""
    common = ["--f-start-hz", "0.5", "--f-stop-hz", "10", "--duration-s", "20"]
    d, a = tmp_path / "d.csv", tmp_path / "a.csv"
    ok(run("drive", "make", "sweep", *common, "--displacement-m", "0.005", "--csv", str(d)))
    ok(run("drive", "make", "sweep", *common, "--accel-mps2", "2", "--csv", str(a)))
    fs, mid = 1000, slice(2000, 18_000)  # clear of the fades
    w = csv(d)["w_m"]
    assert np.max(np.abs(w[mid])) == pytest.approx(0.005, rel=2e-3)
    acc = np.gradient(csv(a)["w_dot_mps"], 1 / fs)
    # f(t) = 0.5 x 20^(t / 20 s): 0.8 Hz at 3.1 s; from 4 s on the amplitude is not capped
    assert np.max(np.abs(acc[4000:18_000])) == pytest.approx(2.0, rel=0.02)
    # displacement amplitude 2 / (2 pi f)^2 falls with f: over the period after t = 17 s
    # (f = 0.5 x 20^0.85 = 6.4 Hz, 1.24 mm) the peak lies between its values at both ends
    wa = csv(a)["w_m"]
    t0, t1 = 17.0, 17.0 + 1 / 6.4
    amp = [2 / (2 * np.pi * 0.5 * 20 ** (t / 20)) ** 2 for t in (t0, t1)]
    peak = np.max(np.abs(wa[int(t0 * fs) : int(t1 * fs)]))
    assert amp[1] * 0.999 < peak < amp[0] * 1.001
    one_line_exit_2(
        run(
            "drive",
            "make",
            "sweep",
            *common,
            "--displacement-m",
            "0.005",
            "--accel-mps2",
            "2",
            "--csv",
            str(tmp_path / "x.csv"),
        ),
        "not allowed with argument",
    )
    one_line_exit_2(
        run(
            "drive",
            "make",
            "sweep",
            *common,
            "--accel-mps2",
            "-1",
            "--csv",
            str(tmp_path / "x.csv"),
        ),
        "must be a finite number > 0",
    )


def test_noise_kind_sets_the_spectrum(tmp_path: Path) -> None:
    """1-16 Hz, 60 s, RMS 2 mm. multisine (flat PSD): the 8-16 Hz octave holds 8 x the power
    of 1-2 Hz (8 Hz of band against 1); pink (1/f): every octave the same power (one seed's
    scatter: about 14 % per octave of 60 random lines)."""
    common = [
        "--band-lo-hz",
        "1",
        "--band-hi-hz",
        "16",
        "--rms-m",
        "0.002",
        "--duration-s",
        "60",
        "--seed",
        "4",
    ]
    ratio = {}
    for kind in ("multisine", "pink"):
        out = tmp_path / f"{kind}.csv"
        ok(run("drive", "make", "noise", "--kind", kind, *common, "--csv", str(out)))
        w = csv(out)["w_m"]
        assert np.sqrt(np.mean((w - w.mean()) ** 2)) == pytest.approx(0.002, rel=1e-6)
        p = np.abs(np.fft.rfft(w)) ** 2
        f = np.fft.rfftfreq(w.size, 1e-3)
        ratio[kind] = p[(f >= 8) & (f < 16)].sum() / p[(f >= 1) & (f < 2)].sum()
    assert ratio["multisine"] == pytest.approx(8.0, rel=0.02)
    assert 0.5 < ratio["pink"] < 2.0
    one_line_exit_2(
        run("drive", "make", "noise", "--kind", "white", *common, "--csv", str(tmp_path / "x.csv")),
        "invalid choice: 'white'",
    )


H0 = 2.0
"""The hand-made FRF: deflection per metre of setpoint, 2.0 at every frequency, coherence 1."""


def flat_frf(path: Path, fs: int) -> Path:
    from analysis.frf import Frf, save_frf

    f = np.linspace(0.0, fs / 2, 501)
    return save_frf(
        Frf("deflection", f, np.full(f.size, H0 + 0j), np.ones(f.size), fs, 8, 10.0), path
    )


def deflection_target(path: Path, fs: int, amp_m: float) -> np.ndarray:
    """20 s of a 1.5 Hz cosine (30 whole periods: on the FFT grid, inside 0.3-20 Hz)."""
    t = np.arange(20 * fs) / fs
    r = amp_m * np.cos(2 * np.pi * 1.5 * t)
    path.write_text(
        "t_s,deflection_m\n" + "".join(f"{a:.6f},{b:.9e}\n" for a, b in zip(t, r, strict=True))
    )
    return r


@pytest.fixture(scope="module")
def iterations(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Two offline iterations on hp_original at 500 Hz, from the same drive 0, at gain 0.4 and
    0.2 (first gain 0.5, regularisation 0.25)."""
    root = tmp_path_factory.mktemp("iterate")
    fs = 500
    frf = flat_frf(root / "frf.npz", fs)
    deflection_target(root / "target.csv", fs, 0.005)
    out = {}
    for name, gain in (("g04", "0.4"), ("g02", "0.2")):
        r = run(
            "drive",
            "iterate",
            "--target",
            str(root / "target.csv"),
            "--frf",
            str(frf),
            "--suspension",
            "hp_original",
            "--offline",
            "--fs",
            str(fs),
            "--iterations",
            "2",
            "--first-gain",
            "0.5",
            "--reg",
            "0.25",
            "--gain",
            gain,
            "--json",
            "--out",
            str(root / name),
        )
        assert r.returncode in (0, 1), r.stderr  # 1: not converged, which a flat FRF is not
        if r.returncode == 1:  # and it says so, with the best error
            assert "goal 0.02 not reached (best " in r.stderr, r.stderr
        out[name] = root / name
    out["target"] = root / "target.csv"
    return out


def test_first_gain_and_reg_set_drive_0(iterations: dict) -> None:
    """Drive 0 = g0 conj(H) / (|H|^2 + reg max|H|^2) x target = 0.5 x 2 / (4 + 0.25 x 4) x r
    = 0.2 r (not 0.8 / 2.002 = 0.3996 r of the defaults)."""
    r = csv(iterations["target"])["deflection_m"]
    d0 = csv(iterations["g04"] / "drive_0.csv")["w_m"]
    np.testing.assert_allclose(d0, 0.2 * (r - r.mean()), rtol=0, atol=1e-9)


def test_gain_scales_the_correction(iterations: dict) -> None:
    """drive 1 - drive 0 = g Hinv (R - Y0), the same drive 0 and response: at g 0.4 it is twice
    the one at 0.2."""
    d0a = csv(iterations["g04"] / "drive_0.csv")["w_m"]
    d0b = csv(iterations["g02"] / "drive_0.csv")["w_m"]
    np.testing.assert_array_equal(d0a, d0b)
    step_a = csv(iterations["g04"] / "drive_1.csv")["w_m"] - d0a
    step_b = csv(iterations["g02"] / "drive_1.csv")["w_m"] - d0b
    assert np.max(np.abs(step_b)) > 1e-5
    np.testing.assert_allclose(step_a, 2 * step_b, rtol=0, atol=1e-8)


def test_iterate_ramps_reach_the_pre_flight(tmp_path: Path) -> None:
    """Drive 0 starts and ends at 0.2 x 80 mm = 16 mm (a cosine): a 10 ms raised-cosine ramp
    to or from it peaks at 16 mm x pi / (2 x 0.01 s) = 2.51 m/s, beyond the envelope's
    1.387 m/s, so the pre-flight refuses drive 0 by name before anything is played; the
    default 2 s ramps peak at 12.6 mm/s."""
    fs = 500
    frf = flat_frf(tmp_path / "frf.npz", fs)
    deflection_target(tmp_path / "target.csv", fs, 0.080)
    args = [
        "drive",
        "iterate",
        "--target",
        str(tmp_path / "target.csv"),
        "--frf",
        str(frf),
        "--suspension",
        "hp_original",
        "--offline",
        "--fs",
        str(fs),
        "--iterations",
        "1",
        "--first-gain",
        "0.5",
        "--reg",
        "0.25",
    ]
    for ramp in ("--ramp-in-s", "--ramp-out-s"):
        r = run(*args, ramp, "0.01", "--out", str(tmp_path / ramp))
        one_line_exit_2(r, "drive 0 refused")
        assert "exceeds 1.387 m/s" in r.stderr and not (tmp_path / ramp / "drive_1.csv").exists()
    r = run(*args, "--out", str(tmp_path / "gentle"), "--json")
    assert r.returncode in (0, 1), r.stderr
    assert json.loads(r.stdout)["iterations"][0]["drive"].endswith("drive_0.csv")


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--gain", "0"], "gain must be in (0, 1], got 0.0"),
        (["--gain", "1.5"], "gain must be in (0, 1], got 1.5"),
        (["--first-gain", "-0.1"], "first gain must be in (0, 1], got -0.1"),
        (["--reg", "0"], "regularisation must be in (0, 1), got 0.0"),
        (["--reg", "1"], "regularisation must be in (0, 1), got 1.0"),
        (["--ramp-in-s", "-1"], "ramp-in must be in (0, 20] s"),
        (["--ramp-out-s", "25"], "ramp-out must be in (0, 20] s"),
    ],
)
def test_bad_iterate_options_are_one_line_exit_2(
    tmp_path: Path, extra: list[str], needle: str
) -> None:
    fs = 500
    frf = flat_frf(tmp_path / "frf.npz", fs)
    deflection_target(tmp_path / "target.csv", fs, 0.005)
    r = run(
        "drive",
        "iterate",
        "--target",
        str(tmp_path / "target.csv"),
        "--frf",
        str(frf),
        "--suspension",
        "hp_original",
        "--offline",
        "--fs",
        str(fs),
        *extra,
        "--out",
        str(tmp_path / "o"),
    )
    one_line_exit_2(r, needle)
