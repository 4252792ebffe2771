"""The console's pure parts: the state it shows, the live traces, the limit meters, and the
validation of what a page sends (no ROS, no browser)."""

from __future__ import annotations

import re
import socket
from pathlib import Path

import pytest

from tests.conftest import vbench_inprocess
from vbench_cli.console_request import InputError, RunRequest, request_from
from vbench_core.safety import load_limits
from vbench_core.station import STATES, Trace, meters, page_state, present_values

LIMITS = load_limits()


@pytest.mark.parametrize(
    ("kw", "state"),
    [
        ({"active": False, "road_state": None}, "idle"),
        ({"active": True, "road_state": None}, "pre-flight"),
        ({"active": True, "road_state": "idle"}, "pre-flight"),
        ({"active": True, "road_state": "ramp_in"}, "ramp-in"),
        ({"active": True, "road_state": "run"}, "running"),
        ({"active": True, "road_state": "ramp_out"}, "ramp-out"),
        ({"active": True, "road_state": "stopping"}, "ramp-out"),  # a stop tapers
        ({"active": True, "road_state": "done"}, "stopped"),
        ({"active": False, "road_state": "done"}, "stopped"),
        (
            {
                "active": True,
                "road_state": "run",
                "trip": "stroke",
                "trip_check": "actuator_stroke",
            },
            "tripped",
        ),
        (
            {
                "active": True,
                "road_state": "stopping",
                "trip": "e-stop pressed",
                "trip_check": "estop",
            },
            "e-stopped",
        ),
        ({"active": False, "road_state": "done", "latched": "estop"}, "e-stopped"),  # until reset
        ({"active": False, "road_state": "done", "latched": "sprung_accel"}, "tripped"),
    ],
)
def test_the_page_state_follows_the_nodes_status(kw: dict, state: str) -> None:
    args = {"trip": "", "trip_check": "", "latched": "", **kw}
    assert page_state(**args) == state
    assert state in STATES


def test_a_trace_keeps_one_sample_in_n_over_the_last_window() -> None:
    tr = Trace(every=20, window_s=10.0)
    kept = 0
    for k in range(30_000):  # 30 s at 1 kHz
        if tr.offer():
            tr.add(k * 1_000_000, float(k))
            kept += 1
    assert kept == 1500  # 30 000 / 20
    t, v = tr.as_lists(0)
    assert len(t) == 501 and t[0] == pytest.approx(19.98) and t[-1] == pytest.approx(29.98)
    assert v[-1] == 29_980.0 and tr.latest() == 29_980.0


def test_meters_grade_against_the_safety_yaml_and_give_the_margin_in_percent() -> None:
    # the shipped limits: stroke warn 0.090 / trip 0.098 m; accel 29.4 / 44.1 m/s^2
    vals = present_values((0.049, -0.68), 33.075, (0.125 + 0.023, 0.050 - 0.004), LIMITS)
    rows = {m["check"]: m for m in meters(vals, LIMITS, {"sprung_accel": 0.2})}
    assert rows["actuator_stroke"]["margin_pct"] == pytest.approx(50.0)  # 1 - 0.049 / 0.098
    assert rows["actuator_stroke"]["grade"] == "ok"
    assert rows["actuator_velocity"]["margin_pct"] == pytest.approx(50.0)  # 1 - 0.68 / 1.36
    assert rows["sprung_accel"]["margin_pct"] == pytest.approx(25.0)  # 1 - 33.075 / 44.1
    assert rows["sprung_accel"]["grade"] == "warn"  # beyond 29.4
    assert rows["sprung_accel"]["least_margin_pct"] == pytest.approx(20.0)
    assert rows["suspension_travel"]["value"] == pytest.approx(0.023)
    assert rows["tyre_unloading"]["value"] == 0.0  # compressed: no unloading
    over = meters(present_values((0.1, 0.0), None, None, LIMITS), LIMITS, {})
    assert over[0]["grade"] == "trip" and over[0]["margin_pct"] < 0
    assert over[2]["value"] is None and over[2]["margin_pct"] is None


def test_what_a_page_sends_is_checked_field_by_field() -> None:
    req = request_from(
        {"kind": "run", "speed_kmh": "26", "duration_s": 20, "seed": "3", "highpass_hz": ""}
    )
    assert (req.speed_kmh, req.seed, req.highpass_hz) == (26.0, 3, None)
    assert req.argv()[:4] == ["--suspension", "hp_original", "--class", "D"]
    for body, why in (
        ({"kind": "fly"}, "kind must be 'run' or 'campaign'"),
        ({"kind": "run", "speed_kmh": "fast"}, "speed kmh: not a number: 'fast'"),
        ({"kind": "run", "rm": "-rf"}, "unknown field(s): rm"),
        ({"kind": "run", "suspension": ["x"]}, "suspension: not a string"),
        ([1, 2], "the request is not a JSON object"),
        ({"kind": "run", "speed_kmh": True}, "speed kmh: not a number: True"),
        ({"kind": "run", "seed": 1.7}, "seed: not a whole number: 1.7"),
        ({"kind": "run", "suspension": "/etc/passwd"}, "suspension: '/etc/passwd' is not one of"),
        ({"kind": "run", "duration_s": 1e6}, "duration: at most 14400 s from the console"),
    ):
        with pytest.raises(InputError, match=re.escape(why)):
            request_from(body)  # type: ignore[arg-type]
    assert RunRequest("campaign", campaign="x.yaml").kind == "campaign"
    live = request_from({"kind": "run", "foxglove": True, "realtime": False})
    assert live.argv()[-1] == "--foxglove" and live.realtime is False  # vbench run --foxglove
    with pytest.raises(InputError, match="foxglove: not true or false"):
        request_from({"kind": "run", "foxglove": "yes"})


def test_console_bad_options_are_one_line_exit_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    r = vbench_inprocess("console", "--port", "0")
    assert (
        r.returncode == 2 and r.stderr.strip() == "vbench: error: --port must be in 1..65535, got 0"
    )
    r = vbench_inprocess("console", "--campaigns", str(tmp_path / "none"))
    assert r.returncode == 2 and "is not a folder" in r.stderr
    with socket.socket() as taken:  # a port in use: refused before any node starts
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = str(taken.getsockname()[1])
        r = vbench_inprocess("console", "--port", port, "--campaigns", str(tmp_path))
    assert r.returncode == 2 and f"--listen: cannot listen on 127.0.0.1:{port}" in r.stderr
    r = vbench_inprocess("console", "--hardware")
    assert r.returncode == 2 and "--hardware needs an explicit ROS domain" in r.stderr
