"""Benchmark: `vbench run` through real processes and DDS on this machine.

Four measurements, each a ratio or a count measured in the same run (no fixed thresholds):

- ``startup``: command start to the first recorded sample (s), over ``--repeat`` short runs;
- ``speed``: an accelerated lockstep run of ``--duration-s`` s; prints the speed-up over real
  time (samples played / 1 kHz / wall time of the road) and the counts and gaps; with
  ``--busy``, a second run while the stress harness's busy loop holds one core, and the ratio
  of the two speed-ups;
- ``cpu``: an accelerated lockstep run of ``--duration-s`` s; prints each node's CPU (utime +
  stime from /proc), their sum against the cores over the road's wall time, and against the
  CPU a 6x rehearsal on this machine's cores would have for the same samples;
- ``stress``: ``--repeat`` real-time runs of ``--duration-s`` s while a Python busy loop keeps
  one core busy; prints the counts on every stream and the gaps of each run.

Usage: python tests/bench/bench_run.py startup|speed|stress|cpu [--repeat N] [--duration-s S]
    [--busy]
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

import yaml
from bench_node_memory import NODES, node_pids  # the same nodes, found the same way

from vbench_core import contract

REPO = Path(__file__).resolve().parents[2]
VBENCH = str(Path(sys.executable).parent / "vbench")
ROAD = ["--road", "D", "--speed-kmh", "15", "--highpass-hz", "0.1", "--seed", "1"]


def _env() -> dict[str, str]:
    return dict(
        os.environ,
        ROS_DOMAIN_ID=str(random.randint(100, 200)),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )


def _run(out: Path, name: str, duration_s: float, *extra: str) -> dict:
    r = subprocess.run(
        _command(out, name, duration_s, *extra),
        capture_output=True,
        text=True,
        env=_env(),
        cwd=REPO,
    )
    if not r.stdout.strip().startswith("{"):
        sys.exit(f"run failed: {r.stderr.strip().splitlines()[-1:]}")
    return json.loads(r.stdout)


def _command(out: Path, name: str, duration_s: float, *extra: str) -> list[str]:
    return [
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
    ]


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


def _node_cpu_s() -> dict[str, float]:
    """Each running vbench node's CPU so far (s, utime + stime from /proc), by executable."""
    tick = os.sysconf("SC_CLK_TCK")
    found: dict[str, float] = {}
    for name, pid in node_pids().items():
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        found[name] = (int(fields[11]) + int(fields[12])) / tick
    return found


def cpu(out: Path, duration_s: float) -> None:
    """An accelerated lockstep run; each node's CPU, read every 0.2 s until it ends."""
    p = subprocess.Popen(
        _command(out, "cpu", duration_s), stdout=subprocess.PIPE, text=True, env=_env(), cwd=REPO
    )
    last: dict[str, float] = {}
    while p.poll() is None:
        last.update(_node_cpu_s())
        time.sleep(0.2)
    s = json.loads(p.stdout.read() if p.stdout else "{}")
    samples = s["published"]["/vbench/actuator/setpoint"]
    cores = os.cpu_count() or 1
    total = sum(last.values())
    print(f"lockstep {duration_s:g} s: {s['outcome']}, {samples} samples, {s['speedup']:.2f}x")
    for name in NODES:
        print(f"{name:18s} {last.get(name, float('nan')):6.1f} s of CPU")
    budget = cores * samples / contract.SAMPLE_RATE_HZ / 6.0
    print(
        f"all nodes {total:.1f} s of CPU, {total / (cores * s['road_wall_s']):.2f} of the "
        f"{cores} cores over the road's {s['road_wall_s']:.1f} s; a 6x rehearsal on {cores} "
        f"cores has {budget:.1f} s for these samples ({total / budget:.2f}x that)"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["startup", "speed", "stress", "cpu"])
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
        elif a.what == "cpu":
            cpu(out, a.duration_s)
        else:
            stress(out, a.repeat, a.duration_s)


if __name__ == "__main__":
    main()
