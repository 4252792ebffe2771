"""Progress a person can plan with (issue 24 section 4): the run's bar with sample time and an
ETA, the live RMS labelled, a campaign's run k of n with its ETA and its closing table, and the
ETAs of optimise and bench-zdt."""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from bench_nodes.runner import Progress, eta_s, progress_line
from tests.conftest import vbench_inprocess
from vbench_cli.campaign import campaign_line, campaign_table
from vbench_core.eta import fmt_duration, remaining_s


def test_eta_is_the_pace_since_the_first_sample_seen() -> None:
    pr = Progress(sample=1000, total=64_000, first=(100.0, 0))
    assert eta_s(pr, 100.0) is None  # no time gone: no pace yet
    pr.sample = 16_000  # 16 000 samples in 4 s: 4000 per s, 48 000 to go
    assert eta_s(pr, 104.0) == pytest.approx(12.0)
    assert eta_s(Progress(sample=5, total=10), 1.0) is None  # no first sample seen


def test_durations_read_as_a_person_says_them() -> None:
    assert [fmt_duration(x) for x in (0.4, 42.0, 185.0, 3720.0)] == [
        "0 s",
        "42 s",
        "3 min 05 s",
        "1 h 02 min",
    ]


def test_the_bar_shows_sample_time_eta_and_a_labelled_rms() -> None:
    pr = Progress(sample=16_000, total=64_000, state="run", rms_accel="0.621", first=(0.0, 0))
    line = progress_line(pr, now=4.0)
    assert "[#######-----------------------]  25.0% 16.0/64.0 s ETA 12 s run" in line
    assert "rms a 0.621 m/s^2 incl. ramps" in line
    pr.sample = 64_000
    done = progress_line(pr, now=16.0)
    assert "100.0% 64.0/64.0 s run" in done and "ETA" not in done


def _plan(name: str, n: int) -> tuple[SimpleNamespace, SimpleNamespace]:
    return SimpleNamespace(seed=1), SimpleNamespace(
        suspension=name, bag=Path("/b") / name, total_samples=n
    )


def test_a_campaign_says_run_k_of_n_with_its_eta_and_ends_with_a_table() -> None:
    plans = [_plan("air_spring", 10_000), _plan("hp_original", 10_000), _plan("hp_opt", 20_000)]
    assert campaign_line(0, plans, 0.0, 1) == "run 1/3: air_spring seed 1 -> /b/air_spring"
    # one 10 000-sample run took 5 s: 30 000 samples to go at that pace
    assert campaign_line(1, plans, 5.0, 1).endswith("(campaign ETA 15 s)")
    results = [
        {"outcome": "completed", "rms_accel_mps2": 0.7353, "rms_deflection_m": 0.02002}
        | {"rms_tire_load_n": 2968.5},
        {"outcome": "tripped"},
        {"outcome": "completed", "rms_accel_mps2": 0.7135, "rms_deflection_m": 0.005368}
        | {"rms_tire_load_n": 2075.2},
    ]
    table = campaign_table(plans, results).splitlines()
    head = "run suspension seed outcome accel m/s^2 defl mm tyre N"
    assert table[0].split() == head.split()
    row = "air_spring air_spring 1 completed 0.7353 20.020 2968.5"
    assert table[1].split() == row.split()
    assert table[2].split()[3:] == ["tripped", "-", "-", "-"]
    # a campaign ended by Ctrl-C after its first run: the others are listed as not run
    cut = campaign_table(plans, results[:1]).splitlines()
    assert [r.split()[3:5] for r in cut[2:]] == [["not", "run"], ["not", "run"]]


def test_remaining_time_is_the_work_left_at_the_pace_since_the_first_point() -> None:
    # 3 of 10 generations since t = 2 s took 6 s: 2 s each, 7 left -> 14 s
    assert remaining_s((2.0, 0), 3, 10, 8.0) == pytest.approx(14.0)
    # resumed at generation 40: the pace counts this session's 10 in 5 s; 50 left -> 25 s
    assert remaining_s((0.0, 40), 50, 100, 5.0) == pytest.approx(25.0)
    assert remaining_s((0.0, 40), 40, 100, 5.0) is None  # none done yet: no pace
    assert remaining_s(None, 5, 10, 1.0) is None


def test_optimise_prints_an_eta_on_every_generation_but_the_last(tmp_path: Path) -> None:
    r = vbench_inprocess(
        "optimise",
        "suspension",
        "--pop-size",
        "8",
        "--generations",
        "3",
        "--out",
        str(tmp_path / "o"),
    )
    assert r.returncode == 0, r.stderr
    gens = [line for line in r.stdout.splitlines() if line.startswith("gen ")]
    assert [g.split()[1] for g in gens] == ["1/3", "2/3", "3/3"]
    assert re.search(r"ETA \d+ s$", gens[1]), gens[1]  # a pace from generation 1 to 2
    assert "ETA" not in gens[0] and "ETA" not in gens[2]


def test_bench_zdt_says_run_k_of_n_with_an_eta(tmp_path: Path) -> None:
    r = vbench_inprocess(
        "optimise",
        "bench-zdt",
        "--seeds",
        "2",
        "--generations",
        "3",
        "--problems",
        "zdt1",
        "--algorithms",
        "ours-nsga2",
        "--results",
        str(tmp_path / "z.json"),
    )
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert re.fullmatch(r"run 1/2: zdt1 ours-nsga2 seed 0 \(\d+ s, ETA \d+ s\)", lines[0])
    assert re.fullmatch(r"run 2/2: zdt1 ours-nsga2 seed 1 \(\d+ s\)", lines[1])
    assert "ZDT benchmark" in r.stdout
    doc = json.loads((tmp_path / "z.json").read_text())
    assert [run["seed"] for run in doc["runs"]] == [0, 1]
    js = vbench_inprocess(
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
        "--json",
    )
    assert js.returncode == 0 and json.loads(js.stdout)["runs"][0]["problem"] == "zdt1"


def test_drive_iterate_says_iteration_k_of_n_with_an_eta_to_the_last_drive() -> None:
    from vbench_cli.drive import iteration_line

    # drives 0 and 1 in 10 s: 5 s each, 4 of --iterations 6 left -> at most 20 s more
    line = iteration_line(1, 0.0657, 6, 0.0, 10.0)
    assert line == "iteration 1/5: relative RMS error 0.0657 (10 s, ETA at most 20 s)"
    assert iteration_line(5, 0.031, 6, 0.0, 30.0) == (
        "iteration 5/5: relative RMS error 0.0310 (30 s)"
    )
