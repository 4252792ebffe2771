"""The suspension design problem (analysis.design.suspension_opt) and ``vbench optimise``.

Every problem here uses a short road (8 s at 500 Hz, one realisation) to keep the suite fast;
the physics of the objectives is covered by the simulator's own tests.
"""

from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from analysis.design import design_files, nsga2, problem_spec, rounding
from analysis.design import suspension_opt as so
from analysis.design.compromise import compromise, kmeans, normalise
from analysis.design.problem import Problem
from analysis.design.result import Result
from tests.conftest import vbench_exe
from vbench_cli.main import main
from vbench_core.errors import ConfigError
from vbench_physics.suspension import load_suspension

SHORT = problem_spec.RoadSetup(duration_s=8.0, seeds=(3,))
TABLE1 = [2.5, 63.0, 35.0, 3.0, 3.0]
TABLE7_IMPROVED = [3.98, 79.37, 43.27, 5.56, 4.49]
TABLE7_FINAL = [4.0, 80.0, 45.0, 5.5, 4.5]


@pytest.fixture(scope="module")
def problem() -> so.SuspensionProblem:
    return so.SuspensionProblem(problem_spec.ProblemSpec(road=SHORT))


def short_config(tmp_path: Path, extra: str = "") -> Path:
    p = tmp_path / "problem.yaml"
    p.write_text(f"road:\n  duration_s: 8.0\n  seeds: [3]\n{extra}")
    return p


# --- bounds and constraints -------------------------------------------------------------------


def test_bounds_are_table_3(problem: so.SuspensionProblem) -> None:
    np.testing.assert_array_equal(problem.xl, [2.5, 55.0, 20.0, 3.0, 3.0])
    np.testing.assert_array_equal(problem.xu, [7.0, 90.0, 50.0, 9.0, 9.0])
    nproblem = so.as_nsga2_problem(problem)
    assert nproblem.name.startswith("suspension-") and nproblem.n_var == 5
    assert (nproblem.n_obj, nproblem.n_con) == (3, len(so.CONSTRAINTS)) == (3, 10)


def test_original_strut_is_the_reference_and_lifts_its_tyre_at_the_empty_tank(
    problem: so.SuspensionProblem,
) -> None:
    """Table 1's strut is the reference; it meets every constraint but one: at the empty
    tank (1650 kg) it lifts its tyre on this road, so it is infeasible there (feasible full)."""
    ev = problem.evaluate(np.array([TABLE1]))
    np.testing.assert_array_equal(ev.F[0], problem.reference_F)
    lift = so.CONSTRAINTS.index("tyre_lift_off")
    assert np.all(np.delete(ev.G[0], lift) <= 0.0) and ev.G[0, lift] > 0.0
    full = so.SuspensionProblem(problem_spec.ProblemSpec(road=SHORT, sprung_masses_kg=(2400.0,)))
    assert np.all(full.evaluate(np.array([TABLE1])).G <= 0.0)
    # wall: (35 + 10 - 63) / 63
    assert ev.G[0, 0] == pytest.approx((35.0 + 10.0 - 63.0) / 63.0)


def test_wall_margin_is_10_mm() -> None:
    # at the full tank only: a 50 mm rod cannot carry the empty tank (8.2 MPa static)
    full = so.SuspensionProblem(problem_spec.ProblemSpec(road=SHORT, sprung_masses_kg=(2400.0,)))
    X = np.array([[4.0, 60.0, 50.0, 5.0, 5.0], [4.0, 59.5, 50.0, 5.0, 5.0]])
    F, G = full(X)
    assert G[0, 0] == pytest.approx(0.0, abs=1e-12)  # d1 = d2 - 10 mm: on the boundary
    assert G[1, 0] == pytest.approx(0.5 / 59.5)  # 0.5 mm into the wall: infeasible
    assert np.all(F < so.UNSIMULATED_F)  # both simulated (graded objectives for the optimiser)


