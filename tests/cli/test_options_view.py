"""The options of ``vbench view`` on a command line.

In process, no ROS; the shared checks and how each test works: tests/cli/option_checks.py.
"""

from __future__ import annotations

from pathlib import Path

from tests.cli.option_checks import (
    REFERENCE,
    ok,
    one_line_exit_2,
    run,
)

# --- view ---------------------------------------------------------------------------------


def test_view_name_by_names_the_entities_and_force_overwrites(tmp_path: Path) -> None:
    """Two reference runs, both seed 1: by suspension ``air_spring``, ``hp_original``; by seed
    ``1`` and ``1_2`` (a clash takes ``_2``). A second --rrd is refused unless --force."""
    from tests.analysis.test_rerun_view import read_rrd

    out = tmp_path / "v.rrd"
    bags = [str(p) for p in REFERENCE[:2]]
    ok(run("view", *bags, "--rrd", str(out), "--decimate", "50"))
    rows, _, _, _ = read_rrd(out)
    assert {p.split("/")[2] for p in rows if p.startswith("/runs/")} == {
        "air_spring",
        "hp_original",
    }
    before = out.read_bytes()
    r = run("view", *bags, "--rrd", str(out), "--decimate", "50", "--name-by", "seed")
    one_line_exit_2(r, "exists; refusing to overwrite it (use --force)")
    assert out.read_bytes() == before
    r = run("view", *bags, "--rrd", str(out), "--decimate", "50", "--name-by", "seed", "--force")
    ok(r)
    assert r.stdout.strip().endswith("2 run(s): 1, 1_2")
    rows, _, _, _ = read_rrd(out)
    assert {p.split("/")[2] for p in rows if p.startswith("/runs/")} == {"1", "1_2"}
    one_line_exit_2(
        run("view", *bags, "--rrd", str(tmp_path / "x.rrd"), "--name-by", "date"),
        "invalid choice: 'date'",
    )


def test_view_takes_a_campaign_folder_as_compare_does(tmp_path: Path) -> None:
    """The reference campaign's folder stands for its three bags, in its run order."""
    out = tmp_path / "c.rrd"
    r = run("view", str(REFERENCE[0].parent), "--rrd", str(out), "--decimate", "50")
    ok(r)
    assert r.stdout.strip().endswith("3 run(s): air_spring, hp_original, hp_optimised")
