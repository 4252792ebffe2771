"""Drive files, sweep and noise generators, H1 identification and drive iteration (no ROS)."""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from analysis.drive_iteration import Iteration, Settings, rel_rms_error
from analysis.frf import Frf, Record, identify
from tests.conftest import REPO, vbench_exe
from tests.physics.test_sim_linear_closed_form import _closed_form
from vbench_core.drive import check_drive, load_drive, make_drive, require_drive, write_drive
from vbench_core.drive_signals import log_sweep, multisine, pink_noise
from vbench_core.envelope import load_envelope
from vbench_core.errors import ConfigError, PreflightError
from vbench_core.playback import played
from vbench_physics.model import simulate
from vbench_physics.sensors import load_sensors
from vbench_physics.suspension import load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle

FS = 1000


def _csv(path: Path, header: str, rows: np.ndarray) -> Path:
    path.write_text(header + "\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows))
    return path


def test_drive_file_round_trip_sha_and_derivative(tmp_path: Path) -> None:
    t = np.arange(2000) / FS
    w = 0.01 * np.sin(2 * np.pi * 2.0 * t)
    p = _csv(tmp_path / "d.csv", "t_s,w_m", np.column_stack([t, w]))
    d = load_drive(p, FS)
    assert d.sha256 == hashlib.sha256(p.read_bytes()).hexdigest()
    # no w_dot column: np.gradient, i.e. 2 pi f A cos within O(dt^2)
    inner = slice(1, -1)
    exact = 0.01 * 2 * np.pi * 2.0 * np.cos(2 * np.pi * 2.0 * t)
    assert np.max(np.abs(d.w_dot_mps[inner] - exact[inner])) < 1e-5
    out = write_drive(tmp_path / "o.csv", d.w_m, d.w_dot_mps, FS)
    again = load_drive(out, FS)
    np.testing.assert_allclose(again.w_m, d.w_m, atol=1e-12)
    with pytest.raises(ConfigError, match="refusing to overwrite"):
        write_drive(out, d.w_m, d.w_dot_mps, FS)


def test_resampling_up_is_faithful_and_down_refuses_to_alias(tmp_path: Path) -> None:
    t = np.arange(4000) / 500.0  # 500 Hz file, a 3 Hz sine
    p = _csv(tmp_path / "lo.csv", "t_s,w_m", np.column_stack([t, 0.02 * np.sin(6 * np.pi * t)]))
    d = load_drive(p, FS)
    assert d.n_samples == 8000 and d.file_fs_hz == pytest.approx(500.0)
    tt = np.arange(8000) / FS
    mid = slice(500, 7500)  # away from the filter's edge transients
    assert np.max(np.abs(d.w_m[mid] - 0.02 * np.sin(6 * np.pi * tt[mid]))) < 2e-4
    t2 = np.arange(8000) / 2000.0  # 2 kHz file with a 480 Hz tone: above 0.9 x 500 Hz
    w2 = 0.01 * np.sin(2 * np.pi * 2 * t2) + 1e-3 * np.sin(2 * np.pi * 480 * t2)
    p2 = _csv(tmp_path / "hi.csv", "t_s,w_m", np.column_stack([t2, w2]))
    with pytest.raises(ConfigError, match="would alias"):
        load_drive(p2, FS)
    p3 = _csv(tmp_path / "ok.csv", "t_s,w_m", np.column_stack([t2, 0.01 * np.sin(4 * np.pi * t2)]))
    assert load_drive(p3, FS).n_samples == 4000


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("t_s,x\n0,1\n0.001,2\n", "no column 'w_m'"),
        ("t_s,w_m\n0,0\n0.001,0\n0.003,0\n", "not uniformly sampled"),
        ("t_s,w_m\n0,0\n0.001,abc\n", "not a numeric CSV"),
        ("t_s,w_m\n", "no data rows"),
    ],
)
def test_bad_drive_files_are_one_clear_error(tmp_path: Path, text: str, match: str) -> None:
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ConfigError, match=match):
        load_drive(p, FS)


