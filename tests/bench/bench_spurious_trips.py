"""Benchmark: spurious trips on the hardware path. ``--runs`` runs of ``vbench run --hardware
--realtime`` (``--duration-s`` of road, class D, 10 km/h) against the free-running stand-in,
with a Python busy loop holding one core (``--busy N`` loops), and no scenario: any run that
does not complete cleanly is a trip the bench did not cause. Prints the count, and for each
run the most its supervisor's view of the bench lagged (``sensor_late_max_s``; the trip limit
is ``stale_trip_s``, 0.5 s) and how far the stand-in's clock fell behind this host's.

Usage: python tests/bench/bench_spurious_trips.py [--runs 20] [--duration-s 30] [--busy 1]
Domain: ROS_DOMAIN_ID, else a random pick from VBENCH_TEST_DOMAINS (lo-hi).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from tests.bench.bench_hardware import bench_env  # noqa: E402
from tests.conftest import Processes  # noqa: E402
from tests.nodes.test_hardware_ros import finish, hw_run, stand_in, statuses  # noqa: E402


def one_run(duration_s: float, busy: int) -> tuple[bool, str, float, float]:
    """(clean, outcome and reason, most late (s), the stand-in's clock most behind (s))."""
    env, procs = bench_env(), Processes()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            stand_in(procs, env, ready=True)
            for _ in range(busy):
                procs.start([sys.executable, "-c", "while True: pass"], env)
            rc, s = finish(hw_run(procs, env, Path(tmp), "trip", duration_s))
            bench = statuses(Path(tmp) / "trip", "vbench_sim_bench")
            behind = max(float(kv.get("clock_behind_max_s") or 0) for _, kv in bench)
            ok = rc == 0 and s["outcome"] == "completed" and s["clean"]
            why = s["outcome"] + (f": {s['outcome_reason']}" if s.get("outcome_reason") else "")
            return ok, why, float(s.get("sensor_late_max_s") or "nan"), behind
    finally:
        procs.end_all()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--duration-s", type=float, default=30.0)
    ap.add_argument("--busy", type=int, default=1, help="busy loops beside the run")
    a = ap.parse_args()
    trips = 0
    late = []
    for i in range(a.runs):
        ok, why, late_s, behind_s = one_run(a.duration_s, a.busy)
        trips += not ok
        late.append(late_s)
        print(
            f"run {i + 1:2d}: {why[:110]}; supervisor late at most {late_s:.3f} s, stand-in "
            f"clock behind at most {behind_s:.3f} s; load average {os.getloadavg()[0]:.1f}",
            flush=True,
        )
    print(
        f"spurious trips: {trips} of {a.runs} runs of {a.duration_s:g} s with {a.busy} busy "
        f"loop(s); supervisor late at most {max(late):.3f} s (trip limit 0.5 s)"
    )


if __name__ == "__main__":
    main()
