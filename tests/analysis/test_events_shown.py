"""The event log shown: ``vbench compare`` (text, ``--json``, ``--report``) and ``vbench view``
(the .rrd read back) on synthetic bags whose events are built here, with stamps off the whole
millisecond and one before the run's first sample; a bag without events shows nothing new."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from analysis import rerun_view
from tests.analysis.test_foreign_stamps import T0, write_bag
from tests.conftest import vbench_inprocess
from vbench_core.events import ERROR, FATAL, INFO, WARN, Event

MS = 1_000_000
# (ms from the run's first sample, level, who, what); T0 is not on a whole millisecond
LOG = (
    (-250, INFO, "console/a1b2", "start: hp_original on D at 15 km/h"),
    (6_500, WARN, "vbench_supervisor", "margin: sprung accel at 80 %"),
    (7_000, ERROR, "vbench_supervisor", "trip: sprung accel 52.1 m/s² > 49"),
    (7_001, FATAL, "console/a1b2", "e-stop"),
    (9_000, INFO, "console/a1b2", "reset | acknowledged: 'rig checked'"),
)
EVENTS = tuple(Event(T0 + ms * MS, lvl, who, what) for ms, lvl, who, what in LOG)
NAMES = {INFO: "info", WARN: "warn", ERROR: "error", FATAL: "fatal"}


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One run with the event log (published out of order: the reader sorts by stamp), one
    without it (a bag recorded before the log existed)."""
    root = tmp_path_factory.mktemp("log")
    shuffled = (EVENTS[2], EVENTS[0], EVENTS[4], EVENTS[1], EVENTS[3])
    return {
        "events": write_bag(root / "with_events", events=shuffled),
        "none": write_bag(root / "without"),
    }


def test_compare_json_lists_each_runs_events(bags: dict[str, Path]) -> None:
    r = vbench_inprocess("compare", str(bags["events"]), str(bags["none"]), "--json")
    assert r.returncode == 0, r.stderr
    runs = {Path(x["bag"]).parent.name: x for x in json.loads(r.stdout)["runs"]}
    got = runs["with_events"]["events"]
    assert [(e["level"], e["who"], e["text"]) for e in got] == [
        (NAMES[lvl], who, what) for _, lvl, who, what in LOG
    ]
    for e, (ms, *_) in zip(got, LOG, strict=True):
        assert e["stamp_s"] == pytest.approx(ms / 1e3, abs=1e-9)  # from the first sample
    assert runs["without"]["events"] == []


def test_compare_text_adds_one_line_per_run_with_events(bags: dict[str, Path]) -> None:
    both = vbench_inprocess("compare", str(bags["events"]), str(bags["none"]))
    alone = vbench_inprocess("compare", str(bags["none"]))
    assert both.returncode == alone.returncode == 0, both.stderr + alone.stderr
    lines = [ln for ln in both.stdout.splitlines() if ln.startswith("events:")]
    mcap = bags["events"] / "with_events_0.mcap"  # the bag's file, as the warnings name it
    assert lines == [f"events: 5 (1 errors, 1 e-stops) in '{mcap}'"]
    assert "events:" not in alone.stdout + alone.stderr
    # after the table: nothing for a run without events, the one line for the other
    assert alone.stdout.splitlines()[-1].startswith("Runs (seeds)")
    assert both.stdout.splitlines()[-2].startswith("Runs (seeds)")


def test_report_has_an_event_log_section_per_run_with_events(
    bags: dict[str, Path], tmp_path: Path
) -> None:
    for name in ("with", "without"):
        argv = [str(bags["events"])] if name == "with" else []
        r = vbench_inprocess("compare", *argv, str(bags["none"]), "--report", str(tmp_path / name))
        assert r.returncode == 0, r.stderr
    md = (tmp_path / "with" / "report.md").read_text()
    assert md.count("## Event log") == 1
    section = md.split("## Event log", 1)[1]
    rows = re.findall(r"^\| (-?[\d.]+) \| (\w+) \| (.*?) \| (.*) \|$", section, re.M)
    assert [(float(t), lvl, who, what.replace("\\|", "|")) for t, lvl, who, what in rows] == [
        (ms / 1e3, NAMES[lvl], who, what) for ms, lvl, who, what in LOG
    ]
    assert "events: 5 (1 errors, 1 e-stops)" in section
    assert "Event log" not in (tmp_path / "without" / "report.md").read_text()


def test_view_logs_each_event_as_a_text_log_at_its_stamp(
    bags: dict[str, Path], tmp_path: Path
) -> None:
    from rerun.chunk import RrdReader

    out = tmp_path / "v.rrd"
    r = vbench_inprocess(
        "view", str(bags["events"]), str(bags["none"]), "--rrd", str(out), "--name-by", "bag"
    )
    assert r.returncode == 0, r.stderr
    rows: dict[str, list[tuple[int, str, str]]] = {}
    for chunk in RrdReader(out).stream():
        if chunk.entity_path.endswith("/events"):
            batch = chunk.to_record_batch()
            d = batch.to_pydict()
            t_ns = batch.column(rerun_view.TIMELINE).cast("int64").to_pylist()
            text = [x[0] for x in d["TextLog:text"]]
            level = [x[0] for x in d["TextLog:level"]]
            rows.setdefault(chunk.entity_path, []).extend(zip(t_ns, text, level, strict=True))
    assert list(rows) == ["/runs/with_events/events"]  # none for the run without
    rerun_levels = {INFO: "INFO", WARN: "WARN", ERROR: "ERROR", FATAL: "CRITICAL"}
    assert sorted(rows["/runs/with_events/events"]) == [
        (ms * MS, f"{who}: {what}", rerun_levels[lvl]) for ms, lvl, who, what in LOG
    ]


def test_rerun_levels_between_the_logs_take_the_lower() -> None:
    levels = (5, 10, 20, 25, 30, 40, 49, 50, 60)
    want = ("TRACE", "DEBUG", "INFO", "INFO", "WARN", "ERROR", "ERROR", "CRITICAL", "CRITICAL")
    assert tuple(rerun_view.rerun_level(n) for n in levels) == want