def test_rod_as_wide_as_the_bore_is_infeasible_and_not_simulated(
    problem: so.SuspensionProblem,
) -> None:
    X = np.array([[4.0, 45.0, 45.0, 5.0, 5.0], [4.0, 45.0, 48.0, 5.0, 5.0], TABLE1])
    F, G = problem(X)
    assert np.all(np.any(G[:2] > 0.0, axis=1))
    assert np.all(F[:2] == so.UNSIMULATED_F)
    np.testing.assert_array_equal(F[2], problem.reference_F)  # the others are unaffected


def test_deflection_constraint_is_the_peak_against_a_third_of_the_stroke(
    problem: so.SuspensionProblem,
) -> None:
    g = so.deflection_constraint(np.array([0.19, 0.20, 0.21]), np.array([0.6, 0.6, 0.6]))
    np.testing.assert_allclose(g, [-0.05, 0.0, 0.05], atol=1e-12)
    base = dict(problem.base.values)
    ev = problem.evaluate_values([base, {**base, "stroke_m": 0.06}])
    peak = ev.peak_deflection_m
    # derived: feasible when the peak is within a third of the 0.6 m stroke (200 mm); the
    # 20-30 mm band is a regression guard (a golden value: 23 mm on this road when written)
    assert 0.0 < peak[0] < 0.6 / 3.0
    assert 0.02 < peak[0] < 0.03
    np.testing.assert_allclose(ev.G[:, 1], peak / (np.array([0.6, 0.06]) / 3.0) - 1.0)
    assert ev.G[0, 1] < 0.0


def test_bad_bounds_in_a_config_name_the_variable(tmp_path: Path) -> None:
    p = short_config(tmp_path, "bounds:\n  d2_mm: [90, 55]\n")
    with pytest.raises(ConfigError, match=r"d2_mm.*lower 90 is not below upper 55"):
        problem_spec.load_problem_spec(p)
    q = short_config(tmp_path, "bounds:\n  d3_mm: [1, 2]\n")
    with pytest.raises(ConfigError, match=r"bounds\.d3_mm"):
        problem_spec.load_problem_spec(q)


# --- common random numbers --------------------------------------------------------------------


def test_same_x_gives_identical_objectives(problem: so.SuspensionProblem) -> None:
    X = np.array([TABLE7_FINAL, [6.0, 70.0, 30.0, 8.0, 4.0]])
    F1, G1 = problem(X)
    F2, G2 = problem(X)
    np.testing.assert_array_equal(F1, F2)
    np.testing.assert_array_equal(G1, G2)
    # a second problem with the same set-up regenerates the very same roads
    F3, _ = so.SuspensionProblem(problem_spec.ProblemSpec(road=SHORT))(X)
    np.testing.assert_array_equal(F1, F3)


def test_every_individual_sees_the_same_road(problem: so.SuspensionProblem) -> None:
    rng = np.random.default_rng(5)
    X = problem.xl + rng.random((6, 5)) * (problem.xu - problem.xl)
    F_batch, _ = problem(X)
    for i in (0, 3, 5):  # alone, or in another batch: the same objectives, bit for bit
        np.testing.assert_array_equal(problem(X[i : i + 1])[0][0], F_batch[i])
        np.testing.assert_array_equal(problem(X[::-1])[0][5 - i], F_batch[i])
    for w, wd, _ in problem.roads:
        assert not w.flags.writeable and not wd.flags.writeable


def test_realisations_are_pooled_as_one_record() -> None:
    def at_full(road: problem_spec.RoadSetup) -> so.SuspensionProblem:  # one condition
        return so.SuspensionProblem(problem_spec.ProblemSpec(road=road, sprung_masses_kg=(2400.0,)))

    two = at_full(problem_spec.RoadSetup(duration_s=8.0, seeds=(3, 4)))
    a = at_full(SHORT)
    b = at_full(problem_spec.RoadSetup(duration_s=8.0, seeds=(4,)))
    # equal windows: the pooled RMS is the root of the mean of the two mean squares
    expect = np.sqrt((a.reference_F**2 + b.reference_F**2) / 2.0)
    np.testing.assert_allclose(two.reference_F, expect, rtol=1e-12)


