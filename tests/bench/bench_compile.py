"""Benchmark: the simulator kernel's numba compile, cold and warm. Each figure is a fresh
interpreter running ``python -m vbench_physics.model`` (``warm_up``: every entry point the
bench node, ``simulate`` and the design loop use), with NUMBA_CACHE_DIR an empty folder (cold)
and then the folder that run filled (warm); the baseline, measured in the same run, is the same
interpreter importing the model without compiling anything.

Usage: python tests/bench/bench_compile.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

IMPORT_ONLY = "import vbench_physics.model"
WARM_UP = "from vbench_physics.model import warm_up; warm_up()"


def timed(code: str, cache: str) -> float:
    """Wall time (s) of a fresh interpreter running ``code`` with NUMBA_CACHE_DIR=``cache``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], env=env, check=True)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="warm starts and imports (best of)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        base = min(timed(IMPORT_ONLY, cache) for _ in range(a.repeat))
        cold = timed(WARM_UP, cache)
        warm = min(timed(WARM_UP, cache) for _ in range(a.repeat))
    print(f"import only (baseline): {base:.2f} s")
    print(f"cold compile: {cold:.1f} s ({cold - base:.1f} s over the baseline)")
    print(f"warm start: {warm:.2f} s ({warm - base:.2f} s over the baseline)")
    print(f"cold / warm: {cold / warm:.1f}x; load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
