"""The options of ``vbench compare --baseline`` on a command line.

In process, no ROS; the shared checks and how each test works: tests/cli/option_checks.py.
"""

from __future__ import annotations

import json
import math

import pytest

from tests.cli.option_checks import (
    REFERENCE,
    ok,
    one_line_exit_2,
    run,
)

# --- compare --baseline -------------------------------------------------------------------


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
