"""The ``vbench`` options that were only tested as library calls, passed on a command line.

Each test passes an option through ``main()`` (in this process, no ROS) and checks what it does
against a number worked out here, independently of the code under test: the ISO 8608 band
integral, a linear system's scaling, an ADC's step, a hand-made FRF's inverse, hand-divided
metrics. Bad values of each give exit 2 and one line on stderr. Records are short (12-60 s, often
at 500 Hz) to keep the file cheap.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, vbench_inprocess

run = vbench_inprocess
GD_C = 256e-6
"""ISO 8608 class C, Gd(n0) in m^3 (Table 2 of the standard: 16e-6 x 4^2, A = 16e-6)."""
N0 = 0.1
"""ISO 8608 reference spatial frequency (cycles/m)."""


def band_variance(gd: float, w: float, n_lo: float, n_hi: float) -> float:
    """The ISO 8608 PSD ``Gd (n / n0)^-w`` integrated over [n_lo, n_hi] by hand (m^2)."""
    return gd * N0**w * (n_lo ** (1 - w) - n_hi ** (1 - w)) / (w - 1)


def ok(r: object) -> None:
    assert r.returncode == 0, r.stderr  # type: ignore[attr-defined]


def one_line_exit_2(r: object, needle: str) -> None:
    """Exit 2, one line on stderr naming the problem, no traceback."""
    err = r.stderr.strip()  # type: ignore[attr-defined]
    assert r.returncode == 2, (r.returncode, err)  # type: ignore[attr-defined]
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert needle in err, err


def csv(path: Path) -> dict[str, np.ndarray]:
    """A CSV with a header line, as named columns (read with numpy, not the code under test)."""
    names = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


ROAD = ["--speed-kmh", "10", "--duration-s", "20", "--seed", "3"]


# --- road check / road generate -----------------------------------------------------------


def test_gd_n0_twice_the_class_scales_the_road_by_sqrt_2(tmp_path: Path) -> None:
    """Twice Gd(n0) doubles every spectral line's variance: the same seed's road, x sqrt(2)."""
    a, b = tmp_path / "c.csv", tmp_path / "gd.csv"
    ok(run("road", "generate", "--class", "C", *ROAD, "--out", str(a)))
    ok(run("road", "generate", "--gd-n0", str(2 * GD_C), *ROAD, "--out", str(b)))
    ca, cb = csv(a), csv(b)
    np.testing.assert_allclose(cb["w_m"], math.sqrt(2) * ca["w_m"], rtol=1e-7, atol=1e-14)
    np.testing.assert_allclose(
        cb["w_dot_mps"], math.sqrt(2) * ca["w_dot_mps"], rtol=1e-7, atol=1e-14
    )
    # the spectral record's plain variance is the ISO integral (module docstring of road.py)
    var = band_variance(2 * GD_C, 2.0, 0.011, 2.83)
    assert np.var(cb["w_m"]) == pytest.approx(var, rel=1e-6)


def test_waviness_sets_the_exponent_of_the_road(tmp_path: Path) -> None:
    """w = 2.5: sigma by the ISO integral; the fit finds 2.5 back (test_road_spectral's 0.1)."""
    r = run(
        "road",
        "check",
        "--gd-n0",
        "300e-6",
        "--waviness",
        "2.5",
        "--speed-kmh",
        "20",
        "--duration-s",
        "200",
        "--seed",
        "4",
        "--highpass-hz",
        "0.1",
        "--json",
    )
    d = json.loads(r.stdout)
    # 300e-6 x 0.1^2.5 x (0.011^-1.5 - 2.83^-1.5) / 1.5 = 5.4807e-4 m^2: sigma 23.411 mm
    assert d["sigma_iso_m"] == pytest.approx(0.023411, abs=5e-7)
    assert d["sigma_iso_m"] == pytest.approx(
        math.sqrt(band_variance(300e-6, 2.5, 0.011, 2.83)), rel=1e-12
    )
    assert d["sigma_band_m"] == pytest.approx(d["sigma_iso_m"], rel=1e-9)
    assert d["fitted_w"] == pytest.approx(2.5, abs=0.1)
    assert d["fitted_gd_n0_m3"] == pytest.approx(300e-6, rel=0.1)


def test_band_limits_set_the_band_of_the_reported_sigma() -> None:
    """Class C over 0.05-1.0 cycles/m: 256e-6 x 0.01 x (1/0.05 - 1/1) = 4.864e-5 m^2."""
    args = ["road", "check", "--class", "C", *ROAD, "--json"]
    full = json.loads(run(*args).stdout)
    part = json.loads(run(*args, "--band-lo", "0.05", "--band-hi", "1.0").stdout)
    assert full["sigma_iso_m"] == pytest.approx(
        math.sqrt(256e-8 * (1 / 0.011 - 1 / 2.83)), rel=1e-12
    )
    assert part["sigma_iso_m"] == pytest.approx(math.sqrt(4.864e-5), rel=1e-12)  # 6.974 mm
    assert part["sigma_band_m"] == pytest.approx(part["sigma_iso_m"], rel=1e-9)
    assert part["sigma_band_m"] < 0.5 * full["sigma_band_m"]


def test_method_filtered_is_another_road_of_the_same_class(tmp_path: Path) -> None:
    """Eq. 7 makes other samples; its in-band sigma is the class's within 3 x the one-record
    spread of 5.9 % the README states at 40 km/h (test_road_filtered holds that spread)."""
    args = ["--class", "C", "--speed-kmh", "40", "--duration-s", "200", "--seed", "2"]
    a, b = tmp_path / "s.csv", tmp_path / "f.csv"
    ok(run("road", "generate", *args, "--highpass-hz", "0.1", "--out", str(a)))
    ok(
        run(
            "road",
            "generate",
            *args,
            "--highpass-hz",
            "0.1",
            "--method",
            "filtered",
            "--out",
            str(b),
        )
    )
    ws, wf = csv(a)["w_m"], csv(b)["w_m"]
    assert ws.size == wf.size == 200_000
    assert abs(np.corrcoef(ws, wf)[0, 1]) < 0.2  # another realisation, not a rescaled one
    d = json.loads(run("road", "check", *args, "--method", "filtered", "--json").stdout)
    assert d["method"] == "filtered"
    assert d["sigma_iso_m"] == pytest.approx(0.03045 / 2, abs=5e-6)  # class C: half of D
    assert abs(d["sigma_band_m"] / d["sigma_iso_m"] - 1) < 3 * 0.059
    assert d["fitted_class"] == "C"


def test_ramp_options_set_the_ramps_written(tmp_path: Path) -> None:
    """--with-ramps --ramp-in-s 1.5 --ramp-out-s 0.5 at 1 kHz: 1500 + 20 000 + 500 rows."""
    plain, ramped = tmp_path / "p.csv", tmp_path / "r.csv"
    ok(run("road", "generate", "--class", "C", *ROAD, "--out", str(plain)))
    ok(
        run(
            "road",
            "generate",
            "--class",
            "C",
            *ROAD,
            "--with-ramps",
            "--ramp-in-s",
            "1.5",
            "--ramp-out-s",
            "0.5",
            "--out",
            str(ramped),
        )
    )
    p, r = csv(plain)["w_m"], csv(ramped)["w_m"]
    assert r.size == 1500 + 20_000 + 500
    np.testing.assert_array_equal(r[1500:21_500], p)
    assert r[0] == 0.0 and r[-1] == 0.0
    assert np.all(r[1:1500] != 0.0)  # the ramp-in is 1500 samples of moving road


def test_generate_force_overwrites(tmp_path: Path) -> None:
    out, fresh = tmp_path / "road.csv", tmp_path / "fresh.csv"
    ok(run("road", "generate", "--class", "C", *ROAD, "--out", str(out)))
    args = [
        "road",
        "generate",
        "--class",
        "C",
        "--speed-kmh",
        "10",
        "--duration-s",
        "20",
        "--seed",
        "5",
    ]
    one_line_exit_2(run(*args, "--out", str(out)), "refusing to overwrite")
    ok(run(*args, "--out", str(out), "--force"))
    ok(run(*args, "--out", str(fresh)))
    assert out.read_bytes() == fresh.read_bytes()  # now seed 5's road
    assert not (tmp_path / "road.csv.part").exists()


BAD_ROAD = [
    (["--gd-n0", "-1"], "Gd(n0) must be a finite number > 0"),
    (["--gd-n0", "2"], "outside the plausible 1e-9..1 m^3"),
    (["--gd-n0", "1e-4", "--class", "D"], "give exactly one of a road class"),
    (["--class", "D", "--waviness", "5"], "waviness w = 5 is outside 0.5..4"),
    (["--class", "D", "--waviness", "2.5", "--method", "filtered"], "only makes w = 2"),
    (["--class", "D", "--band-lo", "1", "--band-hi", "0.5"], "n_lo < n_hi"),
    (["--class", "D", "--band-lo", "0"], "n_lo must be a finite number > 0"),
    (["--class", "D", "--band-hi", "nan"], "n_hi must be a finite number > 0"),
    (["--class", "D", "--method", "euler"], "invalid choice: 'euler'"),
    (["--class", "D", "--ramp-in-s", "-1"], "ramp-in must be in (0, 20] s"),
    (["--class", "D", "--ramp-out-s", "30"], "ramp-out must be in (0, 20] s"),
]


@pytest.mark.parametrize("cmd", ["check", "generate"])
@pytest.mark.parametrize(("extra", "needle"), BAD_ROAD)
def test_bad_road_options_are_one_line_exit_2(
    tmp_path: Path, cmd: str, extra: list[str], needle: str
) -> None:
    out = ["--out", str(tmp_path / "x.csv")] if cmd == "generate" else []
    one_line_exit_2(
        run("road", cmd, "--speed-kmh", "10", "--duration-s", "20", *extra, *out), needle
    )
    assert not (tmp_path / "x.csv").exists()


# --- simulate -----------------------------------------------------------------------------

SIM = [
    "simulate",
    "--suspension",
    "linear",
    "--speed-kmh",
    "10",
    "--duration-s",
    "12",
    "--fs",
    "500",
    "--seed",
    "2",
    "--json",
]


@pytest.fixture(scope="module")
def sim_base(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, dict[str, np.ndarray]]:
    """Class C, linear suspension, shipped servo and sensors: the report and the CSV."""
    out = tmp_path_factory.mktemp("sim") / "base.csv"
    r = run(*SIM, "--class", "C", "--out", str(out))
    ok(r)
    return json.loads(r.stdout), csv(out)


def test_simulate_gd_n0_scales_a_linear_bench_by_sqrt_2(sim_base: tuple[dict, dict]) -> None:
    """The linear strut and the servo are linear: twice Gd(n0), every true RMS x sqrt(2)."""
    base, _ = sim_base
    r = run(*SIM, "--gd-n0", str(2 * GD_C))
    ok(r)
    d = json.loads(r.stdout)
    assert d["road"].startswith("Gd(n0)=0.000512 m^3")
    assert base["lift_off_samples"] == d["lift_off_samples"] == 0  # nothing nonlinear happened
    for key in ("rms_accel_mps2", "rms_deflection_m", "rms_tire_load_n", "peak_deflection_m"):
        assert d[key] == pytest.approx(math.sqrt(2) * base[key], rel=1e-9), key


def test_simulate_waviness_and_band_reach_the_played_road(tmp_path: Path) -> None:
    """w = 2.5 over 0.05-1.0 cycles/m: the stationary part of the played road (spectral, so
    its variance is the integral) holds 256e-6 x 0.1^2.5 x (0.05^-1.5 - 1) / 1.5 = 4.7732e-5 m^2.
    """
    out = tmp_path / "w.csv"
    ok(
        run(
            *SIM,
            "--gd-n0",
            str(GD_C),
            "--waviness",
            "2.5",
            "--band-lo",
            "0.05",
            "--band-hi",
            "1.0",
            "--out",
            str(out),
        )
    )
    w = csv(out)["w_m"][1000:7000]  # the 2 s ramp-in at 500 Hz, then 12 s of road
    assert np.var(w) == pytest.approx(4.7732e-5, rel=1e-4)
    assert np.var(w) == pytest.approx(band_variance(GD_C, 2.5, 0.05, 1.0), rel=1e-6)


def test_simulate_method_plays_the_filtered_road(tmp_path: Path, sim_base: tuple) -> None:
    """--method filtered plays Eq. 7's road: the one ``road generate --method filtered`` writes."""
    out, road = tmp_path / "f.csv", tmp_path / "road.csv"
    r = run(*SIM, "--class", "C", "--method", "filtered", "--out", str(out))
    ok(r)
    assert json.loads(r.stdout)["method"] == "filtered"
    ok(
        run(
            "road",
            "generate",
            "--class",
            "C",
            "--speed-kmh",
            "10",
            "--duration-s",
            "12",
            "--fs",
            "500",
            "--seed",
            "2",
            "--method",
            "filtered",
            "--out",
            str(road),
        )
    )
    played = csv(out)["w_m"][1000:7000]
    np.testing.assert_allclose(played, csv(road)["w_m"], rtol=1e-7, atol=1e-13)
    assert not np.allclose(played, sim_base[1]["w_m"][1000:7000])


def test_simulate_ramps_and_settle_set_the_record_and_the_window(tmp_path: Path) -> None:
    """Ramps 1.5 s / 0.5 s, settle 2 s, 12 s at 500 Hz: 750 + 6000 + 250 rows; the window is
    samples 750 + 1000 to 750 + 6000, i.e. 3.5-13.5 s, 5000 samples (not 7-14 s by default)."""
    out = tmp_path / "r.csv"
    r = run(
        *SIM,
        "--class",
        "C",
        "--ramp-in-s",
        "1.5",
        "--ramp-out-s",
        "0.5",
        "--settle-s",
        "2",
        "--out",
        str(out),
    )
    ok(r)
    d = json.loads(r.stdout)
    assert d["window_s"] == [3.5, 13.5]
    c = csv(out)
    assert c["t_s"].size == 7000
    assert c["w_m"][0] == 0.0 and c["w_m"][-1] == 0.0
    # the analysis window is those 5000 samples: the true RMS deflection read back from the CSV
    defl = c["deflection_m"][1750:6750]
    assert d["rms_deflection_m"] == pytest.approx(np.std(defl), rel=1e-6)


def test_simulate_default_window_is_5_s_after_a_2_s_ramp(sim_base: tuple[dict, dict]) -> None:
    base, c = sim_base
    assert base["window_s"] == [7.0, 14.0] and c["t_s"].size == 1000 + 6000 + 1000
    assert base["rms_deflection_m"] == pytest.approx(np.std(c["deflection_m"][3500:7000]), rel=1e-6)


def test_simulate_sensors_and_actuator_config_files(tmp_path: Path, sim_base: tuple) -> None:
    """A sensors file with the pull-wire at 0.100 m and no noise: its reading is the deflection
    plus 0.100 m, to the 16-bit ADC's half step over 0.25 m (1.9 um). An actuator file with
    ``mode: ideal``: the platen is the setpoint exactly (the servo lags it)."""
    shipped = REPO / "sim_nodes" / "vbench_physics" / "config"
    sensors = tmp_path / "sensors.yaml"
    sensors.write_text(
        (shipped / "sensors.yaml")
        .read_text()
        .replace("wire_offset_m: 0.125", "wire_offset_m: 0.100")
        .replace("wire_noise_m: 2.0e-5", "wire_noise_m: 0.0")
    )
    actuator = tmp_path / "actuator.yaml"
    actuator.write_text(
        (shipped / "actuator.yaml").read_text().replace("mode: servo", "mode: ideal")
    )
    out = tmp_path / "s.csv"
    r = run(
        *SIM,
        "--class",
        "C",
        "--sensors",
        str(sensors),
        "--actuator-config",
        str(actuator),
        "--out",
        str(out),
    )
    ok(r)
    assert json.loads(r.stdout)["actuator"] == "ideal"
    c, base = csv(out), sim_base[1]
    half_lsb = 0.25 / 2**16 / 2
    assert np.max(np.abs(c["wire_m"] - c["deflection_m"] - 0.100)) <= half_lsb * 1.001
    assert np.max(np.abs(base["wire_m"] - base["deflection_m"] - 0.125)) > 2 * half_lsb  # noise
    np.testing.assert_array_equal(c["x_a_m"], c["w_m"])
    assert np.max(np.abs(base["x_a_m"] - base["w_m"])) > 1e-5


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--settle-s", "-1"], "settle time must be >= 0 s, got -1"),
        (["--settle-s", "12"], "settle time 12 s is not shorter than the run"),
        (["--sensors", "/nonexistent/sensors.yaml"], "sensors file '/nonexistent/sensors.yaml'"),
        (["--actuator-config", "/nonexistent/a.yaml"], "actuator file '/nonexistent/a.yaml'"),
        (["--gd-n0", "0"], "Gd(n0) must be a finite number > 0"),
        (["--waviness", "0.1"], "waviness w = 0.1 is outside 0.5..4"),
        (["--band-lo", "3"], "n_lo < n_hi"),
        (["--method", "ar1"], "invalid choice: 'ar1'"),
        (["--ramp-in-s", "0"], "ramp-in must be in (0, 20] s"),
        (["--ramp-out-s", "-2"], "ramp-out must be in (0, 20] s"),
    ],
)
def test_bad_simulate_options_are_one_line_exit_2(extra: list[str], needle: str) -> None:
    road = [] if "--gd-n0" in extra else ["--class", "C"]
    one_line_exit_2(run(*SIM, *road, *extra), needle)


