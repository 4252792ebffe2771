"""Benchmark: how much sample time a SIGKILL of the recorder loses, over real runs.

Each of ``--kills`` real-time runs (``vbench run --realtime``: road, bench, supervisor and
recorder as separate processes on DDS, a domain of its own) has a probe beside it: plain rclpy,
one wait set, raw bytes with their message info, on the four sample streams. At a random count
of setpoints (uniform over the run after the ramp-in), the probe SIGKILLs the recorder and notes
the wall time. The runner then sees its recorder gone and ends the other nodes, and
``vbench bag recover`` repairs the bag. For each stream:

    loss = (stamp of the last sample its publisher sent before the kill: the largest header
            stamp whose DDS source timestamp is earlier) - (last stamp in the recovered bag), s

A kill's loss is the largest over the streams. The baseline, measured in the same run, is the
recorder's chunk period in its own killed file (recover keeps it as ``*.mcap.damaged``): the
median log-time step between the starts of consecutive chunks, what an open chunk holds when
it is closed. Printed: each kill's loss per stream and its chunk period, then the losses, their
max, and the max as a ratio to ``vbench_bag.writer.FLUSH_S`` and to the largest chunk period.
``--busy``: a Python busy loop holds one core through every run (bench_run.py's stress
harness). Every process this script starts is ended, kill or not.

Usage: python tests/bench/bench_sigkill.py [--kills 10] [--duration-s 10] [--seed 1] [--busy]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
VBENCH = str(Path(sys.executable).parent / "vbench")
ROAD = ["--road", "D", "--speed-kmh", "15", "--highpass-hz", "0.1", "--seed", "1"]
RAMP_SAMPLES = 2000  # the road's ramp-in and ramp-out (2 s each at 1 kHz)


def _streams() -> list:
    from vbench_core import contract

    return [
        contract.ACTUATOR_SETPOINT,
        contract.ACTUATOR_FEEDBACK,
        contract.ACCELEROMETER,
        contract.DISPLACEMENT,
    ]


def probe(out: Path, kill_pid: int, kill_at: int, idle_s: float) -> None:
    """The probe process: take every sample with its source timestamp; SIGKILL ``kill_pid``
    at the ``kill_at``-th setpoint; save stamps, source times and the kill time (ns) to
    ``out`` (.npz) once nothing has arrived for ``idle_s`` after the kill."""
    import rclpy
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    from vbench_bag import cdr
    from vbench_ros import rostypes

    rclpy.init()
    node = rclpy.create_node("vbench_bench_sigkill_probe")
    topics = _streams()
    subs = [
        node.create_subscription(
            rostypes.msg_class(t), t.name, lambda _: None, rostypes.qos_profile(t.qos), raw=True
        )
        for t in topics
    ]
    ws = _rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, node.context.handle)
    got: list[list[tuple[int, int]]] = [[] for _ in topics]
    kill_ns = 0
    last = time.monotonic()
    t_end = last + 120.0  # a run that never starts: give up
    while time.monotonic() < t_end:
        with contextlib.ExitStack() as handles:
            ws.clear_entities()
            for s in subs:
                handles.enter_context(s.handle)
                ws.add_subscription(s.handle)
            ws.wait(50_000_000)
            for i, s in enumerate(subs):
                if not ws.is_ready("subscription", i):
                    continue
                while (m := s.handle.take_message(s.msg_type, True)) is not None:
                    got[i].append((cdr.stamp_ns(m[0]), int(m[1]["source_timestamp"])))
                    last = time.monotonic()
        if not kill_ns and len(got[0]) >= kill_at:
            kill_ns = time.time_ns()
            os.kill(kill_pid, signal.SIGKILL)
        if kill_ns and time.monotonic() - last > idle_s:
            break
        time.sleep(0.002)
    arrays = {f"t{i}": np.array(g, dtype=np.int64).reshape(-1, 2) for i, g in enumerate(got)}
    np.savez(out, kill_ns=np.array(kill_ns), **arrays)
    node.destroy_node()
    rclpy.shutdown()


def _child(parent: subprocess.Popen, name: str, timeout_s: float = 60.0) -> int:
    """The pid of ``parent``'s child whose command line holds ``name``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and parent.poll() is None:
        r = subprocess.run(
            ["pgrep", "-P", str(parent.pid), "-f", name], capture_output=True, text=True
        )
        if r.stdout.strip():
            return int(r.stdout.split()[0])
        time.sleep(0.05)
    err = parent.stderr.read() if parent.poll() is not None and parent.stderr else ""
    raise RuntimeError(f"no {name} child of {parent.pid} within {timeout_s:g} s {err[-300:]}")


def _children(pid: int) -> list[int]:
    """The pids of a process's children (the runner's nodes, each in a session of its own)."""
    r = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(x) for x in r.stdout.split()]


def _end(p: subprocess.Popen) -> None:
    """End a process this script started, and its children (the runner's nodes run in
    sessions of their own, so they outlive a runner that is killed): SIGTERM to every session,
    then SIGKILL to what is still there after 10 s."""
    nodes = _children(p.pid) if p.poll() is None else []
    for g in (p.pid, *nodes):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(g, signal.SIGTERM)
    deadline = time.monotonic() + 10
    with contextlib.suppress(subprocess.TimeoutExpired):
        p.wait(timeout=10)
    for g in (p.pid, *nodes):
        while g != p.pid and time.monotonic() < deadline and _alive(g):
            time.sleep(0.05)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(g, signal.SIGKILL)
    p.wait()


