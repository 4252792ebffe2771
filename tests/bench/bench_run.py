"""Benchmark: `vbench run` through real processes and DDS on this machine.

Three measurements, each a ratio or a count measured in the same run (no fixed thresholds):

- ``startup``: command start to the first recorded sample (s), over ``--repeat`` short runs;
- ``speed``: an accelerated lockstep run of ``--duration-s`` s; prints the speed-up over real
  time (samples played / 1 kHz / wall time of the road) and the counts and gaps; with
  ``--busy``, a second run while the stress harness's busy loop holds one core, and the ratio
  of the two speed-ups;
- ``stress``: ``--repeat`` real-time runs of ``--duration-s`` s while a Python busy loop keeps
  one core busy; prints the counts on every stream and the gaps of each run.

Usage: python tests/bench/bench_run.py startup|speed|stress [--repeat N] [--duration-s S] [--busy]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[2]
VBENCH = str(Path(sys.executable).parent / "vbench")
ROAD = ["--road", "D", "--speed-kmh", "15", "--highpass-hz", "0.1", "--seed", "1"]


def _run(out: Path, name: str, duration_s: float, *extra: str) -> dict:
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(random.randint(100, 200)),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    r = subprocess.run(
        [
            VBENCH,
            "run",
            "--suspension",
            "hp_original",
            *ROAD,
            "--duration-s",
            str(duration_s),
            "--out",
            str(out),
            "--name",
            name,
            "--json",
            *extra,
        ],
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
    )
    if not r.stdout.strip().startswith("{"):
        sys.exit(f"run failed: {r.stderr.strip().splitlines()[-1:]}")
    return json.loads(r.stdout)


def startup(out: Path, repeat: int) -> None:
    from mcap.reader import make_reader

    times = []
    for i in range(repeat):
        _run(out, f"s{i}", 6.0)
        bag = out / f"s{i}"
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        with open(bag / f"s{i}_0.mcap", "rb") as fh:
            first = min(
                m.log_time
                for _, _, m in make_reader(fh).iter_messages(topics=["/vbench/actuator/setpoint"])
            )
        times.append((first - int(meta["custom_data"]["start_ns"])) * 1e-9)
        print(f"run {i + 1}: startup to the first recorded sample {times[-1]:.2f} s")
    print(f"startup: min {min(times):.2f} s, max {max(times):.2f} s over {repeat} runs")


def _counts(s: dict) -> str:
    pub = s.get("published", {})
    parts = [
        f"{t.rsplit('/', 1)[-1]} {v['received']}/{pub.get(t)} gaps {v['gaps']}"
        for t, v in s["topics"].items()
    ]
    return "; ".join(parts)


def _busy_core(seconds: float) -> subprocess.Popen[bytes]:
    """A Python busy loop that holds one core for ``seconds`` (the stress harness's)."""
    return subprocess.Popen(
        [sys.executable, "-c", f"import time\nt=time.time()\nwhile time.time()-t<{seconds}: pass"]
    )


def speed(out: Path, duration_s: float, busy: bool) -> None:
    s = _run(out, "speed", duration_s)
    print(f"accelerated {duration_s:g} s: {s['outcome']}, clean {s['clean']}: {_counts(s)}")
    print(f"speed-up over real time: {s['speedup']:.2f}x (road wall {s['road_wall_s']:.1f} s)")
    if not busy:
        return
    loop = _busy_core(duration_s + 120)
    try:
        b = _run(out, "speed_busy", duration_s)
    finally:
        loop.kill()
    print(f"with a busy core: {b['outcome']}, clean {b['clean']}: {_counts(b)}")
    print(
        f"speed-up over real time with a busy core: {b['speedup']:.2f}x "
        f"({b['speedup'] / s['speedup']:.2f} of the idle run's)"
    )


def stress(out: Path, repeat: int, duration_s: float) -> None:
    for i in range(repeat):
        busy = _busy_core(duration_s + 120)
        try:
            s = _run(out, f"rt{i}", duration_s, "--realtime")
        finally:
            busy.kill()
        print(
            f"real time {duration_s:g} s with a busy core, run {i + 1}: {s['outcome']}, "
            f"clean {s['clean']}: {_counts(s)}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["startup", "speed", "stress"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration-s", type=float, default=200.0)
    ap.add_argument("--busy", action="store_true", help="speed: also with one core held busy")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="vbench-bench-") as tmp:
        out = Path(tmp)
        if a.what == "startup":
            startup(out, a.repeat)
        elif a.what == "speed":
            speed(out, a.duration_s, a.busy)
        else:
            stress(out, a.repeat, a.duration_s)


if __name__ == "__main__":
    main()
