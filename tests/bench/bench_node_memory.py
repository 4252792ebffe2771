"""Benchmark: each node's resident memory over a long accelerated (lockstep) rehearsal.

Runs ``vbench run`` (hp_original, ISO D at 15 km/h, 0.1 Hz high-pass) for ``--duration-s`` of
sample time and reads every node's VmRSS from /proc every ``--every-s`` of wall time. The
run's sample time at each reading is estimated from the wall time, the run playing at a steady
pace between the first reading and the end. Prints, per node, its memory at ``--from-s`` of
sample time (the baseline, measured in the same run), at the end and at its peak after it,
and the ratios to the baseline: a node whose state streams stays near 1.00x.

Usage: python tests/bench/bench_node_memory.py [--duration-s 3600] [--from-s 300]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
VBENCH = str(Path(sys.executable).parent / "vbench")
NODES = ("vbench-road-node", "vbench-sim-bench", "vbench-supervisor", "vbench-recorder")


def _rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def node_pids() -> dict[str, int]:
    """Each running vbench node's PID, by executable name (also for bench_run.py cpu)."""
    out: dict[str, int] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        for arg in cmd[:3]:
            name = Path(arg.decode(errors="replace")).name
            if name in NODES:
                out[name] = int(d.name)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration-s", type=float, default=3600.0, help="sample time of the run")
    ap.add_argument("--from-s", type=float, default=300.0, help="baseline at this sample time")
    ap.add_argument("--every-s", type=float, default=2.0, help="wall time between readings")
    a = ap.parse_args()
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(random.randint(100, 200)),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    readings: list[tuple[float, dict[str, float]]] = []
    with tempfile.TemporaryDirectory() as out:
        cmd = [VBENCH, "run", "--suspension", "hp_original", "--road", "D", "--speed-kmh", "15"]
        cmd += ["--highpass-hz", "0.1", "--seed", "1", "--duration-s", str(a.duration_s)]
        cmd += ["--out", out, "--name", "mem", "--json"]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
        while proc.poll() is None:
            nodes = node_pids()
            if len(nodes) == len(NODES):
                rss = {n: _rss_mb(p) for n, p in nodes.items()}
                readings.append((time.monotonic(), {n: v for n, v in rss.items() if v}))
            time.sleep(a.every_s)
        stdout, stderr = proc.communicate()
    if proc.returncode != 0 or len(readings) < 3:
        sys.exit(f"run failed (exit {proc.returncode}): {stderr.decode()[-300:]}")
    outcome = json.loads(stdout)["outcome"]
    t0, t1 = readings[0][0], readings[-1][0]
    at = [(t - t0) / (t1 - t0) * a.duration_s for t, _ in readings]  # sample time (estimate)
    base_i = next(i for i, s in enumerate(at) if s >= a.from_s)
    print(f"rehearsal of {a.duration_s:g} s: {outcome}, {len(readings)} readings")
    for n in NODES:
        base = readings[base_i][1][n]
        after = [r[n] for _, r in readings[base_i:] if n in r]
        print(
            f"{n:18s} at {at[base_i]:6.0f} s {base:7.1f} MB; end {after[-1]:7.1f} MB "
            f"({after[-1] / base:.2f}x); peak after {max(after):7.1f} MB "
            f"({max(after) / base:.2f}x)"
        )


if __name__ == "__main__":
    main()
