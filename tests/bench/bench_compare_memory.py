"""Benchmark: `vbench compare`'s peak memory and time against the length of the recording.

Writes synthetic bags (``--lengths-s``, default 200 s, 1 h and 2 h of run at 1 kHz, plus 2 s
ramps; in a temporary folder, or ``--keep DIR``): the four contract streams with a continuous
road (a leaky random walk), a sprung acceleration filtered from it, and sines on the pull-wire
and pull-rod. Then runs ``vbench compare --json`` on each bag beside the 200 s one (two
suspensions) and prints its peak resident memory (the child's ru_maxrss) and wall time; the
baseline is the same command's figures on the shortest bag, measured in the same run, so the
ratios say how memory and time grow with the length.

Usage: python tests/bench/bench_compare_memory.py [--lengths-s 200 3600 7200] [--keep DIR]
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.signal import lfilter

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from tests.conftest import vbench_exe  # noqa: E402
from vbench_bag import cdr  # noqa: E402
from vbench_bag.writer import BagWriter  # noqa: E402
from vbench_core import contract  # noqa: E402

FS = 1000
RAMP = 2 * FS
BLOCK = 20_000  # samples encoded per numpy block
T0_NS = 1_790_000_000_000_000_000


def _info(suspension: str, run: int) -> dict[str, str]:
    return {
        "suspension": suspension,
        "road": "synthetic leaky random walk",
        "road_class": "D",
        "seed": "1",
        "speed_kmh": "15.0",
        "fs_hz": str(FS),
        "highpass_hz": "0.1",
        "ramp_in_samples": str(RAMP),
        "run_samples": str(run),
        "ramp_out_samples": str(RAMP),
        "duration_s": str(run / FS),
        "tyre_stiffness_n_per_m": "600000.0",
        "tyre_damping_n_s_per_m": "5700.0",
        "suspension_yaml": f"name: {suspension}\ntype: synthetic\n",
    }


class _Rows:
    """A codec's message as a template row, filled for a block of samples at once."""

    def __init__(self, template: bytes, spans: list[tuple[int, int]]):
        self.t = np.frombuffer(template, dtype=np.uint8)
        self.spans = spans  # (byte offset, doubles) of each array, in order

    def block(self, ns: np.ndarray, *cols: np.ndarray) -> np.ndarray:
        m = np.tile(self.t, (ns.size, 1))
        sec, nsec = np.divmod(ns, 1_000_000_000)
        m[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(-1, 4)
        m[:, 8:12] = nsec.astype("<u4").view(np.uint8).reshape(-1, 4)
        k = 0
        for off, n in self.spans:
            for j in range(n):
                a = off + 8 * j
                m[:, a : a + 8] = cols[k].astype("<f8").view(np.uint8).reshape(-1, 8)
                k += 1
        return m


def write_bag(folder: Path, suspension: str, run: int, seed: int) -> None:
    """A synthetic recording of ``run`` samples of run (plus the ramps), written block by
    block (the writer never holds more than a block)."""
    n = RAMP + run + RAMP
    sp_c = cdr.JointStateCodec(contract.FRAME_ACTUATOR, ["actuator"], 1, 1, 0)
    fb_c = cdr.JointStateCodec(contract.FRAME_ACTUATOR, ["actuator"], 1, 1, 1)
    ds_c = cdr.JointStateCodec(contract.FRAME_BENCH, ["suspension", "tyre"], 2, 0, 2)
    im_c = cdr.ImuCodec(contract.FRAME_SPRUNG_MASS)
    sp_t, fb_t = sp_c.encode(0, 0, [0.0], [0.0]), fb_c.encode(0, 0, [0.0], [0.0], [0.0])
    ds_t = ds_c.encode(0, 0, [0.0, 0.0], [], [0.0, 0.0])
    im_t = im_c.encode(0, 0, [0.0] * cdr.IMU_DOUBLES)
    rows = {
        contract.ACTUATOR_SETPOINT.name: _Rows(sp_t, list(cdr.joint_state_fields(sp_t))),
        contract.ACTUATOR_FEEDBACK.name: _Rows(fb_t, list(cdr.joint_state_fields(fb_t))),
        contract.DISPLACEMENT.name: _Rows(ds_t, list(cdr.joint_state_fields(ds_t))),
        contract.ACCELEROMETER.name: _Rows(
            im_t, [(cdr.imu_doubles_offset(im_t) + 8 * cdr.IMU_LINEAR_ACCEL, 4)]
        ),
    }
    rng = np.random.default_rng(seed)
    walk_zi, acc_zi = np.zeros(1), np.zeros(2)
    bw = BagWriter(folder, contract.STREAMS, _info(suspension, run))
    for a in range(0, n, BLOCK):
        k = np.arange(a, min(n, a + BLOCK))
        ns = T0_NS + k * 1_000_000
        w, walk_zi = lfilter([1.0], [1.0, -0.9995], rng.normal(0, 2e-5, k.size), zi=walk_zi)
        acc, acc_zi = lfilter([0.5, 0.0, 0.25], [1.0], w * 1e3, zi=acc_zi)
        t = k / FS
        wire = 0.1 + 5e-3 * np.sin(2 * np.pi * 2.0 * t)
        rod = 0.05 + 1e-3 * np.sin(2 * np.pi * 10.0 * t)
        z = np.zeros(k.size)
        mats = {
            contract.ACTUATOR_SETPOINT.name: rows[contract.ACTUATOR_SETPOINT.name].block(ns, w, z),
            contract.ACTUATOR_FEEDBACK.name: rows[contract.ACTUATOR_FEEDBACK.name].block(
                ns, w, z, z
            ),
            contract.ACCELEROMETER.name: rows[contract.ACCELEROMETER.name].block(ns, z, z, acc, z),
            contract.DISPLACEMENT.name: rows[contract.DISPLACEMENT.name].block(ns, wire, rod, z, z),
        }
        for i, stamp in enumerate(ns.tolist()):
            for topic, m in mats.items():
                bw.write(topic, m[i].tobytes(), stamp, stamp)
    bw.close({"outcome": "completed"})


def compare(bags: list[Path]) -> tuple[float, float, int]:
    """(peak resident memory MB, wall s, exit code) of ``vbench compare --json`` in a child
    of its own (ru_maxrss of the grandchildren is the one measured: a fresh interpreter)."""
    probe = (
        "import resource, subprocess, sys, time\n"
        "t = time.perf_counter()\n"
        "r = subprocess.run(sys.argv[1:], capture_output=True)\n"
        "dt = time.perf_counter() - t\n"
        "kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss\n"
        "print(kb, dt, r.returncode)\n"
        "sys.stderr.write(r.stderr.decode()[-500:])\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", probe, vbench_exe(), "compare", "--json", *map(str, bags)],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    kb, dt, rc = r.stdout.split()
    if int(rc) != 0:
        print(f"  compare exit {rc}: {r.stderr.strip()[-300:]}", flush=True)
    return int(kb) / 1024, float(dt), int(rc)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lengths-s", type=float, nargs="+", default=[200.0, 3600.0, 7200.0])
    ap.add_argument("--keep", type=Path, help="write (or reuse) the bags in this folder")
    a = ap.parse_args()
    tmp = None if a.keep else tempfile.TemporaryDirectory()
    root = a.keep or Path(tmp.name)  # type: ignore[union-attr]
    root.mkdir(parents=True, exist_ok=True)
    lengths = sorted(a.lengths_s)
    other = root / f"air_spring_{lengths[0]:g}s"
    if not other.exists():
        write_bag(other, "air_spring", round(lengths[0] * FS), seed=2)
    base_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    first: tuple[float, float] | None = None
    for s in lengths:
        bag = root / f"hp_original_{s:g}s"
        if not bag.exists():
            t = time.perf_counter()
            write_bag(bag, "hp_original", round(s * FS), seed=1)
            print(f"wrote {bag.name} in {time.perf_counter() - t:.0f} s", flush=True)
        mb, dt, rc = compare([bag, other])
        first = first or (mb, dt)
        print(
            f"compare {s:>6g} s bag + {lengths[0]:g} s bag: peak {mb:7.0f} MB "
            f"({mb / first[0]:.2f}x the shortest), {dt:6.1f} s ({dt / first[1]:.2f}x; length "
            f"{s / lengths[0]:.1f}x), exit {rc}",
            flush=True,
        )
    print(f"(this script's own interpreter: {base_rss:.0f} MB)")
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
