"""The checks shared by the tests of the ``vbench`` options (tests/cli/test_options_*.py): the
``vbench`` options that were only tested as library calls, passed on a command line.

Each test passes an option through ``main()`` (in this process, no ROS) and checks what it does
against a number worked out here, independently of the code under test: the ISO 8608 band
integral, a linear system's scaling, an ADC's step, a hand-made FRF's inverse, hand-divided
metrics. Bad values of each give exit 2 and one line on stderr. Records are short (12-60 s, often
at 500 Hz) to keep the file cheap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tests.conftest import REPO, vbench_inprocess

run = vbench_inprocess
GD_C = 256e-6
"""ISO 8608 class C, Gd(n0) in m^3 (Table 2 of the standard: 16e-6 x 4^2, A = 16e-6)."""
N0 = 0.1
"""ISO 8608 reference spatial frequency (cycles/m)."""


def band_variance(gd: float, w: float, n_lo: float, n_hi: float) -> float:
    """The ISO 8608 PSD ``Gd (n / n0)^-w`` integrated over [n_lo, n_hi] by hand (m^2)."""
    return gd * N0**w * (n_lo ** (1 - w) - n_hi ** (1 - w)) / (w - 1)


def ok(r: object) -> None:
    assert r.returncode == 0, r.stderr  # type: ignore[attr-defined]


def one_line_exit_2(r: object, needle: str) -> None:
    """Exit 2, one line on stderr naming the problem, no traceback."""
    err = r.stderr.strip()  # type: ignore[attr-defined]
    assert r.returncode == 2, (r.returncode, err)  # type: ignore[attr-defined]
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert needle in err, err


def csv(path: Path) -> dict[str, np.ndarray]:
    """A CSV with a header line, as named columns (read with numpy, not the code under test)."""
    names = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


REFERENCE = [REPO / "bags" / "reference" / s for s in ("air_spring", "hp_original", "hp_optimised")]
"""The three reference bags of the paper's suspensions."""
ROAD = ["--speed-kmh", "10", "--duration-s", "20", "--seed", "3"]
