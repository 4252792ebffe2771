"""The supervisor's hardware-path checks (pure): setpoint underrun, command authority, and
staleness measured on the setpoints' play time (stamp minus the lead)."""

from __future__ import annotations

from vbench_core.safety import UNDERRUN_GRACE_S, Supervisor, load_limits

MS = 1_000_000
LEAD = 500 * MS


def _sup() -> Supervisor:
    return Supervisor(load_limits(), paced=True, lead_ns=LEAD)


def test_underrun_trips_when_the_bench_passes_the_newest_setpoint() -> None:
    s = _sup()
    s.setpoint(0.01, 0.0, 1_000 * MS + LEAD, 0.0)  # played at 1000 ms on the bench's clock
    grace = int(UNDERRUN_GRACE_S * 1e9) + LEAD
    assert s.feedback(0.01, 0.0, 1_000 * MS + LEAD + grace, 0.0) == []  # within the grace
    ev = s.feedback(0.01, 0.0, 1_000 * MS + LEAD + grace + MS, 0.0)
    assert [e.check for e in ev] == ["setpoint_underrun"] and "underrun" in ev[0].cause


def test_a_road_that_ended_at_neutral_is_no_underrun() -> None:
    s = _sup()
    s.setpoint(0.0, 0.0, 1_000 * MS, 0.0)
    assert s.feedback(0.0, 0.0, 5_000 * MS, 0.0) == [] and s.tripped is None


def test_lockstep_is_never_an_underrun() -> None:
    s = Supervisor(load_limits(), paced=False)
    s.setpoint(0.01, 0.0, 1_000 * MS, 0.0)
    assert s.feedback(0.01, 0.0, 9_000 * MS, 0.0) == []


def test_only_the_road_node_may_command() -> None:
    s = _sup()
    assert s.authority(["/vbench_road"], "/vbench_road", 0) == []
    ev = s.authority(["/vbench_road", "/lab/rogue"], "/vbench_road", 7)
    assert ev[0].check == "rogue_publisher" and "/lab/rogue" in ev[0].cause
    assert s.tripped is not None and s.tripped.stamp_ns == 7


def test_staleness_is_measured_on_the_play_time() -> None:
    s = _sup()
    s.feedback(0.0, 0.0, 1_000 * MS, 0.0)
    # setpoints 0.5 s ahead (the lead) plus 0.4 s: feedback 0.4 s behind, silent 0.6 s: no trip
    assert s.setpoint(0.0, 0.0, 1_000 * MS + LEAD + 400 * MS, 0.6) == []
    ev = s.setpoint(0.0, 0.0, 1_000 * MS + LEAD + 600 * MS, 0.7)  # 0.6 s behind: trips
    assert ev and ev[0].check == "feedback_stale" and "0.600 s" in ev[0].cause