def test_a_drive_that_does_not_join_itself_is_refused_with_a_reason() -> None:
    env = load_envelope()
    w = np.linspace(0.0, 0.02, 10_000)  # ends 20 mm from where it starts
    with pytest.raises(PreflightError, match="where the drive's end meets its start"):
        require_drive(make_drive(w, None, FS, "ramp"), env)
    big = 0.09 * np.sin(2 * np.pi * 0.5 * np.arange(20_000) / FS) * 1.2  # 108 mm > 100 mm
    with pytest.raises(PreflightError, match=r"would fit scaled by 0\.9"):
        require_drive(make_drive(big, None, FS, "big"), env)


def test_a_drive_the_supervisor_would_trip_on_is_refused_before_it_plays() -> None:
    """A slow sine of 99 mm: inside the envelope's +/-100 mm stroke, beyond the supervisor's
    setpoint stroke trip (0.098 m in safety.yaml): refused before it plays."""
    from vbench_core.safety import load_limits

    lim = load_limits()
    env = load_envelope()
    amp = 0.5 * (lim.stroke_trip_m + env.stroke_m)
    assert lim.stroke_trip_m < amp < env.stroke_m
    t = np.arange(20_000) / FS
    d = make_drive(amp * np.sin(2 * np.pi * 0.2 * t), None, FS, "slow")
    assert check_drive(d, env).ok
    with pytest.raises(PreflightError, match=r"beyond the safety supervisor's trip limit"):
        require_drive(d, env, limits=lim)  # ... not the supervisor's


def test_log_sweep_frequency_amplitude_and_envelope_cap() -> None:
    env = load_envelope()
    w, wd = log_sweep(0.5, 20.0, 30.0, FS, 0.01, "displacement", env, fade_s=1.0)
    # instantaneous frequency from zero crossings, against f1 (f2/f1)^(t/T)
    zc = np.nonzero(np.diff(np.signbit(w)))[0]
    t_mid = (zc[1:] + zc[:-1]) / 2 / FS
    f_zc = 1.0 / (2 * np.diff(zc) / FS)
    f_law = 0.5 * 40.0 ** (t_mid / 30.0)
    sel = (t_mid > 2) & (t_mid < 28)
    np.testing.assert_allclose(f_zc[sel], f_law[sel], rtol=0.03)
    assert np.max(np.abs(w)) == pytest.approx(0.01, rel=1e-3)
    # central differences err by (omega h)^2 / 6 of the velocity: 0.26 % at 20 Hz and 1 kHz
    np.testing.assert_allclose(wd[1:-1], np.gradient(w, 1 / FS)[1:-1], atol=2e-3, rtol=3e-3)
    assert check_drive(make_drive(w, wd, FS, "s"), env).ok
    # asked far beyond the actuator: capped to 80 % of its velocity and acceleration
    w2, wd2 = log_sweep(0.5, 20.0, 30.0, FS, 0.09, "displacement", env)
    assert np.max(np.abs(wd2)) <= 0.8 * env.velocity_mps * 1.01
    assert check_drive(make_drive(w2, wd2, FS, "s2"), env).ok


def test_noise_rms_band_and_spectrum_shape() -> None:
    w, wd = multisine(0.5, 20.0, 60.0, FS, 0.01, seed=3, slope=2.0)
    assert np.std(w) == pytest.approx(0.01, rel=1e-12)
    x = np.abs(np.fft.rfft(w)) ** 2
    f = np.fft.rfftfreq(w.size, 1 / FS)
    assert x[(f < 0.49) | (f > 20.01)].sum() < 1e-20 * x.sum()
    # slope 2: line power ~ f^-2, exactly (deterministic amplitudes)
    i1, i2 = np.argmin(abs(f - 1.0)), np.argmin(abs(f - 10.0))
    assert x[i1] / x[i2] == pytest.approx(100.0, rel=1e-9)
    np.testing.assert_allclose(wd[1:-1], np.gradient(w, 1 / FS)[1:-1], atol=5e-3 * np.abs(wd).max())
    p, _ = pink_noise(0.5, 20.0, 200.0, FS, 0.01, seed=4)
    xp = np.abs(np.fft.rfft(p)) ** 2
    fp = np.fft.rfftfreq(p.size, 1 / FS)
    lo, hi = xp[(fp >= 1) & (fp < 2)].mean(), xp[(fp >= 10) & (fp < 20)].mean()
    assert lo / hi == pytest.approx(10.0, rel=0.25)  # 1/f: mean line power ln2/1 vs ln2/10