def test_bad_values_inside_sensors_and_actuator_files_name_the_key(tmp_path: Path) -> None:
    shipped = REPO / "sim_nodes" / "vbench_physics" / "config"
    sensors = tmp_path / "sensors.yaml"
    sensors.write_text(
        (shipped / "sensors.yaml").read_text().replace("wire_noise_m: 2.0e-5", "wire_noise_m: 5.0")
    )
    one_line_exit_2(run(*SIM, "--class", "C", "--sensors", str(sensors)), "wire_noise_m")
    actuator = tmp_path / "actuator.yaml"
    actuator.write_text(
        (shipped / "actuator.yaml").read_text().replace("bandwidth_hz: 40.0", "bandwidth_hz: -3")
    )
    one_line_exit_2(run(*SIM, "--class", "C", "--actuator-config", str(actuator)), "bandwidth_hz")


# --- compare --baseline -------------------------------------------------------------------

REFERENCE = [REPO / "bags" / "reference" / s for s in ("air_spring", "hp_original", "hp_optimised")]


def test_compare_baseline_sets_what_the_changes_are_taken_against() -> None:
    """The changes are 100 (mean - baseline mean) / baseline mean, divided here by hand from
    the per-run values the same report lists."""
    default = json.loads(run("compare", *map(str, REFERENCE), "--json").stdout)
    r = run("compare", *map(str, REFERENCE), "--baseline", "air_spring", "--json")
    ok(r)
    air = json.loads(r.stdout)
    assert default["baseline"] == "hp_original" and air["baseline"] == "air_spring"
    values = {run_["suspension"]: run_ for run_ in air["runs"]}  # one run per suspension
    keys = list(air["change_pct_vs_baseline"]["air_spring"])
    assert "rms_accel" in keys

    def change(s: str, base: str, k: str) -> float:
        b = values[base][k]
        return 100 * (values[s][k] - b) / b if b else math.nan  # a zero count: no ratio

    for s in ("air_spring", "hp_original", "hp_optimised"):
        for k in keys:
            got, want = air["change_pct_vs_baseline"][s][k], change(s, "air_spring", k)
            assert got == pytest.approx(want, rel=1e-12, nan_ok=True), (s, k)
            got, want = default["change_pct_vs_baseline"][s][k], change(s, "hp_original", k)
            assert got == pytest.approx(want, rel=1e-12, nan_ok=True), (s, k)
    assert air["change_pct_vs_baseline"]["air_spring"]["rms_accel"] == 0.0
    assert air["change_pct_vs_baseline"]["hp_original"]["rms_accel"] != pytest.approx(0.0)
    one_line_exit_2(
        run("compare", *map(str, REFERENCE), "--baseline", "linear"),
        "baseline 'linear' is not among the runs",
    )


