"""The options of ``vbench bench check`` on a command line.

In process, no ROS; the shared checks and how each test works: tests/cli/option_checks.py.
"""

from __future__ import annotations

import pytest

from tests.cli.option_checks import (
    one_line_exit_2,
    run,
)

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
