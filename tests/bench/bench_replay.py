"""Benchmark: how closely `vbench replay` at rate 1 keeps the recorded timing on this machine.

Replays the 10 s, 1 kHz source bag of tests/nodes/test_replay_ros.py (every contract stream) into a
subscriber process and prints the interval error |received interval - recorded interval| (p50,
p99, max) and the replayed span against the recorded one, with the load average. These are
measurements, not pass/fail: a loaded shared machine moves them (the README's figures: p99
under 2 ms, span within 0.1 %).

Usage: python tests/bench/bench_replay.py [--repeat N]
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

from tests.nodes.test_replay_ros import PROBE, STREAMS, _messages, _rows  # noqa: E402
from vbench_bag.writer import BagWriter  # noqa: E402
from vbench_core import contract  # noqa: E402

VBENCH = str(Path(sys.executable).parent / "vbench")


def once(bag: Path, out: Path) -> None:
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(random.randint(100, 200)),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    msgs = _messages(bag)
    names = [t.name for t in STREAMS]
    by_name = {t.name: t.msg_type for t in contract.TOPICS}
    probe = subprocess.Popen(
        [
            sys.executable,
            PROBE,
            *[f"--topic={n}:{by_name[n]}:{len(msgs[n])}" for n in names],
            "--out",
            str(out),
        ],
        env=env,
        cwd=REPO,
    )
    rp = subprocess.run(
        [VBENCH, "replay", str(bag), "--rate", "1", "--topics", *names, "--wait-subscribers", "1"],
        env=env,
        cwd=REPO,
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
    )
    probe.wait(timeout=120)
    if rp.returncode != 0:
        sys.exit(f"replay failed: {rp.stderr.strip().splitlines()[-1:]}")
    got = np.load(out)
    errors, first, last, rec_first, rec_last, lost = [], [], [], [], [], 0
    for i, n in enumerate(names):
        recv = got[f"t{i}_recv_ns"]
        log = np.array([m[0] for m in msgs[n]], dtype=np.int64)
        lost += log.size - recv.size
        k = min(recv.size, log.size)
        errors.append(np.abs(np.diff(recv[:k]) - np.diff(log[:k])))
        first.append(recv[0])
        last.append(recv[-1])
        rec_first.append(log[0])
        rec_last.append(log[-1])
    err = np.concatenate(errors) * 1e-6
    recorded_s = (max(rec_last) - min(rec_first)) * 1e-9
    replayed_s = (max(last) - min(first)) * 1e-9
    print(
        f"interval error p50 {np.percentile(err, 50):.3f} ms, p99 {np.percentile(err, 99):.3f}"
        f" ms, max {err.max():.3f} ms; span {replayed_s:.4f} s vs {recorded_s:.4f} s recorded "
        f"({(replayed_s / recorded_s - 1) * 100:+.4f} %); lost {lost}; "
        f"load average {os.getloadavg()[0]:.1f}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="vbench-bench-replay-") as tmp:
        bag = Path(tmp) / "src"
        w = BagWriter(bag, contract.TOPICS, {"source": "bench_replay"})
        for topic, data, log_ns, stamp in _rows(np.random.default_rng(7)):
            w.write(topic, data, log_ns, stamp)
        w.close({"outcome": "completed"})
        for i in range(a.repeat):
            once(bag, Path(tmp) / f"p{i}.npz")


if __name__ == "__main__":
    main()
