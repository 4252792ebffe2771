"""Benchmark: the hardware path, `vbench run --hardware --realtime` against the free-running
stand-in, on this machine. Wall-clock figures, printed, never asserted.

- ``lead``: one run of ``--duration-s`` (optionally with a Python busy loop on one core):
  how far ahead of its play time each setpoint reached the recorder (stamp minus log time; the
  stand-in's clock is this host's), as p1 / min and as a fraction of the lead; the setpoint
  arrival gaps (p99, max: the stalls the lead absorbs); both include the recorder's own lag.
  Then the driver's own view: setpoints played, late, dropped, and underruns.
- ``latency``: ``--repeat`` runs each of a travel-limit trip, an operator's e-stop and a rogue
  setpoint publisher: offending sample (limit: the displacement stamp; e-stop and rogue: the
  actor's wall clock when it acted) to the stand-in's first taper sample (its clock), and, for the
  rogue, to the supervisor's trip status (the recorder's log time). For the e-stop and the rogue
  the stand-in's figure is when the e-stop reached it (wall clock): its sample clock falls
  behind the wall when the loaded host stalls it, so its taper stamp is not comparable.

Usage: python tests/bench/bench_hardware.py lead|latency [--repeat N] [--duration-s S] [--busy]
Domain: ROS_DOMAIN_ID, else 1 + a random pick from VBENCH_TEST_DOMAINS (lo-hi).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from vbench_bag.reader import load

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from tests.conftest import Processes  # noqa: E402
from tests.nodes.test_hardware_ros import actor, finish, hw_run, stand_in, statuses  # noqa: E402
from vbench_core import contract  # noqa: E402


def bench_env() -> dict[str, str]:
    lo, _, hi = os.environ.get("VBENCH_TEST_DOMAINS", "1-100").partition("-")
    dom = os.environ.get("ROS_DOMAIN_ID") or str(random.randint(int(lo), int(hi)))
    return dict(
        os.environ,
        ROS_DOMAIN_ID=dom,
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )


def lead(duration_s: float, busy: bool) -> None:
    from mcap.reader import make_reader

    env, procs = bench_env(), Processes()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            stand_in(procs, env)
            if busy:
                procs.start([sys.executable, "-c", "while True: pass"], env)
            rc, s = finish(hw_run(procs, env, Path(tmp), "lead", duration_s))
            mc = next((Path(tmp) / "lead").glob("*.mcap"))
            margin, arrival = [], []
            with open(mc, "rb") as fh:
                for _, _ch, m in make_reader(fh).iter_messages(
                    topics=[contract.ACTUATOR_SETPOINT.name]
                ):
                    margin.append(m.publish_time - m.log_time)  # play stamp minus arrival
                    arrival.append(m.log_time)
            mg = np.array(margin) * 1e-6
            gaps = np.diff(np.array(arrival)) * 1e-6
            lead_ms = contract.SETPOINT_LEAD_S * 1e3
            print(
                f"outcome {s['outcome']} (exit {rc}), {mg.size} setpoints, busy core: {busy}, "
                f"load average {os.getloadavg()[0]:.1f}"
            )
            print(
                f"setpoint margin before its play time: p50 {np.percentile(mg, 50):.1f} ms, "
                f"p1 {np.percentile(mg, 1):.1f} ms, min {mg.min():.1f} ms "
                f"= {mg.min() / lead_ms:.2f} of the {lead_ms:g} ms lead"
            )
            print(
                f"setpoint arrival gaps: p99 {np.percentile(gaps, 99):.2f} ms, "
                f"max {gaps.max():.1f} ms (= {gaps.max() / lead_ms:.2f} of the lead)"
            )
            print("  (both at the recorder: its own lag adds in; the driver's view follows)")
            last = statuses(Path(tmp) / "lead", "vbench_sim_bench")[-1][1]
            print(
                "stand-in: "
                + ", ".join(
                    f"{k} {last.get(k)}"
                    for k in (
                        "setpoints_played",
                        "setpoints_late",
                        "setpoints_dropped",
                        "underruns",
                    )
                )
            )
    finally:
        procs.end_all()


def _action_ns(how: str, t: Path) -> int:
    """When the scenario acted (ns): a limit run's first sample past its tight trip (the
    bench's clock), else the actor's record (this host's wall clock)."""
    if how != "limit":
        return int(json.loads((t / "a.json").read_text())["action_ns"])
    bag = load(t / how)
    d_t = bag.stamps[contract.DISPLACEMENT.name]
    d = bag.fields[contract.DISPLACEMENT.name]["position"][:, 0]
    return int(d_t[np.nonzero(np.abs(d - 0.125) > 0.006)[0][0]])


def _tripped_on_its_scenario(how: str, reason: str) -> bool:
    """Whether a run tripped on what its scenario did (a limit run trips on anything)."""
    if how == "limit" or how in reason:
        return True
    return (how == "estop" and "e-stop" in reason) or (how == "rogue" and "rogue" in reason)


def latency(repeat: int) -> None:
    env = bench_env()
    rows: dict[str, list[float]] = {"limit": [], "estop": [], "rogue_taper": [], "rogue_trip": []}
    for _ in range(repeat):
        for how in ("limit", "estop", "rogue"):
            procs = Processes()
            try:
                with tempfile.TemporaryDirectory() as tmp:
                    t = Path(tmp)
                    stand_in(procs, env)
                    extra: list[str] = []
                    if how == "limit":
                        lim = yaml.safe_load(
                            (REPO / "bench_nodes/vbench_core/config/safety.yaml").read_text()
                        )
                        lim.update(travel_warn_m=0.004, travel_trip_m=0.006)
                        (t / "tight.yaml").write_text(yaml.safe_dump(lim))
                        extra = ["--safety", str(t / "tight.yaml")]
                    run = hw_run(procs, env, t, how, 20, *extra)
                    act = None
                    if how != "limit":
                        action = ("estop",) if how == "estop" else ("rogue", "3")
                        act = actor(procs, env, t / "a.json", 8000, *action)
                    try:
                        _, s = finish(run, act)
                    except AssertionError as exc:  # the run ended before the actor acted
                        print(f"{how}: no figure: {str(exc)[:160]}", flush=True)
                        continue
                    if not _tripped_on_its_scenario(how, s["outcome_reason"]):
                        print(f"{how}: no figure: tripped first on {s['outcome_reason']}")
                        continue
                    bench = [kv for _, kv in statuses(t / how, "vbench_sim_bench")]
                    taper = next(
                        (int(kv["taper_start_ns"]) for kv in bench if kv.get("taper_start_ns")),
                        None,
                    )
                    t_off = _action_ns(how, t)
                    if how == "limit" and taper is not None:
                        rows["limit"].append((taper - t_off) * 1e-6)  # both the bench's clock
                    got = next(
                        (int(kv["estop_wall_ns"]) for kv in bench if kv.get("estop_wall_ns")), None
                    )
                    if how != "limit" and got is not None:  # both this host's wall clock
                        rows["estop" if how == "estop" else "rogue_taper"].append(
                            (got - t_off) * 1e-6
                        )
                    if how == "rogue":
                        trip = next(
                            tt
                            for tt, kv in statuses(t / how, "vbench_supervisor")
                            if kv.get("tripped")
                        )
                        rows["rogue_trip"].append((trip - t_off) * 1e-6)
                    print(f"{how}: {s['outcome']} ({s['outcome_reason']})", flush=True)
            finally:
                procs.end_all()
    period_ms = 1e3 / contract.SAMPLE_RATE_HZ
    for k, v in rows.items():
        if v:
            a = np.array(v)
            print(
                f"{k:<12} n={a.size}: min {a.min():.1f} ms, median {np.median(a):.1f} ms, "
                f"max {a.max():.1f} ms (= {a.max() / period_ms:.0f} sample periods)"
            )
    print(f"load average {os.getloadavg()[0]:.1f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["lead", "latency"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration-s", type=float, default=60.0)
    ap.add_argument("--busy", action="store_true")
    a = ap.parse_args()
    if a.what == "lead":
        lead(a.duration_s, a.busy)
    else:
        latency(a.repeat)


if __name__ == "__main__":
    main()
