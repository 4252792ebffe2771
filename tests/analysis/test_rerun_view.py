"""``vbench view``: the .rrd it writes, its spectra against closed forms, and its errors."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import freqz, lfilter

from analysis import rerun_view
from tests.conftest import REPO, vbench_exe
from vbench_bag.cdr import IMU_DOUBLES, IMU_LINEAR_ACCEL, ImuCodec, JointStateCodec
from vbench_bag.reader import load
from vbench_bag.writer import BagWriter
from vbench_core import contract

FS = 1000
RAMP_IN, RUN, RAMP_OUT = 1000, 8000, 1000
N = RAMP_IN + RUN + RAMP_OUT  # 10 s at 1 kHz
ROAD_STEP_M = 2e-5  # road: a random walk (PSD ~ 1/f², like an ISO road at constant speed)
STREAMS = contract.STREAMS  # the four sample streams, setpoint first
# (suspension, seed, FIR taps from road to sprung acceleration): a 3-sample delay, and
# 0.5 + 0.25 z^-10 whose gain falls from 0.75 at 0 Hz to 0.49 at 30 Hz
RUNS = (
    ("air_spring", 1, (0.0, 0.0, 0.0, 1.0)),
    ("hp_original", 2, (0.5, *([0.0] * 9), 0.25)),
)


def write_bag(
    folder: Path, suspension: str, seed: int, taps: tuple[float, ...], t0_ns: int
) -> None:
    """A 10 s bag whose sprung acceleration is the road's through the FIR ``taps``.

    Road w: a random walk of steps with sigma ``ROAD_STEP_M``; its acceleration: the second
    difference times fs²; feedback = setpoint; pull-wire: 0.1 m offset plus a 2 Hz sine of
    5 mm; pull-rod: 0.05 m offset plus a 10 Hz sine of 1 mm.
    """
    rng = np.random.default_rng(seed)
    w = np.cumsum(rng.normal(0.0, ROAD_STEP_M, N))
    acc = np.zeros(N)
    acc[1:-1] = lfilter(taps, 1.0, np.diff(w, 2) * FS**2)
    t = np.arange(N) / FS
    wire = 0.1 + 5e-3 * np.sin(2 * np.pi * 2.0 * t)
    rod = 0.05 + 1e-3 * np.sin(2 * np.pi * 10.0 * t)
    info = {
        "suspension": suspension,
        "road": "white noise",
        "seed": str(seed),
        "speed_kmh": "15.0",
        "fs_hz": str(FS),
        "ramp_in_samples": str(RAMP_IN),
        "run_samples": str(RUN),
        "ramp_out_samples": str(RAMP_OUT),
        "tyre_stiffness_n_per_m": "200000.0",
        "tyre_damping_n_s_per_m": "50.0",
        "suspension_yaml": f"name: {suspension}\ntype: test\n",
    }
    sp = JointStateCodec(contract.FRAME_ACTUATOR, ["actuator"], 1, 1, 0)
    fb = JointStateCodec(contract.FRAME_ACTUATOR, ["actuator"], 1, 1, 1)
    ds = JointStateCodec(contract.FRAME_BENCH, ["suspension", "tyre"], 2, 0, 2)
    imu = ImuCodec(contract.FRAME_SPRUNG_MASS)
    doubles = [0.0] * IMU_DOUBLES
    bw = BagWriter(folder, STREAMS, info)
    for k in range(N):
        ns = t0_ns + k * 1_000_000
        sec, nsec = divmod(ns, 1_000_000_000)
        doubles[IMU_LINEAR_ACCEL + 2] = acc[k]
        for topic, data in (
            (contract.ACTUATOR_SETPOINT, sp.encode(sec, nsec, [w[k]], [0.0])),
            (contract.ACTUATOR_FEEDBACK, fb.encode(sec, nsec, [w[k]], [0.0], [0.0])),
            (contract.ACCELEROMETER, imu.encode(sec, nsec, doubles)),
            (contract.DISPLACEMENT, ds.encode(sec, nsec, [wire[k], rod[k]], [], [0.0, 0.0])),
        ):
            bw.write(topic.name, data, ns, ns)
    bw.close({"outcome": "completed"})


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two bags, different suspensions, recorded an hour apart."""
    root = tmp_path_factory.mktemp("bags")
    out = []
    for i, (susp, seed, taps) in enumerate(RUNS):
        folder = root / f"{susp}_{seed}"
        write_bag(folder, susp, seed, taps, 1_700_000_000_000_000_000 + i * 3_600_000_000_000)
        out.append(folder)
    return out


def vbench(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [vbench_exe(), *args], capture_output=True, text=True, cwd=REPO, env=env, timeout=300
    )


