"""The Table 9 indicators of a recorded run, from its bag (sensor readings only)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.bagread import Bag, BagReadError
from analysis.metrics import SETTLE_S, RunMetrics, Window, analysis_window, from_sensors
from bench_nodes import contract


@dataclass(frozen=True)
class RecordedRun:
    """A bag's sensor streams on the sample index of the run, and its metrics."""

    fs_hz: int
    window: Window
    metrics: RunMetrics
    accel_z: np.ndarray
    wire_m: np.ndarray
    rod_m: np.ndarray


def metrics_from_bag(bag: Bag, settle_s: float = SETTLE_S) -> RecordedRun:
    """Indicators over the documented window, k_t and c_t read from the run's own metadata."""
    run = bag.run
    try:
        fs = int(run["fs_hz"])
        m_in, n_run = int(run["ramp_in_samples"]), int(run["run_samples"])
        kt, ct = float(run["tyre_stiffness_n_per_m"]), float(run["tyre_damping_n_s_per_m"])
    except (KeyError, ValueError) as exc:
        raise BagReadError(f"'{bag.path}': run metadata lacks {exc}") from None
    sp = bag.stamps[contract.ACTUATOR_SETPOINT.name]
    if sp.size == 0:
        raise BagReadError(f"'{bag.path}' holds no setpoint")
    t0 = int(sp[0])
    period = 1_000_000_000 // fs
    n = m_in + n_run

    def on_grid(topic: str, values: np.ndarray) -> np.ndarray:
        k = (bag.stamps[topic] - t0) // period
        out = np.full(max(n, int(k.max()) + 1 if k.size else n), np.nan)
        ok = (k >= 0) & (k < out.size)
        out[k[ok]] = values[ok]
        return out

    acc = on_grid(
        contract.ACCELEROMETER.name, bag.fields[contract.ACCELEROMETER.name]["accel"][:, 2]
    )
    disp = bag.fields[contract.DISPLACEMENT.name]["position"]
    wire = on_grid(contract.DISPLACEMENT.name, disp[:, 0])
    rod = on_grid(contract.DISPLACEMENT.name, disp[:, 1])
    win = analysis_window(m_in, n_run, fs, settle_s)
    stop = min(win.stop, int(np.sum(~np.isnan(acc))))
    win = Window(win.start, max(stop, win.start + 1))
    for name, arr in (("accelerometer", acc), ("pull-wire", wire), ("pull-rod", rod)):
        if np.isnan(arr[win.slice]).any():
            raise BagReadError(f"'{bag.path}': {name} samples missing in the analysis window")
    m = from_sensors(acc, wire, rod, fs, kt, ct, win)
    return RecordedRun(fs, win, m, acc, wire, rod)
