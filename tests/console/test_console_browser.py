"""`vbench console` in a real browser (issue 25 §4): headless Chromium (Debian's package) driven
by Playwright, against a console process on the simulated bench (real ROS processes, DDS,
MCAP). Skipped, saying so, only when no Chromium is on the machine.

Scenarios: a 20 s run through its states to a complete bag; an E-STOP mid-run, its taper in
the bag, the reset that needs its acknowledgement, and a new run; a second browser that is
view-only; a 2-run campaign to its report; a bad run spec refused in one line.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.conftest import Processes, next_domain, vbench_exe
from vbench_core import contract

CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None
)
pytestmark = [
    pytest.mark.ros,
    pytest.mark.slow,
    pytest.mark.skipif(
        CHROMIUM is None, reason="no Chromium on this machine (apt-get install chromium)"
    ),
]
BROWSER_ARGS = [
    "--no-sandbox",  # root in CI
    "--disable-gpu",
    "--disable-background-networking",  # a closed network: no calls home
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
CAMPAIGN = """\
name: two_runs
suspensions: [hp_original, hp_optimised]
road_class: D
speed_kmh: 15
duration_s: 10
highpass_hz: 0.1
method: spectral
seed: 3
repeats: 1
pause_s: 0
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Console:
    """A ``vbench console`` process and its URL."""

    def __init__(self, procs: Processes, root: Path) -> None:
        self.out = root / "bags"
        camps = root / "campaigns"
        camps.mkdir()
        (camps / "two_runs.yaml").write_text(CAMPAIGN)
        self.port = _free_port()
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        env.pop("ROS_DOMAIN_ID", None)
        self.proc = procs.start(
            [
                vbench_exe(),
                "console",
                "--port",
                str(self.port),
                "--out",
                str(self.out),
                "--campaigns",
                str(camps),
                "--domain-id",
                str(next_domain()),
            ],
            env,
        )
        assert self.proc.stdout is not None
        deadline = time.monotonic() + 60
        self.url = ""
        while time.monotonic() < deadline and not self.url:
            line = self.proc.stdout.readline()
            if not line:
                raise AssertionError(
                    f"console ended: {self.proc.stderr.read() if self.proc.stderr else ''}"
                )
            if "http://" in line:
                self.url = line.split()[-1]
        assert self.url, "the console printed no URL"


@pytest.fixture
def console(procs: Processes, tmp_path: Path) -> Console:
    return Console(procs, tmp_path)


@pytest.fixture
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS)
        try:
            yield b
        finally:
            b.close()


def _open(browser: Any, url: str) -> Any:
    page = browser.new_context(viewport={"width": 1500, "height": 1000}).new_page()
    page.goto(url)
    page.wait_for_selector("#state[data-state]")
    return page


def _state(page: Any) -> str:
    return str(page.get_attribute("#state", "data-state"))