def read_rrd(path: Path) -> tuple[dict[str, int], dict[str, list[int]], set[str], int]:
    """Rows per temporal entity, its sample_time values (ns), static entities, blueprints."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    rows: dict[str, int] = defaultdict(int)
    times: dict[str, list[int]] = defaultdict(list)
    static: set[str] = set()
    for chunk in reader.stream():
        if chunk.is_static:
            static.add(chunk.entity_path)
        elif rerun_view.TIMELINE in chunk.timeline_names:
            rows[chunk.entity_path] += chunk.num_rows
            col = chunk.to_record_batch().column(rerun_view.TIMELINE)
            times[chunk.entity_path] += col.cast("int64").to_pylist()
    return rows, times, static, len(reader.blueprints())


@pytest.mark.parametrize("decimate", [1, 3])
def test_view_save_writes_the_documented_entities(
    bags: list[Path], tmp_path: Path, decimate: int
) -> None:
    out = tmp_path / "view.rrd"
    args = ["view", *map(str, bags), "--rrd", str(out)]
    r = vbench(*args, *(["--decimate", str(decimate)] if decimate != 1 else []))
    assert r.returncode == 0, r.stderr
    rows, times, static, n_blueprints = read_rrd(out)
    assert n_blueprints == 1
    expected = math.ceil(N / decimate)
    for susp, _, _ in RUNS:
        for leaf, _ in rerun_view.QUANTITIES:
            path = f"/runs/{susp}/{leaf}"
            assert rows[path] == expected, path
            t = np.array(sorted(times[path]))
            # seconds from the run's first sample, so the runs overlay
            assert t[0] == 0 and t[-1] == (N - 1) // decimate * decimate * 1_000_000
            assert path in static  # its SeriesLines (name, colour)
        for leaf, _ in rerun_view.SPECTRA:
            assert f"/runs/{susp}/{leaf}" in static
        assert f"/info/{susp}" in static
    assert "/comparison" in static


def test_spectra_match_closed_forms(bags: list[Path]) -> None:
    for bag_path, (susp, _, taps) in zip(bags, RUNS, strict=True):
        rv = rerun_view.prepare(load(bag_path), susp)
        # the transmissibility is the gain of the FIR from road to sprung acceleration (within
        # 3 %: the FIR's memory spans the edges of the 1024-sample Welch segments)
        tr = rv.spectra["transmissibility"]
        _, h = freqz(taps, 1.0, worN=tr.freq_hz, fs=FS)
        np.testing.assert_allclose(tr.value, np.abs(h), rtol=0.03)
        # coherence 1: every bin of the band is kept
        np.testing.assert_array_equal(tr.freq_hz, rv.spectra["psd/road"].freq_hz)
        assert tr.freq_hz[0] > 0 and tr.freq_hz[-1] <= rerun_view.SPECTRUM_MAX_HZ
        # the deflection is the pull-wire minus its window mean: a 5 mm sine over whole periods
        t_ns, defl = rv.series["deflection"]
        k = t_ns // 1_000_000
        inside = (k >= rv.window.start) & (k < rv.window.stop)
        assert abs(np.mean(defl[inside])) < 1e-12
        assert np.max(np.abs(defl)) == pytest.approx(5e-3, rel=1e-3)
        assert rv.metrics.rms_deflection_m == pytest.approx(5e-3 / math.sqrt(2), rel=1e-3)
        # over the window, the RMS of each plotted series is its indicator
        assert np.sqrt(np.mean(defl[inside] ** 2)) == pytest.approx(rv.metrics.rms_deflection_m)
        _, tyre = rv.series["tyre_load"]
        assert np.sqrt(np.mean(tyre[inside] ** 2)) == pytest.approx(
            rv.metrics.rms_tire_load_n, rel=1e-3
        )
        t_ns, acc = rv.series["sprung_accel"]
        k = t_ns // 1_000_000
        acc_w = acc[(k >= rv.window.start) & (k < rv.window.stop)]
        assert np.std(acc_w) == pytest.approx(rv.metrics.rms_accel_mps2)


def test_transmissibility_drops_incoherent_bins() -> None:
    rng = np.random.default_rng(3)
    road = np.cumsum(rng.normal(0.0, ROAD_STEP_M, 3000))
    unrelated = rng.normal(0.0, 1.0, 3000)
    kept = rerun_view.transmissibility(road, unrelated, FS).freq_hz.size
    assert kept < rerun_view.psd(road, FS).freq_hz.size / 4


def test_psd_of_a_sine_holds_its_power() -> None:
    # Parseval: a sine of amplitude A has power A²/2, all of it in the bins around its frequency
    t = np.arange(3000) / FS
    p = rerun_view.psd(0.2 * np.sin(2 * np.pi * 5.0 * t), FS)
    df = p.freq_hz[1] - p.freq_hz[0]
    assert np.sum(p.value) * df == pytest.approx(0.2**2 / 2, rel=0.02)
    assert p.freq_hz[np.argmax(p.value)] == pytest.approx(5.0, abs=df)


def test_comparison_lists_each_run(bags: list[Path]) -> None:
    runs = [rerun_view.prepare(load(p), s) for p, (s, _, _) in zip(bags, RUNS, strict=True)]
    md = rerun_view.comparison_markdown(runs).splitlines()
    rows = [ln for ln in md if ln.startswith(("| air_spring ", "| hp_original "))]
    assert len(rows) == 4  # an indicator row and a description row per run
    defl_mm = 5.0 / math.sqrt(2)
    assert all(f"| {defl_mm:.3f} |" in ln for ln in rows[:2])
    assert all("| white noise | 15.0 |" in ln and "| 6–9 |" in ln for ln in rows[2:])


def test_duplicate_names_take_the_seed(bags: list[Path]) -> None:
    a, b = load(bags[0]), load(bags[1])
    assert rerun_view.run_names([a, b]) == ["air_spring", "hp_original"]
    assert rerun_view.run_names([a, a]) == ["air_spring_seed1", "air_spring_seed1_2"]
    assert rerun_view.run_names([a, b], "seed") == ["1", "2"]
    assert rerun_view.run_names([a, b], "bag") == ["air_spring_1", "hp_original_2"]


@pytest.mark.parametrize("kind", ["missing", "empty"])
def test_bad_bag_is_one_line_exit_2(tmp_path: Path, kind: str) -> None:
    bag = tmp_path / "x.mcap"
    if kind == "empty":
        bag.write_bytes(b"")
    r = vbench("view", str(bag), "--rrd", str(tmp_path / "out.rrd"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vbench: error:"), r.stderr
    assert str(bag) in lines[0]
    assert not (tmp_path / "out.rrd").exists()


def test_no_display_is_one_line_exit_2(bags: list[Path]) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = vbench("view", str(bags[0]), env=env)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "display" in lines[0] and "--rrd" in lines[0], r.stderr


def test_viewer_that_cannot_open_a_window_is_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    import socket

    with socket.socket() as s:  # a free port, so that no running viewer is reused
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setenv("DISPLAY", ":251")  # no X server there
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    exe = rerun_view.viewer_executable()
    with pytest.raises(rerun_view.ViewerError, match="exited at start"):
        rerun_view.spawn_viewer(exe, port)


def _listening(port: int) -> set[str]:
    """Local addresses in LISTEN state on ``port``, from /proc/net/tcp (IPv4) and tcp6."""
    import ipaddress

    out = set()
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            local, state = row.split()[1], row.split()[3]
            addr, _, p = local.partition(":")
            if state != "0A" or int(p, 16) != port:
                continue
            raw = bytes.fromhex(addr)
            # the kernel prints each 32-bit word in host (little-endian) order
            fixed = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
            out.add(
                str(ipaddress.ip_address(fixed))
                if width == 8
                else str(ipaddress.IPv6Address(fixed))
            )
    return out


def test_the_viewer_listens_on_localhost_only_unless_asked() -> None:
    import socket

    exe = str(Path(sys.executable).parent / "rerun")
    for bind, want in (("127.0.0.1", {"127.0.0.1"}), ("0.0.0.0", {"0.0.0.0"})):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        proc = rerun_view.spawn_viewer(exe, port, bind=bind, headless=True)
        try:
            assert proc is not None
            assert _listening(port) == want
        finally:
            if proc is not None:  # its own session: the wrapper and the viewer it runs
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)
    assert rerun_view.VIEWER_BIND == "127.0.0.1"  # what `vbench run --rerun` and `view` use


def test_a_lean_load_views_the_same_run() -> None:
    """`view` loads only the fields it reads (FIELDS_READ) and drops each stream once its
    series is made: the same series and spectra, bit for bit, as from the whole bag kept."""
    from analysis.recorded import FIELDS_READ

    path = REPO / "bags" / "reference" / "hp_original"
    whole, lean = (
        rerun_view.prepare(load(path), "a"),
        rerun_view.prepare(load(path, FIELDS_READ), "a", consume=True),
    )
    assert lean.metrics == whole.metrics and lean.findings == whole.findings
    assert lean.series.keys() == whole.series.keys()
    for leaf, (t, v) in whole.series.items():
        np.testing.assert_array_equal(lean.series[leaf][0], t)
        np.testing.assert_array_equal(lean.series[leaf][1], v)
    for leaf, s in whole.spectra.items():
        np.testing.assert_array_equal(lean.spectra[leaf].freq_hz, s.freq_hz)
        np.testing.assert_array_equal(lean.spectra[leaf].value, s.value)
