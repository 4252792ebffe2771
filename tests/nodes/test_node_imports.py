"""Each node imports what it runs: the per-run start cost of every process of a run.

scipy.signal was most of the supervisor's and the simulated bench's start (1.0 and 1.4 s of
CPU of 1.5 and 2.4, ``/usr/bin/time``), through modules whose one function that needs it
neither node calls.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = ("scipy.signal", "scipy.optimize", "scipy.stats", "vbench_core.road")


@pytest.mark.parametrize("module", ["bench_nodes.supervisor", "sim_nodes.bench_node"])
def test_a_node_that_plays_no_road_does_not_import_scipy_signal(module: str) -> None:
    code = f"import sys\nimport {module}\nprint(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip().splitlines()[-1] == "[]", r.stdout


def test_the_tyre_load_still_filters_the_rod_rate() -> None:
    """The filter, imported where it is used, gives the closed form on a linear ramp: a
    zero-phase low-pass passes a constant rate unchanged (away from the ends)."""
    import numpy as np

    from vbench_core.indicators import tyre_load_from_rod

    fs, k_t, c_t = 1000.0, 2.0e5, 1.5e3
    t = np.arange(4000) / fs
    rod = 0.05 + 0.01 * t  # extension grows at 10 mm/s: compression falls at 10 mm/s
    f = tyre_load_from_rod(rod, fs, k_t, c_t)
    comp = -(rod - rod.mean())
    mid = slice(1000, 3000)
    np.testing.assert_allclose(f[mid], k_t * comp[mid] + c_t * -0.01, rtol=0, atol=1e-6)
