"""The docs test (issue 24 §7): ``tools/docs_check.py`` re-runs every transcript quoted in
README.md and docs/, parses every quoted ``vbench`` command, and fails on any difference. Run as
the user runs it (a real process); its own rules checked on pages made to fail."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import REPO

CHECK = REPO / "tools" / "docs_check.py"


def _check(*files: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(CHECK), *map(str, files)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.slow  # some 40 s: it re-runs every transcript
def test_every_quoted_output_and_command_matches_the_program() -> None:
    r = _check()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "match the program" in r.stdout, r.stdout
    n_transcripts = int(r.stdout.split("docs: ")[1].split()[0])
    assert n_transcripts >= 10, r.stdout  # README, road, analysis, physics, running


def test_a_wrong_output_an_unknown_option_or_command_each_fail(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text(
        "Prose: `vbench view --save x.rrd`, `vbench nosuch`, `vbench drive` (a group).\n\n"
        "```sh\n"
        "vbench road check --class D --speed-kmh 40 \\\n"
        "    --duration-s 200 --bogus 1   # a comment --not-an-option\n"
        "vbench optimise bench-zdt --seeds 2 --results r.json\n"
        "```\n\n"
        "```console\n"
        "$ printf 'one\\ntwo\\nthree\\n'\n"
        "one\n"
        "...\n"
        "three\n"
        "$ echo four\n"
        "five\n"
        "```\n"
    )
    r = _check(page)
    assert r.returncode == 1, r.stdout
    lines = r.stdout.splitlines()
    assert (
        f"{page}:4: 'vbench road check --class D --speed-kmh 40 --duration-s 200 --bogus 1'"
        ": vbench road check has no option --bogus" in lines
    )
    assert f"{page}:1: 'vbench view --save x.rrd': vbench view has no option --save" in lines
    assert f"{page}:1: 'vbench nosuch': no such vbench command" in lines
    assert f"{page}:14: 'echo four' prints otherwise:" in lines
    assert "    -five" in lines and "    +four" in lines
    assert lines[-1] == "docs: 4 difference(s)"  # the elided excerpt and bench-zdt's pass


def test_an_excerpt_matches_only_in_order(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text("```console\n$ printf 'a\\nb\\nc\\n'\n...\nc\n...\na\n```\n")
    r = _check(page)
    assert r.returncode == 1 and "prints otherwise" in r.stdout, r.stdout
    page.write_text("```console\n$ printf 'a\\nb\\nc\\n'\n...\nb\n...\n```\n")
    assert _check(page).returncode == 0
