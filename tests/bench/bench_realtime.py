"""Benchmark: a long real-time road node run into a subscriber process, on this machine.

The road node plays ``--duration-s`` s (class D, 10 km/h, seed 7, 1 s ramps) at 1 kHz, ungated,
into tests/ros_probe.py; prints how many samples arrived of those sent and whether they equal
the generator's output bit for bit. Beyond the streams' history depth (10 000 samples) a
subscriber that stalls loses samples (KEEP_LAST), so this is a measurement of the machine, not a
test (one such 200 s run lost 12 % of its samples while other work ran).

Usage: python tests/bench/bench_realtime.py [--duration-s 60] [--repeat 1]
"""

from __future__ import annotations

import argparse
import os
import random
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from vbench_core.playback import played  # noqa: E402
from vbench_core.road import generate, make_spec  # noqa: E402

BIN = Path(sys.executable).parent


def once(duration_s: float, out: Path) -> None:
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(random.randint(100, 200)),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    prof = generate(
        make_spec(road_class="D", speed_kmh=10, duration_s=duration_s, highpass_hz=0.1), 1000, 7
    )
    w_nom, _, _ = played(prof, 1.0, 1.0)
    probe = subprocess.Popen(
        [
            sys.executable,
            str(REPO / "tests/ros_probe.py"),
            "--topic",
            "/vbench/actuator/setpoint:joint",
            "--expect",
            str(w_nom.size),
            "--out",
            str(out),
            "--idle-timeout",
            "3",
        ],
        env=env,
    )
    node = subprocess.run(
        [
            str(BIN / "vbench-road-node"),
            "--ros-args",
            "--params-file",
            str(REPO / "ros_ws/params/road_node.yaml"),
            "-p",
            f"duration_s:={duration_s}",
            "-p",
            "seed:=7",
            "-p",
            "ramp_in_s:=1.0",
            "-p",
            "ramp_out_s:=1.0",
        ],
        env=env,
        capture_output=True,
        text=True,
    )
    probe.wait(timeout=120)
    d = np.load(out)
    got = int(d["t0_received"])
    pos = d["t0_pos"][:, 0]
    exact = got == w_nom.size and np.array_equal(pos, w_nom)
    gaps = int(np.sum(np.diff(d["t0_stamps"]) != 1_000_000))
    print(
        f"real time {duration_s:g} s: node exit {node.returncode}; received {got} of "
        f"{w_nom.size} ({(1 - got / w_nom.size) * 100:.2f} % lost), {gaps} gaps, "
        f"bit-exact {exact}; load average {os.getloadavg()[0]:.1f}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=1)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="vbench-bench-rt-") as tmp:
        for i in range(a.repeat):
            once(a.duration_s, Path(tmp) / f"p{i}.npz")


if __name__ == "__main__":
    main()
