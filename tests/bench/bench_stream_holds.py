"""Benchmark: how long one sensor stream stands still at a starved RELIABLE reader while the
others flow, with Fast DDS's default writer heartbeat (3 s) and with vbench's (50 ms).

A free-running stand-in publishes the three sensor streams; a probe subscriber (EventsExecutor,
raised like the supervisor) shares one pinned core with a SCHED_FIFO busy loop that takes the
core for ``--starve-s`` every ``--every-s``: its shared-memory port overflows and single samples
are lost, to be repaired by the reliable protocol. Per stream, a sample's *hold* is its arrival
minus the earliest arrival of a sample of another stream stamped no earlier: the time it waited
behind a repair, beyond the starvation all streams share. Both cases run in the same call, each
``--repeat`` times; the baseline's profile is vbench's without its data-writer heartbeat.

Needs root (SCHED_FIFO, nice -10) and two cores. Prints each case's hold (max, and the count
above 0.1 s) and the ratio of the maxima.

Usage: python tests/bench/bench_stream_holds.py [--duration-s 30] [--repeat 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from tests.bench.bench_hardware import bench_env  # noqa: E402
from tests.conftest import Processes  # noqa: E402
from tests.nodes.test_hardware_ros import stand_in  # noqa: E402
from vbench_ros.middleware import FASTDDS_XML, PROFILE_ENV  # noqa: E402

STARVE = """
import os, sys, time
os.sched_setaffinity(0, {1})
os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
on, off = float(sys.argv[1]), float(sys.argv[2])
while True:
    t = time.monotonic()
    while time.monotonic() - t < on:
        pass
    time.sleep(off)
"""

PROBE = """
import json, os, sys, time
import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from sensor_msgs.msg import Imu, JointState
from vbench_bag import cdr
from vbench_core import contract
from vbench_ros import rostypes
from vbench_ros.middleware import init_rclpy
from vbench_ros.priority import raise_priority

os.sched_setaffinity(0, {1})
init_rclpy()
node = rclpy.create_node("vbench_bench_stream_holds")
raise_priority()
arrivals = {}
def taker(name):
    rows = arrivals.setdefault(name, [])
    return lambda data: rows.append((time.time_ns(), cdr.stamp_ns(data)))
qos = rostypes.qos_profile(contract.STREAM_QOS)
for topic, cls, name in ((contract.ACTUATOR_FEEDBACK, JointState, "feedback"),
                         (contract.ACCELEROMETER, Imu, "accel"),
                         (contract.DISPLACEMENT, JointState, "displacement")):
    node.create_subscription(cls, topic.name, taker(name), qos, raw=True)
ex = EventsExecutor()
ex.add_node(node)
end = time.monotonic() + float(sys.argv[1])
while time.monotonic() < end:
    ex.spin_once(timeout_sec=0.1)
out = {}
arr = {k: np.array(v, dtype=np.int64) for k, v in arrivals.items()}
for k, a in arr.items():
    holds = []
    for o in (arr[x] for x in arr if x != k):
        o = o[np.argsort(o[:, 1])]
        i = np.searchsorted(o[:, 1], a[:, 1])
        ok = i < len(o)
        h = np.zeros(len(a))
        h[ok] = (a[ok, 0] - o[i[ok], 0]) * 1e-9
        holds.append(h)
    h = np.min(np.vstack(holds), axis=0)
    out[k] = {"n": len(a), "hold_max_s": float(h.max()),
              "holds_over_0.1_s": int(np.sum(np.diff((h > 0.1).astype(int)) == 1))}
print(json.dumps(out))
"""


def baseline_profile(tmp: Path) -> Path:
    """vbench's profile without its data-writer element: Fast DDS's default heartbeat."""
    tree = ET.parse(FASTDDS_XML)
    root = tree.getroot()
    for el in [e for e in root if e.tag.endswith("data_writer")]:
        root.remove(el)
    path = tmp / "baseline_fastdds.xml"
    tree.write(path, xml_declaration=True, encoding="UTF-8")
    return path


def one(profile: Path, duration_s: float, starve_s: float, every_s: float) -> dict:
    env, procs = dict(bench_env(), **{PROFILE_ENV: str(profile)}), Processes()
    try:
        stand_in(procs, env, ready=True)
        procs.start([sys.executable, "-c", STARVE, str(starve_s), str(every_s - starve_s)], env)
        r = subprocess.run(
            [sys.executable, "-c", PROBE, str(duration_s)],
            env=env,
            capture_output=True,
            text=True,
            cwd=REPO,
            start_new_session=True,
            timeout=duration_s + 120,
        )
        if r.returncode != 0:
            raise SystemExit(f"probe failed: {r.stderr[-1000:]}")
        return json.loads(r.stdout.strip().splitlines()[-1])
    finally:
        procs.end_all()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration-s", type=float, default=30.0)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--starve-s", type=float, default=0.3)
    ap.add_argument("--every-s", type=float, default=1.3)
    a = ap.parse_args()
    if os.cpu_count() is None or os.cpu_count() < 2:
        raise SystemExit("needs two cores: the stand-in on one, the starved probe on the other")
    worst: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        cases = {
            "default heartbeat (3 s)": baseline_profile(Path(tmp)),
            "vbench (50 ms)": FASTDDS_XML,
        }
        for _ in range(a.repeat):
            for name, profile in cases.items():
                res = one(profile, a.duration_s, a.starve_s, a.every_s)
                hold = max(v["hold_max_s"] for v in res.values())
                worst[name] = max(worst.get(name, 0.0), hold)
                per = ", ".join(
                    f"{k} {v['hold_max_s']:.3f} s ({v['holds_over_0.1_s']} > 0.1 s, n {v['n']})"
                    for k, v in res.items()
                )
                print(f"{name}: hold max {hold:.3f} s; {per}", flush=True)
    base, ours = worst.values()
    print(
        f"stream hold, worst of {a.repeat} runs of {a.duration_s:g} s (starved {a.starve_s:g} s "
        f"every {a.every_s:g} s): default {base:.3f} s, vbench {ours:.3f} s, "
        f"ratio {ours / base:.3f}"
    )


if __name__ == "__main__":
    main()
