"""The test suite's own rules: no test reruns itself (issue 22)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.conftest import REPO


@pytest.mark.parametrize("option", [["--reruns", "1"], ["--count", "2"]])
def test_the_rerun_and_repeat_plugins_are_blocked(option: list[str]) -> None:
    """colcon-core installs pytest-rerunfailures and pytest-repeat; pyproject's addopts block
    both, so their options are refused, as an unknown mark (``flaky``) is."""
    r = subprocess.run(
        [sys.executable, "-m", "pytest", *option, "--co", "-q", "tests/core/test_contract.py"],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert r.returncode != 0 and f"unrecognized arguments: {option[0]}" in r.stderr, r.stderr
