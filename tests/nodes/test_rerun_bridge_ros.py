"""`vbench run --rrd`: the live bridge logs the documented entities at the decimated
rate, with the recorded values, and the recording itself stays complete."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bench_nodes.rerun_bridge import QUANTITIES, TIMELINE
from tests.conftest import REPO, vbench_exe
from vbench_bag.reader import load
from vbench_core import contract

pytestmark = pytest.mark.ros


def _series(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    from rerun.chunk import RrdReader

    out: dict[str, tuple[list, list]] = {}
    for chunk in RrdReader(path).stream():
        if chunk.is_static or TIMELINE not in chunk.timeline_names:
            continue
        b = chunk.to_record_batch()
        t, x = out.setdefault(chunk.entity_path, ([], []))
        t += b.column(TIMELINE).cast("int64").to_pylist()
        names = [n for n in b.schema.names if n.endswith("Scalars:scalars")]
        x += [v[0] for v in b.column(names[0]).to_pylist()]
    return {k: (np.array(t), np.array(x)) for k, (t, x) in out.items()}


def test_live_bridge_logs_decimated_recorded_values(
    ros_env: dict[str, str], tmp_path: Path
) -> None:
    rrd = tmp_path / "live.rrd"
    r = subprocess.run(
        [
            vbench_exe(),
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
            "6",
            "--out",
            str(tmp_path),
            "--name",
            "live",
            "--rrd",
            str(rrd),
            "--json",
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads(r.stdout)
    assert s["clean"] and all(
        v == 10_000 for k, v in s["counts"].items() if k in {t.name for t in contract.TOPICS[:4]}
    )
    series = _series(rrd)
    assert {f"/runs/hp_original/{q}" for q, _ in QUANTITIES} <= set(series)
    bag = load(tmp_path / "live")
    sp = bag.stamps[contract.ACTUATOR_SETPOINT.name]
    pos = bag.fields[contract.ACTUATOR_SETPOINT.name]["position"][:, 0]
    t, x = series["/runs/hp_original/road"]
    assert 0.5 * 1000 <= t.size <= 1000  # every 10th of 10 000 (best effort: may drop)
    assert np.all(t % 10_000_000 == 0)  # on the decimated sample grid
    np.testing.assert_array_equal(x, pos[np.searchsorted(sp - sp[0], t)])  # recorded values
    acc = bag.fields[contract.ACCELEROMETER.name]["accel"][:, 2]
    ta, xa = series["/runs/hp_original/sprung_accel"]
    st = bag.stamps[contract.ACCELEROMETER.name]
    np.testing.assert_array_equal(xa, acc[np.searchsorted(st - sp[0], ta)])
    assert s["rerun_logged"]["road"] == t.size
    again = subprocess.run(
        [
            vbench_exe(),
            "run",
            "--suspension",
            "hp_original",
            "--road",
            "D",
            "--speed-kmh",
            "15",
            "--duration-s",
            "6",
            "--highpass-hz",
            "0.1",
            "--out",
            str(tmp_path),
            "--rrd",
            str(rrd),
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )
    assert again.returncode == 2 and "refusing to overwrite" in again.stderr