def test_h1_identification_on_the_linear_suspension_matches_the_closed_form() -> None:
    veh, act, sen = load_vehicle(), load_actuator(), load_sensors()
    susp = load_suspension("linear")
    recs = []
    for seed in (1, 2):
        w, wd = multisine(0.2, 25.0, 60.0, FS, 0.008, seed=seed, slope=2.0)
        # two periods; the second is steady state (the first lets the start transient die out)
        r = simulate(veh, susp, np.tile(w, 2), np.tile(wd, 2), FS, act, sen, seed)
        recs.append(Record(FS, w, r.sensors.accel_mps2[w.size :, 2], f"noise {seed}"))
    frf = identify(recs, "accel", seg_s=10.0)
    assert frf.n_segments == 2 * 11
    ha, _, _ = _closed_form(veh, 26_000.0, 8_000.0, act, frf.f_hz)
    band = (frf.f_hz >= 0.5) & (frf.f_hz <= 20.0)
    assert np.all(frf.coherence[band] > 0.9)  # sensor noise against little accel at 0.5 Hz
    db = 20 * np.log10(np.abs(frf.h[band]) / np.sqrt(ha[band]))
    print(f"H1 vs closed form, 0.5-20 Hz: max {np.max(np.abs(db)):.3f} dB")
    assert np.max(np.abs(db)) < 1.0  # Welch resolution (0.1 Hz) at the 0.52 Hz body mode


def _exact_frf(h_of_f: np.ndarray, f: np.ndarray) -> Frf:
    return Frf("accel", f, h_of_f, np.ones_like(f), FS, 1, 1.0)


def test_iteration_converges_on_a_linear_plant_and_keeps_the_best_when_error_grows() -> None:
    n = 20_000
    f = np.fft.rfftfreq(n, 1 / FS)
    s = 2j * np.pi * f
    h = s**2 * (1 + 0.3 * s) / (1 + 0.1 * s + 0.01 * s**2)  # any smooth plant

    def plant(d: np.ndarray) -> np.ndarray:
        return np.fft.irfft(np.fft.rfft(d) * h, n)

    rng = np.random.default_rng(1)
    d_true = np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) * ((f > 0.5) & (f < 10)), n)
    target = plant(d_true)
    # the FRF is 20 % off in gain: the loop must still converge, the error shrinking by ~g x 20 %
    it = Iteration(target, FS, _exact_frf(1.2 * h, f), Settings(0.8, (0.3, 20.0), 1e-12, 8, 1e-4))
    it.first_drive()
    k = 0
    while it.update(plant(it.displacement(k))):
        k += 1
    e = it.errors
    assert e[0] == pytest.approx(1 / 6, rel=1e-3)  # 1 - 1/1.2
    # each step leaves 1 - g / 1.2 = 1/3 of the error
    np.testing.assert_allclose(np.array(e[1:]) / np.array(e[:-1]), 1 / 3, rtol=1e-3)
    assert e[-1] <= 1e-4 and "goal" in it.stop_reason and it.best == k
    # an error that grows stops the loop at once and keeps the best drive
    it2 = Iteration(target, FS, _exact_frf(1.2 * h, f), Settings(0.8, (0.3, 20.0), 1e-12, 8, 1e-4))
    it2.first_drive()
    assert it2.update(plant(it2.displacement(0)))
    assert not it2.update(plant(it2.displacement(1)) * 3.0)
    assert it2.best == 0 and "grew" in it2.stop_reason
    assert rel_rms_error(target, target + 5.0) < 1e-12  # offsets are no error


def _vbench(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [vbench_exe(), *args], capture_output=True, text=True, cwd=REPO, timeout=900
    )