# --- optimise suspension ------------------------------------------------------------------


@pytest.fixture(scope="module")
def designs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One generation of 8 on an 8 s road (as test_suspension_opt): the defaults; classic
    NSGA-II with one-pass crowding, 2 clusters and each compromise rule."""
    root = tmp_path_factory.mktemp("opt")
    cfg = root / "problem.yaml"
    cfg.write_text("road:\n  duration_s: 8.0\n  seeds: [3]\n")
    base = [
        "optimise",
        "suspension",
        "--config",
        str(cfg),
        "--pop",
        "8",
        "--generations",
        "1",
        "--seed",
        "3",
    ]
    classic = ["--algorithm", "nsga2", "--survival", "crowding", "--k", "2"]
    runs = {
        "default": [],
        "comfort": [*classic, "--priority", "comfort"],
        "balanced": [*classic, "--priority", "balanced"],
    }
    out = {}
    for name, extra in runs.items():
        r = run(*base, *extra, "--out", str(root / name))
        ok(r)
        out[name] = root / name
    return out


def clusters(folder: Path) -> dict[str, np.ndarray]:
    """clusters.csv as columns (its design columns are empty but on the chosen row: NaN)."""
    data = np.genfromtxt(folder / "clusters.csv", delimiter=",", names=True, ndmin=1)
    return {n: data[n] for n in data.dtype.names}


def test_algorithm_and_survival_change_the_run_and_are_recorded(designs: dict) -> None:
    from analysis.design.result import Result

    default = Result.load(designs["default"] / "resume.npz")
    classic = Result.load(designs["comfort"] / "resume.npz")
    assert (default.algorithm, default.survival) == ("improved", "pruning")
    assert (classic.algorithm, classic.survival) == ("nsga2", "crowding")
    # the same seed's first population, then another selection: other survivors
    assert not np.array_equal(np.sort(default.X, axis=0), np.sort(classic.X, axis=0))


def test_k_sets_the_number_of_clusters(designs: dict) -> None:
    front = csv(designs["comfort"] / "front.csv")
    for name, k in (("default", 3), ("comfort", 2), ("balanced", 2)):
        c = clusters(designs[name])
        assert c["cluster"].tolist() == list(range(k)), name
        n_front = csv(designs[name] / "front.csv")["rms_accel_mps2"].size
        assert int(c["size"].sum()) == n_front
    assert front["rms_accel_mps2"].size >= 2


def test_priority_picks_the_cluster_its_rule_names(designs: dict) -> None:
    """Same front (same algorithm and seed): 'comfort' takes the admissible cluster of lowest
    mean acceleration, 'balanced' the one whose normalised (accel, deflection) centre is
    nearest (0, 0) (section 3.2.2, analysis.design.compromise.compromise)."""
    comfort, balanced = clusters(designs["comfort"]), clusters(designs["balanced"])
    for col in ("size", "rms_accel_mps2", "rms_deflection_m", "admissible"):
        np.testing.assert_array_equal(comfort[col], balanced[col])
    adm = np.flatnonzero(comfort["admissible"] == 1)
    want_comfort = adm[np.argmin(comfort["rms_accel_mps2"][adm])]
    dist = np.hypot(balanced["rms_accel_mps2_centre_n"], balanced["rms_deflection_m_centre_n"])
    want_balanced = adm[np.argmin(dist[adm])]
    assert np.flatnonzero(comfort["chosen"] == 1).tolist() == [want_comfort]
    assert np.flatnonzero(balanced["chosen"] == 1).tolist() == [want_balanced]
    assert want_comfort != want_balanced  # on this front the two rules disagree


def test_resume_checks_the_survival_asked_for(designs: dict, tmp_path: Path) -> None:
    cfg = designs["default"].parent / "problem.yaml"
    r = run(
        "optimise",
        "suspension",
        "--config",
        str(cfg),
        "--pop",
        "8",
        "--generations",
        "2",
        "--resume",
        str(designs["default"] / "resume.npz"),
        "--survival",
        "crowding",
        "--out",
        str(tmp_path / "o"),
    )
    one_line_exit_2(r, "it is a run with survival 'pruning', not 'crowding'")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--algorithm", "spea2"], "invalid choice: 'spea2'"),
        (["--survival", "random"], "invalid choice: 'random'"),
        (["--k", "0"], "--k must be >= 1, got 0"),
        (["--k", "two"], "invalid int value: 'two'"),
        (["--priority", "cost"], "invalid choice: 'cost'"),
    ],
)
def test_bad_optimise_options_are_one_line_exit_2(
    tmp_path: Path, extra: list[str], needle: str
) -> None:
    r = run("optimise", "suspension", "--pop", "8", "--out", str(tmp_path / "o"), *extra)
    one_line_exit_2(r, needle)
    assert not (tmp_path / "o").exists()


# --- view ---------------------------------------------------------------------------------


def test_view_name_by_names_the_entities_and_force_overwrites(tmp_path: Path) -> None:
    """Two reference runs, both seed 1: by suspension ``air_spring``, ``hp_original``; by seed
    ``1`` and ``1_2`` (a clash takes ``_2``). A second --save is refused unless --force."""
    from tests.analysis.test_rerun_view import read_rrd

    out = tmp_path / "v.rrd"
    bags = [str(p) for p in REFERENCE[:2]]
    ok(run("view", *bags, "--save", str(out), "--decimate", "50"))
    rows, _, _, _ = read_rrd(out)
    assert {p.split("/")[2] for p in rows if p.startswith("/runs/")} == {
        "air_spring",
        "hp_original",
    }
    before = out.read_bytes()
    r = run("view", *bags, "--save", str(out), "--decimate", "50", "--name-by", "seed")
    one_line_exit_2(r, "exists; refusing to overwrite it (use --force)")
    assert out.read_bytes() == before
    r = run("view", *bags, "--save", str(out), "--decimate", "50", "--name-by", "seed", "--force")
    ok(r)
    assert r.stdout.strip().endswith("2 run(s): 1, 1_2")
    rows, _, _, _ = read_rrd(out)
    assert {p.split("/")[2] for p in rows if p.startswith("/runs/")} == {"1", "1_2"}
    one_line_exit_2(
        run("view", *bags, "--save", str(tmp_path / "x.rrd"), "--name-by", "date"),
        "invalid choice: 'date'",
    )


# --- drive make, drive iterate ------------------------------------------------------------


def test_sweep_amplitude_options_set_displacement_or_acceleration(tmp_path: Path) -> None:
    """A 0.5-10 Hz log sweep, 20 s at 1 kHz, 1 s fades. --displacement-m 0.005: |w| peaks at
    5 mm (far under the caps: 80 % of 100 mm, and of 1.387 m/s / (2 pi 10 Hz) = 22 mm).
    --accel-mps2 2: its acceleration peaks at 2 m/s^2 where the stroke cap does not bind (it
    binds where 2 / (2 pi f)^2 > 0.08 m, i.e. below 0.8 Hz)."""
    common = ["--f-start-hz", "0.5", "--f-stop-hz", "10", "--duration-s", "20"]
    d, a = tmp_path / "d.csv", tmp_path / "a.csv"
    ok(run("drive", "make", "sweep", *common, "--displacement-m", "0.005", "--out", str(d)))
    ok(run("drive", "make", "sweep", *common, "--accel-mps2", "2", "--out", str(a)))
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
            "--out",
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
            "--out",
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
        ok(run("drive", "make", "noise", "--kind", kind, *common, "--out", str(out)))
        w = csv(out)["w_m"]
        assert np.sqrt(np.mean((w - w.mean()) ** 2)) == pytest.approx(0.002, rel=1e-6)
        p = np.abs(np.fft.rfft(w)) ** 2
        f = np.fft.rfftfreq(w.size, 1e-3)
        ratio[kind] = p[(f >= 8) & (f < 16)].sum() / p[(f >= 1) & (f < 2)].sum()
    assert ratio["multisine"] == pytest.approx(8.0, rel=0.02)
    assert 0.5 < ratio["pink"] < 2.0
    one_line_exit_2(
        run("drive", "make", "noise", "--kind", "white", *common, "--out", str(tmp_path / "x.csv")),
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


# --- bench check: the values refused before anything listens or moves ---------------------


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--discovery-s", "0.05"], "--discovery-s must be in [0.1, 120] s, got 0.05"),
        (["--discovery-s", "nan"], "--discovery-s must be in [0.1, 120] s, got nan"),
        (["--lead-s", "0.01"], "--lead-s must be in [0.05, 5] s, got 0.01"),
        (["--lead-s", "-1"], "--lead-s must be in [0.05, 5] s, got -1"),
        (["--move", "--amplitude-mm", "0"], "motion amplitude must be in (0, "),
        (["--move", "--period-s", "0.1"], "motion period must be in [0.5, 60] s, got 0.1 s"),
        (["--move", "--move-s", "0.5"], "motion duration 0.5 s is shorter than its period"),
    ],
)
def test_bad_bench_check_options_are_one_line_exit_2(extra: list[str], needle: str) -> None:
    """Refused before ROS starts (no --domain-id here: it would set this process's domain)."""
    one_line_exit_2(run("bench", "check", *extra), needle)


# --- run / campaign, in process: what they refuse before a process starts -------------------


@pytest.fixture
def ros_env_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    """``run`` and ``campaign`` set this process's discovery range (configure_network): put it
    back after the test, as it was."""
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def test_rerun_bind_reaches_the_viewer_run_and_campaign_start(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, ros_env_kept: None
) -> None:
    """``--rerun`` (default URL) starts a viewer listening on ``--rerun-bind``. A real one needs
    a display, so its start is replaced by one that records the bind and refuses, as a viewer
    without a display does: one line, exit 2, before any process starts."""
    from analysis import rerun_view
    from analysis.rerun_view import ViewerError

    seen: list[str] = []

    def spawn(exe: str, port: int = 0, bind: str = "", headless: bool = False) -> None:
        seen.append(bind)
        raise ViewerError("no display (test)")

    monkeypatch.setattr(rerun_view, "spawn_viewer", spawn)
    monkeypatch.setattr(rerun_view, "viewer_executable", lambda: "rerun")
    camp = tmp_path / "c.yaml"
    camp.write_text("name: c\nroad_class: C\nspeed_kmh: 10\nduration_s: 2\nsuspensions: [linear]\n")
    base = [
        "run",
        "--suspension",
        "linear",
        "--road",
        "C",
        "--speed-kmh",
        "10",
        "--duration-s",
        "2",
    ]
    for args in (
        base,
        [*base, "--rerun-bind", "0.0.0.0"],
        ["campaign", str(camp), "--rerun-bind", "::"],
    ):
        r = run(*args, "--rerun", "--out", str(tmp_path / "bags"))
        one_line_exit_2(r, "vbench: error: no display (test)")
    assert seen == ["127.0.0.1", "0.0.0.0", "::"]
    assert not (tmp_path / "bags" / "c").exists()


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--band-lo", "1", "--band-hi", "0.5"], "n_lo < n_hi"),
        (["--lead-s", "0.01"], "--lead-s must be in [0.05, 5] s, got 0.01"),
        (["--sensors", "/nonexistent/s.yaml"], "sensors file '/nonexistent/s.yaml' not found"),
        (["--actuator-config", "/nonexistent/a.yaml"], "actuator file '/nonexistent/a.yaml'"),
        (["--ramp-in-s", "0"], "ramp-in must be in (0, 20] s"),
        (["--waviness", "9"], "waviness w = 9 is outside 0.5..4"),
        (["--method", "ar1"], "invalid choice: 'ar1'"),
    ],
)
def test_bad_run_options_are_refused_before_any_process(
    tmp_path: Path, extra: list[str], needle: str, ros_env_kept: None
) -> None:
    """``vbench run`` validates everything before it starts a process (so no ROS here)."""
    r = run(
        "run",
        "--suspension",
        "linear",
        "--road",
        "C",
        "--speed-kmh",
        "10",
        "--duration-s",
        "2",
        "--out",
        str(tmp_path / "bags"),
        *extra,
    )
    one_line_exit_2(r, needle)
    assert not any((tmp_path / "bags").glob("*"))


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--lead-s", "6"], "--lead-s must be in [0.05, 5] s, got 6"),
        (["--sensors", "/nonexistent/s.yaml"], "sensors file '/nonexistent/s.yaml' not found"),
        (["--actuator-config", "/nonexistent/a.yaml"], "actuator file '/nonexistent/a.yaml'"),
    ],
)
def test_bad_campaign_options_are_refused_before_any_run(
    tmp_path: Path, extra: list[str], needle: str, ros_env_kept: None
) -> None:
    camp = tmp_path / "c.yaml"
    camp.write_text("name: c\nroad_class: C\nspeed_kmh: 10\nduration_s: 2\nsuspensions: [linear]\n")
    one_line_exit_2(run("campaign", str(camp), "--out", str(tmp_path / "bags"), *extra), needle)
    assert not (tmp_path / "bags" / "c").exists()