def _wait(page: Any, cond: Any, timeout: float = 120.0, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return
        time.sleep(0.1)
    raise AssertionError(
        f"timed out waiting for {what}; state {_state(page)}, error {page.text_content('#error')!r}"
    )


def _choose_run(page: Any, duration: str = "20", speed: str = "15", pace: str = "0") -> None:
    page.select_option("#kind", "run")
    page.select_option("#suspension", "hp_original")
    page.fill("#speed_kmh", speed)
    page.fill("#duration_s", duration)
    page.fill("#seed", "1")
    page.select_option("#realtime", pace)  # "0": accelerated rehearsal, the test's time
    page.click("#check")
    page.wait_for_selector("#verdict-text, #error:not(:empty)")


def _bag_of(console: Console) -> Path:
    bags = [p.parent for p in console.out.glob("run-*/*/metadata.yaml")]
    assert len(bags) >= 1, list(console.out.rglob("*"))
    return sorted(bags, key=lambda p: p.stat().st_mtime)[-1]


def _read(bag: Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message of the bag by topic, (log time, message), read with rosbags (an
    independent reader)."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([bag]) as rd:
        for c, t, raw in rd.messages():
            out.setdefault(c.topic, []).append((t, rd.deserialize(raw, c.msgtype)))
    return out


def test_a_20_s_run_goes_through_its_states_to_a_complete_bag(
    console: Console, browser: Any
) -> None:
    page = _open(browser, console.url)
    assert page.text_content("#mode") == "SIMULATED"
    _choose_run(page, pace="1")  # real time: every state lasts long enough to be seen
    assert "PASS" in page.text_content("#verdict-text")
    page.click("#start")
    _wait(page, lambda: _state(page) == "running", 90, "running")
    first = page.text_content("#charts .value")
    _wait(page, lambda: page.text_content("#charts .value") != first, 30, "a live value to change")
    samples = [int(page.text_content("#samples") or 0)]
    _wait(
        page, lambda: int(page.text_content("#samples") or 0) > samples[0], 30, "the sample count"
    )
    if os.environ.get("VBENCH_DOCS_SCREENSHOT"):  # the README's picture, taken here
        _wait(page, lambda: int(page.text_content("#samples") or 0) > 12_000, 120, "12 s")
        page.screenshot(path=os.environ["VBENCH_DOCS_SCREENSHOT"])
    _wait(page, lambda: page.query_selector("#rrd-link") is not None, 180, "the run's end")
    history = page.text_content("#history") or ""
    assert "ramp-in → running → ramp-out → stopped" in history, history
    assert page.text_content("#outcome") == "completed"
    bag = _bag_of(console)
    msgs = _read(bag)
    for t in contract.STREAMS:  # every sample of the 24 s (20 s and two 2 s ramps)
        assert len(msgs[t.name]) == 24_000, (t.name, len(msgs[t.name]))
    texts = [m.msg for _, m in msgs[contract.EVENTS.name]]
    assert any(x.startswith("start run: --suspension hp_original") for x in texts), texts
    assert "state running" in texts and "state ramp-out" in texts
    # the events' stamps are on the sample clock: a state change lies among the samples
    fb = msgs[contract.ACTUATOR_FEEDBACK.name]
    sp = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in fb]
    for _, m in msgs[contract.EVENTS.name]:
        if m.msg in ("state running", "state ramp-out"):
            stamp = m.stamp.sec * 10**9 + m.stamp.nanosec
            assert min(sp) <= stamp <= max(sp), (m.msg, stamp, min(sp), max(sp))
    report = page.get_attribute("#report-link", "href")
    r = page.request.get(console.url.rstrip("/") + "/" + report)
    assert r.status == 200 and "RMS sprung acceleration" in r.text()


def test_estop_trips_tapers_needs_its_acknowledgement_and_a_new_run_starts(
    console: Console, browser: Any
) -> None:
    page = _open(browser, console.url)
    _choose_run(page, duration="30")
    page.click("#start")
    _wait(
        page,
        lambda: _state(page) == "running" and int(page.text_content("#samples") or 0) > 6000,
        120,
        "mid-run",
    )
    page.keyboard.press("Escape")  # the E-STOP's shortcut
    _wait(page, lambda: _state(page) == "e-stopped", 30, "E-STOPPED")
    _wait(page, lambda: page.query_selector("#outcome") is not None, 120, "the run's end")
    assert page.text_content("#outcome") == "tripped"
    reason = page.text_content("#reason") or ""
    assert reason.startswith("e-stop pressed by console/"), reason
    assert page.is_disabled("#reset")  # not before the acknowledgement
    assert page.is_disabled("#start")
    # the server refuses a reset whose acknowledgement is not the reason
    sid = page.evaluate("session")
    r = page.request.post(
        console.url + "api/reset", data={"acknowledged": "ok"}, headers={"X-Session": sid}
    )
    assert r.status == 400 and "acknowledge the reason first" in r.json()["error"]
    page.check("#ack")
    page.click("#reset")
    _wait(page, lambda: _state(page) in ("idle", "stopped"), 10, "the reset")
    events = page.text_content("#events") or ""
    assert "E-STOP pressed" in events and f"reset, acknowledged: {reason}" in events
    # the bag: the trip and the taper, no step
    bag = _bag_of(console)
    msgs = _read(bag)
    w = np.array([m.position[0] for _, m in msgs[contract.ACTUATOR_SETPOINT.name]])
    assert len(w) < 34_000 and w[-1] == 0.0  # cut short, ended at neutral
    steps = np.abs(np.diff(w))
    assert steps.max() < 2e-3, steps.max()  # 1 kHz: no step anywhere, the taper included
    texts = [(m.level, m.msg) for _, m in msgs[contract.EVENTS.name]]
    assert (50, "E-STOP pressed") in texts, texts
    assert any(lv == 50 and x.startswith("trip (estop") for lv, x in texts), texts
    # and a new run starts, and is stopped by Stop (a taper through the road's service)
    _choose_run(page, duration="30")
    page.click("#start")
    _wait(page, lambda: _state(page) == "running", 120, "the new run")
    page.click("#stop")
    _wait(page, lambda: page.query_selector("#outcome") is not None, 120, "the stop")
    assert page.text_content("#outcome") == "stopped"
    new = _read(_bag_of(console))[contract.EVENTS.name]
    assert any(m.msg == f"reset, acknowledged: {reason}" for _, m in new)  # carried over


def test_a_second_browser_is_view_only(console: Console, browser: Any) -> None:
    first = _open(browser, console.url)
    assert "in control" in first.text_content("#role")
    second = _open(browser, console.url)
    _wait(second, lambda: "view-only" in (second.text_content("#role") or ""), 10, "view-only")
    _choose_run(second, duration="5")  # a viewer may pre-flight
    second.click("#start")
    _wait(second, lambda: (second.text_content("#error") or "") != "", 10, "the refusal")
    assert second.text_content("#error").startswith("view-only: console/")
    assert second.text_content("#progress") == "no run" and not list(console.out.glob("run-*"))
    first.click("#handover")
    _wait(second, lambda: second.is_visible("#take"), 10, "control to be free")
    second.click("#take")
    _wait(second, lambda: "in control" in (second.text_content("#role") or ""), 10, "control")
    assert "view-only" in first.text_content("#role")


def test_a_two_run_campaign_runs_to_its_report(console: Console, browser: Any) -> None:
    page = _open(browser, console.url)
    page.select_option("#kind", "campaign")
    page.select_option("#campaign", "two_runs.yaml")
    page.select_option("#campaign_realtime", "0")
    page.click("#check")
    page.wait_for_selector("#verdict-text")
    assert "2 run(s): hp_original s3, hp_optimised s3" in page.text_content("#verdict-text")
    page.click("#start")
    _wait(page, lambda: page.query_selector("#report-link") is not None, 240, "the report")
    outcomes = [el.text_content() for el in page.query_selector_all("#queue .outcome")]
    assert outcomes == ["completed", "completed"], outcomes
    r = page.request.get(console.url + page.get_attribute("#report-link", "href"))
    assert r.status == 200 and "hp_optimised" in r.text()
    runs = json.loads(next(console.out.glob("campaign-*/two_runs/campaign.json")).read_text())[
        "runs"
    ]
    assert [x["outcome"] for x in runs] == ["completed", "completed"]


def test_a_bad_run_spec_is_one_line_and_nothing_starts(console: Console, browser: Any) -> None:
    page = _open(browser, console.url)
    _choose_run(page, speed="-5")
    err = page.text_content("#error")
    assert err == "speed must be a finite number > 0, got -5.0", err
    assert page.is_disabled("#start")
    assert page.text_content("#progress") == "no run"
    assert not [p for p in console.out.iterdir() if p.name != "events.jsonl"]