def _target(tmp_path: Path) -> Path:
    run = tmp_path / "run.csv"
    r = _vbench(
        "simulate",
        "--suspension",
        "hp_original",
        "--road",
        "D",
        "--speed-kmh",
        "15",
        "--duration-s",
        "60",
        "--seed",
        "77",
        "--csv",
        str(run),
    )
    assert r.returncode == 0, r.stderr
    cols = run.read_text().splitlines()
    i = cols[0].split(",").index("a_s_mps2")
    lines = ["t_s,a_s_mps2"] + [f"{ln.split(',')[0]},{ln.split(',')[i]}" for ln in cols[1:]]
    target = tmp_path / "target.csv"
    target.write_text("\n".join(lines) + "\n")
    return target


def noise_frf(tmp_path: Path) -> Path:
    """The FRF of hp_original from two multisine noise runs of ``vbench simulate --drive``."""
    runs = []
    for seed in (1, 2):
        noise, run = tmp_path / f"noise{seed}.csv", tmp_path / f"noise_run{seed}.csv"
        r = _vbench(
            "drive",
            "make",
            "noise",
            "--band-lo-hz",
            "0.2",
            "--band-hi-hz",
            "20",
            "--rms-m",
            "0.012",
            "--slope",
            "2",
            "--duration-s",
            "120",
            "--seed",
            str(seed),
            "--csv",
            str(noise),
        )
        assert r.returncode == 0, r.stderr
        r = _vbench(
            "simulate",
            "--suspension",
            "hp_original",
            "--drive",
            str(noise),
            "--seed",
            str(seed),
            "--csv",
            str(run),
        )
        assert r.returncode == 0, r.stderr
        runs.append(str(run))
    frf = tmp_path / "frf.npz"
    r = _vbench("drive", "identify", *runs, "--response", "accel", "--frf-out", str(frf))
    assert r.returncode == 0, r.stderr
    return frf


def test_the_bar_offline_iteration_replicates_hp_original_on_class_d(tmp_path: Path) -> None:
    """Target: hp_original, class D, 15 km/h, seed 77, 60 s; FRF from noise, not that road."""
    target, frf = _target(tmp_path), noise_frf(tmp_path)
    r = _vbench(
        "drive",
        "iterate",
        "--target",
        str(target),
        "--frf",
        str(frf),
        "--suspension",
        "hp_original",
        "--iterations",
        "6",
        "--offline",
        "--out",
        str(tmp_path / "it"),
        "--json",
    )
    assert r.returncode in (0, 1), r.stderr
    rep = json.loads(r.stdout)
    errs = [i["rms_error"] for i in rep["iterations"]]
    print(
        f"offline iteration errors: {[round(e, 4) for e in errs]}; PSD within "
        f"{rep['psd_max_abs_db']:.2f} dB over 0.5-15 Hz"
    )
    assert len(errs) <= 6 and rep["final_rms_error"] <= 0.10
    assert rep["final_rms_error"] == pytest.approx(min(errs))
    assert rep["psd_max_abs_db"] <= 1.0
    for i in rep["iterations"]:  # every drive written, and what was played is that file
        assert hashlib.sha256(Path(i["drive"]).read_bytes()).hexdigest() == i["sha256"]
    out = tmp_path / "it"
    for png in ("overlay.png", "errors.png"):  # real PNGs, of the size drawn (110 dpi)
        head = (out / png).read_bytes()[:24]
        assert head[:8] == b"\x89PNG\r\n\x1a\n", png
        w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        assert (w, h) == ((990, 1100) if png == "overlay.png" else (770, 440)), (png, w, h)
    md = (out / "report.md").read_text()
    assert "![Relative RMS error against iteration](errors.png)" in md
    assert "![Target and response](overlay.png)" in md
    assert "*Figure 1." in md and "*Figure 2." in md and "5 s window" in md


