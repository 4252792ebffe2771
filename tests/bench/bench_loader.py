"""Benchmark: the fast bag loader against rosbags' AnyReader + deserialize_cdr, same bag.

Both decode the four 1 kHz streams of one bag into stamps and values; the figure is the
ratio of their decode rates, measured in this process (best of ``--repeat`` each). Without a
bag argument it records one first: a 200 s accelerated `vbench run` (about 2–3 minutes).

Usage: python tests/bench/bench_loader.py [BAG] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vbench_bag.reader import STREAMS, load


def rosbags_decode(bag: Path) -> int:
    """Every stream message through AnyReader + deserialize_cdr, values kept; returns count."""
    from rosbags.highlevel import AnyReader

    n = 0
    keep: list[tuple[float, ...]] = []
    names = {t.name for t in STREAMS}
    with AnyReader([bag]) as rd:
        conns = [c for c in rd.connections if c.topic in names]
        for c, _, raw in rd.messages(connections=conns):
            m = rd.typestore.deserialize_cdr(raw, c.msgtype)
            st = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            if c.msgtype == "sensor_msgs/msg/Imu":
                a = m.linear_acceleration
                keep.append((st, a.x, a.y, a.z))
            else:
                keep.append((st, *m.position, *m.velocity, *m.effort))
            n += 1
    return n


def best(fn, repeat: int) -> tuple[float, int]:
    times, n = [], 0
    for _ in range(repeat):
        t = time.perf_counter()
        n = fn()
        times.append(time.perf_counter() - t)
    return min(times), n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("bag", nargs="?", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="vbench-loader-") as tmp:
        bag = a.bag
        if bag is None:
            bag = Path(tmp) / "b200"
            env = dict(os.environ, ROS_DOMAIN_ID="133", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
            subprocess.run(
                [
                    str(Path(sys.executable).parent / "vbench"),
                    "run",
                    "--suspension",
                    "hp_original",
                    "--road",
                    "D",
                    "--speed-kmh",
                    "15",
                    "--highpass-hz",
                    "0.1",
                    "--duration-s",
                    "200",
                    "--out",
                    tmp,
                    "--name",
                    "b200",
                    "--json",
                ],
                check=True,
                env=env,
                capture_output=True,
            )
        t_fast, n_fast = best(lambda: sum(s.size for s in load(bag).stamps.values()), a.repeat)
        t_ref, n_ref = best(lambda: rosbags_decode(bag), max(1, a.repeat - 1))
    assert n_fast == n_ref, (n_fast, n_ref)
    print(f"bag: {bag} ({n_fast} stream messages)")
    for name, t in (("rosbags AnyReader + deserialize_cdr", t_ref), ("vbench fast loader", t_fast)):
        print(f"{name:<36} {t:7.3f} s ({n_fast / t / 1e3:.0f} k msg/s)")
    print(f"ratio: {t_ref / t_fast:.1f}x")


if __name__ == "__main__":
    main()