def test_speeds_and_masses_average_the_conditions_and_take_the_worst_constraint() -> None:
    """Objectives: the mean over (mass, speed) conditions of each one's pooled RMS; the
    precharge constraint: the lightest load, where the static pressure is lowest."""
    X = np.array([TABLE1, [6.0, 70.0, 30.0, 8.0, 4.0]])
    one = {
        (m, v): so.SuspensionProblem(
            problem_spec.ProblemSpec(
                road=problem_spec.RoadSetup(duration_s=8.0, seeds=(3,), speeds_kmh=(v,)),
                sprung_masses_kg=(m,),
            )
        ).evaluate(X)
        for m in (2400.0, 1650.0)
        for v in (10.0, 20.0)
    }
    both = so.SuspensionProblem(
        problem_spec.ProblemSpec(
            road=problem_spec.RoadSetup(duration_s=8.0, seeds=(3,), speeds_kmh=(10.0, 20.0)),
            sprung_masses_kg=(2400.0, 1650.0),
        )
    )
    ev = both.evaluate(X)
    expect = np.mean([e.F for e in one.values()], axis=0)
    np.testing.assert_allclose(ev.F, expect, rtol=1e-12)
    np.testing.assert_array_equal(ev.G[:, 2], one[(1650.0, 10.0)].G[:, 2])
    assert np.all(one[(1650.0, 10.0)].G[:, 2] > one[(2400.0, 10.0)].G[:, 2])
    peak = np.max([e.peak_deflection_m for e in one.values()], axis=0)
    np.testing.assert_array_equal(ev.peak_deflection_m, peak)
    assert len(both.roads) == 2 and len(both.vehicles) == 2
    # hp_original at 1650 kg: P0 / Ps = 12 MPa / 16.92 MPa (hand: 1650 * 9.80665 / A_rod + 1 atm)
    lo = so.SuspensionProblem(problem_spec.ProblemSpec(road=SHORT, sprung_masses_kg=(1650.0,)))
    g = lo.evaluate_values([dict(lo.base.values)]).G[0, 2]
    assert g == pytest.approx(0.709 / 0.9 - 1.0, abs=1e-3)  # P0 <= 0.9 Ps: a margin
    # Table 7's final design cannot carry it: 1650 * 9.80665 / (pi/4 * 45 mm^2) + 1 atm
    # = 10.28 MPa static pressure, below its 12 MPa precharge -> infeasible, not simulated.
    ev7 = lo.evaluate(np.array([TABLE7_FINAL]))
    assert ev7.G[0, 2] == pytest.approx(12e6 / (0.9 * 10.275e6) - 1.0, abs=2e-3)
    assert ev7.F[0, 0] == so.UNSIMULATED_F