def test_iterate_bad_input_is_one_line_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "t.csv"
    bad.write_text("t_s,a_s_mps2,deflection_m\n0,0,0\n0.001,1,1\n")
    frf = tmp_path / "f.npz"
    frf.write_bytes(b"not an npz")
    r = _vbench(
        "drive",
        "iterate",
        "--target",
        str(bad),
        "--frf",
        str(frf),
        "--suspension",
        "hp_original",
        "--offline",
        "--out",
        str(tmp_path / "o"),
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "one channel column" in r.stderr
    r = _vbench("run", "--suspension", "linear", "--drive", str(bad), "--road", "D")
    assert r.returncode == 2 and "--class does not apply" in r.stderr


def test_played_drive_is_the_file_between_the_ramps() -> None:
    w, wd = multisine(0.5, 10.0, 10.0, FS, 0.01, seed=1)
    d = make_drive(w, wd, FS, "m")
    pw, pwd, _ = played(d, 2.0, 2.0)  # type: ignore[arg-type]
    np.testing.assert_array_equal(pw[2000:12000], w)
    assert pw[0] == 0.0 and pw[-1] == 0.0 and pwd[0] == 0.0


def test_campaign_may_name_a_drive_file_and_its_runs_carry_it(tmp_path: Path) -> None:
    import argparse

    from vbench_cli.run import prepare
    from vbench_core.campaign import load_campaign

    w, wd = multisine(0.5, 10.0, 10.0, FS, 0.005, seed=1)
    write_drive(tmp_path / "noise.csv", w, wd, FS)
    camp = tmp_path / "c.yaml"
    camp.write_text("name: c\ndrive: noise.csv\nsuspensions: [linear, hp_original]\n")
    c = load_campaign(camp)
    assert c["drive"] == str(tmp_path / "noise.csv") and c["repeats"] == 1.0
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: c\ndrive: noise.csv\nspeed_kmh: 15\nsuspensions: [linear]\n")
    with pytest.raises(ConfigError, match="'speed_kmh' does not apply to a drive file"):
        load_campaign(bad)
    ns = argparse.Namespace(
        drive=Path(c["drive"]),
        seed=3,
        fs=FS,
        envelope=None,
        ramp_in_s=2.0,
        ramp_out_s=2.0,
        flow_window=8,
        lead_s=0.5,
        vehicle=None,
        actuator_config=None,
        sensors=None,
        safety=None,
        hardware=False,
        realtime=False,
        rerun=None,
        rrd=None,
        foxglove=None,
    )
    spec = prepare(ns, "linear", tmp_path / "bag", None)
    sha = hashlib.sha256((tmp_path / "noise.csv").read_bytes()).hexdigest()
    assert spec.road_params["drive_sha256"] == sha == spec.run_info["drive_sha256"]
    assert spec.total_samples == 2000 + 10_000 + 2000 and spec.run_info["run_samples"] == "10000"


def test_a_target_at_another_rate_is_resampled_and_says_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from vbench_cli.drive import read_target

    t = np.arange(1000) / 500.0
    y = np.sin(2 * np.pi * 1.5 * t)
    slow = _csv(tmp_path / "slow.csv", "t_s,accel", np.column_stack([t, y]))
    channel, got = read_target(slow, 1000)
    assert channel == "accel" and got.size == 2000
    err = capsys.readouterr().err
    assert "is sampled at 500 Hz: resampled to the bench's 1000 Hz (2000 samples)" in err
    t1 = np.arange(2000) / 1000.0
    same = _csv(tmp_path / "same.csv", "t_s,accel", np.column_stack([t1, y.repeat(2)]))
    read_target(same, 1000)
    assert capsys.readouterr().err == ""


def test_the_zoomed_window_is_centred_on_the_largest_excursion_inside_the_record() -> None:
    from vbench_cli.drive_report import zoom_window

    x = np.zeros(20_000)  # 20 s at 1 kHz
    x[12_345] = -3.0  # the largest excursion, below the mean
    assert zoom_window(x, 1000) == (12_345 - 2500, 12_345 + 2500)
    x[12_345], x[100] = 0.0, 5.0  # near the start: the window is kept inside the record
    assert zoom_window(x, 1000) == (0, 5000)
    x[100], x[19_990] = 0.0, 5.0  # near the end
    assert zoom_window(x, 1000) == (15_000, 20_000)
    assert zoom_window(np.ones(3000) * np.arange(3000), 1000) == (0, 3000)  # 3 s: all of it
