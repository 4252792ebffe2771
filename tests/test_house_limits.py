"""The limits that keep the house readable (docs/architecture.md), checked on every module the
repository tracks: at most 500 code lines (lines that are neither blank nor only a comment)."""

from __future__ import annotations

import subprocess

from tests.conftest import REPO

MAX_CODE_LINES = 500


def code_lines(text: str) -> int:
    """Lines that are neither blank nor only a comment."""
    return sum(1 for line in text.splitlines() if line.strip() and not line.strip().startswith("#"))


def test_code_lines_count_what_is_neither_blank_nor_a_comment() -> None:
    assert code_lines("a = 1\n\n# note\n  # indented note\nb = 2  # trailing\n") == 2


def test_no_module_has_more_than_500_code_lines() -> None:
    files = subprocess.run(
        ["git", "ls-files", "*.py"], cwd=REPO, capture_output=True, text=True, check=True
    ).stdout.split()
    assert len(files) > 100
    over = {f: n for f in files if (n := code_lines((REPO / f).read_text())) > MAX_CODE_LINES}
    assert over == {}, over