def test_cli_roads_and_speeds_and_bad_lists(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from vbench_cli import optimise

    args = optimise_args(["--roads", "3", "--speeds-kmh", "10,15.5", "--sprung-mass-kg", "2400"])
    spec = optimise.problem_spec(args)
    assert spec.road.seeds == (101, 102, 103) and spec.road.speeds_kmh == (10.0, 15.5)
    assert spec.sprung_masses_kg == (2400.0,)
    for flag, bad in (("--speeds-kmh", "10,fast"), ("--sprung-mass-kg", "-5"), ("--roads", "0")):
        rc, _, err = vb(capsys, "optimise", "suspension", flag, bad, "--out", str(tmp_path / "o"))
        assert_one_line_error(rc, err, flag)
    cfg = short_config(tmp_path, "sprung_masses_kg: [2400, 0]\n")
    rc, _, err = vb(capsys, "optimise", "suspension", "--config", str(cfg), "--out", str(tmp_path))
    assert_one_line_error(rc, err, "key 'sprung_masses_kg'")


def optimise_args(extra: list[str]) -> Any:
    import argparse

    from vbench_cli import optimise

    ap = argparse.ArgumentParser()
    optimise.register(ap.add_subparsers())
    return ap.parse_args(["optimise", "suspension", "--out", "x", *extra])


# --- rounding and the written design ----------------------------------------------------------


def test_rounding_reproduces_table_7() -> None:
    np.testing.assert_array_equal(rounding.round_design(TABLE7_IMPROVED), TABLE7_FINAL)


def test_rounding_keeps_bounds_and_the_wall_margin() -> None:
    # bounds clip V0 and the orifices; 56 mm is nearest the 63 mm bore (ISO 3320 has no 55)
    np.testing.assert_array_equal(
        rounding.round_design([7.2, 56.0, 48.0, 2.9, 9.1]), [7.0, 63.0, 50.0, 3.0, 9.0]
    )
    # with rods up to 60 mm, the nearest rod 56 would leave a 3.5 mm wall on the 63 mm bore:
    # it steps down the series to 50 (a 10 mm margin needs d1 <= 53)
    wide = ((2.5, 7.0), (55.0, 90.0), (20.0, 60.0), (3.0, 9.0), (3.0, 9.0))
    np.testing.assert_array_equal(
        rounding.round_design([4.0, 60.0, 57.0, 5.0, 5.0], wide), [4.0, 63.0, 50.0, 5.0, 5.0]
    )


def test_bores_and_rods_are_iso_3320_sizes() -> None:
    """The optimiser's view: the nearest standard bore and rod inside Table 3 (63 or 80 mm;
    20 ... 50 mm), the rest untouched; Table 1's 35 mm rod is not a standard size."""
    X = np.array([[4.1, 70.0, 35.0, 5.3, 4.2], [4.1, 71.6, 37.9, 5.3, 4.2], [3, 55, 20, 3, 3]])
    np.testing.assert_array_equal(
        rounding.standard_sizes(X),
        [[4.1, 63.0, 36.0, 5.3, 4.2], [4.1, 80.0, 36.0, 5.3, 4.2], [3, 63, 20, 3, 3]],
    )
    assert 70 not in rounding.ISO3320_BORES_MM and 35 not in rounding.ISO3320_RODS_MM
    assert {63, 80} == {b for b in rounding.ISO3320_BORES_MM if 55 <= b <= 90}


def test_the_optimiser_sees_standard_sizes(problem: so.SuspensionProblem) -> None:
    fn = so.as_nsga2_problem(problem).fn
    F, G = fn(np.array([[4.0, 70.0, 35.0, 5.0, 5.0]]))
    F0, G0 = problem(np.array([[4.0, 63.0, 36.0, 5.0, 5.0]]))
    np.testing.assert_array_equal(F, F0)
    np.testing.assert_array_equal(G, G0)


def test_the_default_problem_carries_the_full_and_the_empty_tank() -> None:
    """The vehicle YAML's two masses; the problem's name changes with them."""
    default = so.SuspensionProblem(problem_spec.ProblemSpec(road=SHORT))
    assert [v.sprung_mass_kg for v in default.vehicles] == [2400.0, 1650.0]
    full = so.SuspensionProblem(problem_spec.ProblemSpec(road=SHORT, sprung_masses_kg=(2400.0,)))
    assert so.as_nsga2_problem(full).name != so.as_nsga2_problem(default).name


def test_written_yaml_loads_and_equals_the_rounded_design(tmp_path: Path) -> None:
    base = load_suspension("hp_original")
    x = rounding.round_design([5.23, 71.9, 38.2, 6.74, 3.26])
    path = tmp_path / "chosen.yaml"
    path.write_text(design_files.design_yaml(x, base, "test design\nsecond line"))
    s = load_suspension(path)
    np.testing.assert_array_equal(problem_spec.design_of(s.values), x)
    assert s.values["bore_diameter_m"] == 0.08 and s.values["precharge_volume_m3"] == 0.005
    assert s.values["piston_rod_diameter_m"] == 0.04
    changed = {problem_spec.YAML_KEYS[n][0] for n in problem_spec.VARIABLES}
    assert {k: v for k, v in s.values.items() if k not in changed} == {
        k: v for k, v in base.values.items() if k not in changed
    }
    assert list(s.values) == list(base.values)


# --- clustering and the compromise ------------------------------------------------------------


def test_kmeans_recovers_three_blobs() -> None:
    rng = np.random.default_rng(0)
    means = np.array([[0.1, 0.9, 0.5], [0.5, 0.5, 0.1], [0.9, 0.1, 0.9]])
    sizes = (30, 50, 20)
    X = np.vstack(
        [m + 0.03 * rng.standard_normal((n, 3)) for m, n in zip(means, sizes, strict=True)]
    )
    truth = np.repeat(np.arange(3), sizes)
    c = kmeans(X, 3, seed=4)
    np.testing.assert_array_equal(c.labels, truth)  # numbered by the first coordinate
    np.testing.assert_allclose(c.centres, means, atol=0.02)
    # another seed: the same partition and numbering
    np.testing.assert_array_equal(kmeans(X, 3, seed=11).labels, truth)


def hand_front() -> tuple[np.ndarray, np.ndarray]:
    """Three clusters, in SI units: soft (low accel, high deflection), balanced, stiff."""
    F = np.array(
        [
            [0.20, 0.030, 2400.0],
            [0.22, 0.028, 2450.0],
            [0.24, 0.026, 2420.0],  # soft
            [0.48, 0.016, 2300.0],
            [0.50, 0.015, 2250.0],
            [0.52, 0.014, 2280.0],  # balanced
            [0.80, 0.008, 2900.0],
            [0.85, 0.007, 2950.0],
            [0.90, 0.006, 3000.0],  # stiff
        ]
    )
    return F, np.repeat(np.arange(3), 3)


def test_compromise_on_a_hand_made_front() -> None:
    F, labels = hand_front()
    Fn = normalise(F)
    centres = np.array([Fn[labels == j].mean(axis=0) for j in range(3)])
    # balanced: nearest the ideal acceleration/deflection, its middle member
    c = compromise(F, labels, centres, Fn, tyre_limit_n=2750.0)
    assert (c.cluster, c.index) == (1, 4)
    np.testing.assert_array_equal(c.admissible, [True, True, False])
    # comfort first: the softest cluster, its middle member
    c = compromise(F, labels, centres, Fn, 2750.0, priority="comfort")
    assert (c.cluster, c.index) == (0, 1)
    # the tyre premise removes the soft cluster when its load is too large
    c = compromise(F, labels, centres, Fn, 2350.0, priority="comfort")
    assert (c.cluster, c.index) == (1, 4)
    # no limit: the cluster with the largest tyre load is the one excluded
    c = compromise(F, labels, centres, Fn, priority="comfort")
    np.testing.assert_array_equal(c.admissible, [True, True, False])
    assert c.cluster == 0


def test_hypervolume_is_normalised_by_the_original_strut() -> None:
    ref = np.array([0.8, 0.02, 2500.0])
    F = np.array([ref, ref * 0.5, ref * 3.0])
    G = np.array([[-1.0, -1.0, -1.0], [0.1, -1.0, -1.0], [-1.0, -1.0, -1.0]])
    # only the feasible original counts (the halved one is infeasible, the tripled one is
    # beyond the reference point 2): (2 - 1)^3
    assert so.normalised_hypervolume(F, G, ref) == pytest.approx(1.0)


# --- the CLI ----------------------------------------------------------------------------------


def vb(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    try:
        rc = main(list(args))
    except SystemExit as exc:  # argparse usage errors
        rc = int(exc.code or 0)
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(rc: int, err: str, pattern: str) -> None:
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert pattern in lines[0], lines[0]


def test_cli_refuses_an_empty_population(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rc, _, err = vb(
        capsys, "optimise", "suspension", "--pop-size", "0", "--out", str(tmp_path / "o")
    )
    assert_one_line_error(rc, err, "--pop-size must be >= 4")
    assert not (tmp_path / "o").exists()


def test_cli_refuses_an_unknown_problem(capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = vb(capsys, "optimise", "wishbone", "--out", "x")
    assert_one_line_error(rc, err, "invalid choice: 'wishbone'")


def test_cli_refuses_bounds_lower_above_upper(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = short_config(tmp_path, "bounds:\n  V0_L: [7, 2.5]\n")
    rc, _, err = vb(
        capsys, "optimise", "suspension", "--config", str(cfg), "--out", str(tmp_path / "o")
    )
    assert_one_line_error(rc, err, "bounds of 'V0_L': lower 7 is not below upper 2.5")


def test_cli_refuses_a_resume_file_of_another_problem(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    def zdt1(X: np.ndarray) -> tuple[np.ndarray, None]:
        g = 1.0 + 9.0 * X[:, 1:].mean(axis=1)
        return np.column_stack([X[:, 0], g * (1.0 - np.sqrt(X[:, 0] / g))]), None

    toy = Problem("zdt1", zdt1, np.zeros(5), np.ones(5), n_obj=2)
    ckpt = tmp_path / "zdt1.npz"
    nsga2.minimize(toy, pop_size=8, generations=1, seed=0).save(ckpt)
    rc, _, err = vb(
        capsys,
        "optimise",
        "suspension",
        "--config",
        str(short_config(tmp_path)),
        "--pop-size",
        "8",
        "--resume",
        str(ckpt),
        "--out",
        str(tmp_path / "o"),
    )
    assert_one_line_error(rc, err, "it is a run of problem 'zdt1'")
    assert not (tmp_path / "o").exists()


def test_cli_hosts_bench_zdt(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from vbench_cli import optimise

    if optimise.BENCH_ZDT.exists():
        rc, out, err = vb(
            capsys,
            "optimise",
            "bench-zdt",
            "--seeds",
            "1",
            "--generations",
            "2",
            "--problems",
            "zdt1",
            "--algorithms",
            "ours-nsga2",
        )
        assert rc == 0, err
        assert "ZDT benchmark" in out
    monkeypatch.setattr(optimise, "BENCH_ZDT", tmp_path / "bench_zdt.py")
    rc, _, err = vb(capsys, "optimise", "bench-zdt")
    assert_one_line_error(rc, err, "bench-zdt is not available")


def test_cli_run_writes_everything_refuses_overwrite_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = str(short_config(tmp_path))
    out = tmp_path / "designs"
    rc, stdout, err = vb(
        capsys,
        "optimise",
        "suspension",
        "--config",
        cfg,
        "--pop-size",
        "8",
        "--generations",
        "2",
        "--out",
        str(out),
        "--seed",
        "3",
    )
    assert rc == 0, err
    progress = [ln for ln in stdout.splitlines() if ln.startswith("gen ")]
    assert len(progress) == 2 and "evals" in progress[0] and "HV" in progress[0]
    assert " evals     24 " in progress[1] and " front " in progress[1]  # 8 + 2 x 8
    for name in ("front.csv", "front.png", "clusters.csv", "chosen.yaml", "resume.npz"):
        assert (out / name).stat().st_size > 0, name
    chosen = load_suspension(out / "chosen.yaml")
    x = problem_spec.design_of(chosen.values)
    np.testing.assert_allclose(x, rounding.round_design(x), atol=1e-9)  # on the grid
    front = np.genfromtxt(out / "front.csv", delimiter=",", names=True)
    assert set(problem_spec.VARIABLES + so.OBJECTIVES) <= set(front.dtype.names)
    # a second run into the same folder is refused, and leaves the files alone
    before = (out / "front.csv").read_bytes()
    rc, _, err = vb(
        capsys,
        "optimise",
        "suspension",
        "--config",
        cfg,
        "--pop-size",
        "8",
        "--generations",
        "2",
        "--out",
        str(out),
    )
    assert_one_line_error(rc, err, "exists; refusing to overwrite it")
    assert (out / "front.csv").read_bytes() == before
    # resume: two more generations into a new folder
    out2 = tmp_path / "more"
    rc, stdout, err = vb(
        capsys,
        "optimise",
        "suspension",
        "--config",
        cfg,
        "--pop-size",
        "8",
        "--generations",
        "4",
        "--resume",
        str(out / "resume.npz"),
        "--out",
        str(out2),
    )
    assert rc == 0, err
    assert [ln.split()[1] for ln in stdout.splitlines() if ln.startswith("gen ")] == [
        "3/4",
        "4/4",
    ]
    assert Result.load(out2 / "resume.npz").generation == 4


def test_installed_vbench_prints_one_line_and_exits_2(tmp_path: Path) -> None:
    r = subprocess.run(
        [vbench_exe(), "optimise", "suspension", "--pop-size", "0", "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert (
        r.stderr.strip() == "vbench: error: --pop-size must be >= 4 (a population to sort and "
        "select), got 0"
    )
