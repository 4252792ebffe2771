"""The options of ``vbench optimise suspension`` on a command line.

In process, no ROS; the shared checks and how each test works: tests/cli/option_checks.py.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.cli.option_checks import (
    csv,
    ok,
    one_line_exit_2,
    run,
)

# --- optimise suspension ------------------------------------------------------------------


@pytest.fixture(scope="module")
def designs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One generation of 8 on an 8 s road (as test_suspension_opt): the defaults; classic
    NSGA-II with one-pass crowding, 2 clusters and each compromise rule."""
    root = tmp_path_factory.mktemp("opt")
    cfg = root / "problem.yaml"
    # the full tank only: 8 random designs rarely include one that carries the empty tank
    cfg.write_text("road:\n  duration_s: 8.0\n  seeds: [3]\nsprung_masses_kg: [2400]\n")
    base = [
        "optimise",
        "suspension",
        "--config",
        str(cfg),
        "--pop-size",
        "8",
        "--generations",
        "1",
        "--seed",
        "2",  # a front on which the two compromise rules pick different clusters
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
        "--pop-size",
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
        (["--generations", "0"], "--generations must be >= 1 (0 only with --resume"),
    ],
)
def test_bad_optimise_options_are_one_line_exit_2(
    tmp_path: Path, extra: list[str], needle: str
) -> None:
    r = run("optimise", "suspension", "--pop-size", "8", "--out", str(tmp_path / "o"), *extra)
    one_line_exit_2(r, needle)
    assert not (tmp_path / "o").exists()