# --- output paths ----------------------------------------------------------------------------


def test_a_refused_run_leaves_no_out_folder_and_a_file_as_out_is_one_line(tmp_path: Path) -> None:
    """A run refused for bad input creates nothing; --out naming a file (or a path through one)
    is one line and exit 2, not a traceback. All refused before any ROS process starts."""
    args = [
        "run",
        "--suspension",
        "hp_original",
        "--road",
        "D",
        "--speed-kmh",
        "10",
        "--duration-s",
        "3",
        "--seed",
        "1",
        "--highpass-hz",
        "0.1",
        "--name",
        "a",
    ]
    bad = [*args[:2], "no_such_suspension", *args[3:]]
    one_line_exit_2(run(*bad, "--out", str(tmp_path / "new" / "sub")), "no_such_suspension")
    assert not (tmp_path / "new").exists()
    f = tmp_path / "a_file"
    f.write_text("x")
    one_line_exit_2(run(*args, "--out", str(f)), "File exists")
    one_line_exit_2(run(*args, "--out", str(f / "sub")), "Not a directory")
    assert f.read_text() == "x"


@pytest.mark.parametrize("unbuffered", ["1", ""])
def test_output_to_a_closed_pipe_exits_quietly(unbuffered: str) -> None:
    """``vbench ... --json | head``: the reader went away (here before the first byte); no
    traceback and nothing on stderr, exit 141 (as a shell reports SIGPIPE), buffered or not."""
    import os
    import subprocess

    from tests.conftest import vbench_exe

    r, w = os.pipe()
    os.close(r)  # every write to w fails with EPIPE
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    if unbuffered:
        env["PYTHONUNBUFFERED"] = unbuffered
    p = subprocess.run(
        [vbench_exe(), "road", "check", "--road", "D", *ROAD, "--json"],
        stdout=w,
        stderr=subprocess.PIPE,
        env=env,
        timeout=120,
    )
    os.close(w)
    err = p.stderr.decode()
    assert p.returncode == 141 and err == "", (p.returncode, err)