def _alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _bag_tail(bag: Path) -> dict[str, int]:
    """The recovered bag's last header stamp per stream (ns)."""
    from mcap.reader import make_reader

    from vbench_bag import cdr
    from vbench_bag.layout import mcap_file

    last: dict[str, int] = {}
    with open(mcap_file(bag), "rb") as fh:
        topics = sorted(t.name for t in _streams())
        for _, ch, msg in make_reader(fh).iter_messages(topics=topics, log_time_order=False):
            last[ch.topic] = max(last.get(ch.topic, 0), cdr.stamp_ns(msg.data))
    return last


def _chunk_period(original: Path) -> float:
    """The recorder's chunk period in its own (killed) file (s): the median step between
    consecutive chunks' first log times."""
    from mcap.exceptions import McapError
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    starts = []
    with open(original, "rb") as fh, contextlib.suppress(McapError, EOFError, ValueError):
        for rec in StreamReader(fh, emit_chunks=True).records:
            if isinstance(rec, Chunk) and rec.message_start_time:
                starts.append(rec.message_start_time)
    return float(np.median(np.diff(starts))) * 1e-9 if len(starts) > 2 else float("nan")


def one_kill(
    out: Path, k: int, duration_s: float, rng: random.Random, busy: bool
) -> tuple[dict[str, float], float]:
    """One run, its recorder SIGKILLed at a random setpoint: (loss per stream in s, the
    recorder's chunk period in s)."""
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(rng.randint(100, 200)),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    name = f"kill{k}"
    total = int(duration_s * 1000) + 2 * RAMP_SAMPLES
    kill_at = rng.randint(RAMP_SAMPLES, total - RAMP_SAMPLES)
    npz = out / f"{name}.npz"
    started: list[subprocess.Popen] = []
    try:
        if busy:
            started.append(
                subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)
            )
        run = subprocess.Popen(
            [
                VBENCH,
                "run",
                "--realtime",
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
            ],
            env=env,
            cwd=REPO,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        started.append(run)
        recorder = _child(run, "vbench-recorder")
        pr = subprocess.Popen(
            [
                sys.executable,
                __file__,
                "--probe",
                str(npz),
                "--kill-pid",
                str(recorder),
                "--kill-at",
                str(kill_at),
            ],
            env=env,
            start_new_session=True,
        )
        started.append(pr)
        run.communicate(timeout=duration_s + 120)
        pr.wait(timeout=180)
    finally:
        for p in reversed(started):
            _end(p)
    rec = subprocess.run(
        [VBENCH, "bag", "recover", str(out / name), "--json"], capture_output=True, text=True
    )
    if rec.returncode != 0:
        raise RuntimeError(f"recover failed: {rec.stderr.strip()[-300:]}")
    period = _chunk_period(Path(json.loads(rec.stdout)["damaged_copy"]))
    data = np.load(npz)
    kill_ns = int(data["kill_ns"])
    if not kill_ns:
        raise RuntimeError(f"kill {k}: the probe never reached setpoint {kill_at}")
    kept = _bag_tail(out / name)
    loss = {}
    for i, t in enumerate(_streams()):
        seen = data[f"t{i}"]
        before = seen[seen[:, 1] < kill_ns, 0]
        loss[t.name] = (int(before.max()) - kept.get(t.name, 0)) * 1e-9
    return loss, period


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=10)
    ap.add_argument("--duration-s", type=float, default=10.0, help="each run's road (s)")
    ap.add_argument("--seed", type=int, default=1, help="the kill times' and domains' seed")
    ap.add_argument("--busy", action="store_true", help="hold one core busy through each run")
    ap.add_argument("--probe", help=argparse.SUPPRESS)
    ap.add_argument("--kill-pid", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--kill-at", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.probe:
        probe(Path(a.probe), a.kill_pid, a.kill_at, idle_s=3.0)
        return
    from vbench_bag.writer import FLUSH_S

    rng = random.Random(a.seed)
    short = {t.name: t.name.rsplit("/", 1)[-1] for t in _streams()}
    print(
        f"{'kill':>4} "
        + " ".join(f"{s:>12}" for s in short.values())
        + f" {'loss s':>8} {'chunk s':>8}"
    )
    losses, periods = [], []
    with tempfile.TemporaryDirectory(prefix="vbench-sigkill-") as tmp:
        for k in range(a.kills):
            loss, period = one_kill(Path(tmp), k, a.duration_s, rng, a.busy)
            losses.append(max(loss.values()))
            periods.append(period)
            print(
                f"{k + 1:>4} "
                + " ".join(f"{loss[t]:>12.3f}" for t in short)
                + f" {losses[-1]:>8.3f} {period:>8.3f}",
                flush=True,
            )
    worst = max(losses)
    print("losses (s): " + " ".join(f"{x:.3f}" for x in losses))
    print(
        f"max loss {worst:.3f} s = {worst / FLUSH_S:.2f} x FLUSH_S ({FLUSH_S:g} s) = "
        f"{worst / max(periods):.2f} x the largest chunk period measured "
        f"({max(periods):.3f} s)"
    )
    print(
        json.dumps(
            {"losses_s": losses, "max_s": worst, "flush_s": FLUSH_S, "chunk_period_s": periods}
        )
    )


if __name__ == "__main__":
    main()
