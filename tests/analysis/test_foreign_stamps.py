"""Foreign stamps are evidence, not the grid (issue 20, defect 9): the sample grid of
``vbench_core.samplegrid`` against exact stamps, and every command that reads a bag on a good
run with zero, far-future, repeated and decreasing stamps, NaN values and empty arrays mixed
in: each answers in one line (exit 2) or reports them as findings, with no traceback and with
memory bounded by the run's duration times its rate."""

from __future__ import annotations

import json
import subprocess
import tracemalloc
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pytest

from analysis.bag_indicators import bag_metrics
from analysis.compare import summarise
from analysis.recorded import from_bag
from tests.conftest import REPO, vbench_exe
from vbench_bag.cdr import IMU_DOUBLES, IMU_LINEAR_ACCEL, ImuCodec, JointStateCodec, encode_log
from vbench_bag.reader import load
from vbench_bag.writer import BagWriter
from vbench_cli.run import print_summary
from vbench_core import contract, sampletime
from vbench_core.events import Event
from vbench_core.samplegrid import SampleClock, describe, find_origin, place
from vbench_core.sampletime import offset_ns

FS = 1000
RAMP_IN, RUN, RAMP_OUT = 1000, 8000, 1000
N = RAMP_IN + RUN + RAMP_OUT  # 10 s at 1 kHz; window 6-9 s (5 s settle)
T0 = 1_700_000_000_123_456_789  # the road's first stamp: not on a whole millisecond
MS = 1_000_000
FAR_S = 2**31 - 1  # the largest stamp a ROS Time (int32 seconds) can hold, in 2038
SP, FB = contract.ACTUATOR_SETPOINT.name, contract.ACTUATOR_FEEDBACK.name
ACC, DISP = contract.ACCELEROMETER.name, contract.DISPLACEMENT.name
STREAMS = contract.STREAMS  # the four sample streams, setpoint first
Extra = tuple[str, int, tuple[float, ...]]  # (topic, stamp ns, values: () for an empty array)


# --- the grid alone, against exact stamps ---------------------------------------------------


@pytest.mark.parametrize("fs", [1000, 1024, 999, 48_000])
def test_offsets_are_contract_stamps_and_their_nearest_index_is_exact(fs: int) -> None:
    """``offset_ns`` is ``sampletime.stamp_ns`` at any rate (also ones that do not divide 1e9),
    and a stamp 1 ns off the clock still finds its sample; the largest and smallest ROS stamps
    do not overflow."""
    k = np.unique([0, 1, 2, 3, 999, fs - 1, fs, 12_345_677, 3 * fs + 7])
    want = np.array([sampletime.stamp_ns(T0, int(i), fs) for i in k])
    got = T0 + offset_ns(k, fs)
    assert np.array_equal(got, want)
    clock = SampleClock(T0, fs, int(k.max()) + 1)
    for jitter in (0, 1, -1):
        p = place(want + jitter, clock, own=False)
        assert np.array_equal(p.k, k) and not p.counts, (jitter, p.counts)
    extreme = np.array([-(2**31) * 10**9, FAR_S * 10**9 + 999_999_999, 0])
    p = place(extreme, clock, own=True)
    assert p.counts == {"outside": 3} and np.all(p.k == -1)


def test_origin_is_the_roads_own_first_stamp_not_the_smallest() -> None:
    """Zero, far-future, off-clock and decreasing stamps around and inside the road's own do
    not move the origin; the road's setpoints are placed, each of the others is counted once."""
    n = 2000
    own = T0 + offset_ns(np.arange(n), FS)
    foreign = np.concatenate(
        [
            np.zeros(50, dtype=np.int64),  # unset stamps
            np.full(3, FAR_S * 10**9),  # far future
            T0 + 500 * MS + 12_345 - np.arange(40) * 7 * MS,  # decreasing, off the clock
            T0 - 3 * MS + np.arange(5) * 333,  # off the clock, just before the road
        ]
    )
    stamps = np.concatenate([foreign, own])
    assert find_origin(stamps, FS, n) == T0
    p = place(stamps, SampleClock(T0, FS, n), own=True)
    assert np.array_equal(p.k[foreign.size :], np.arange(n))
    assert np.all(p.k[: foreign.size] == -1)
    assert p.counts == {"outside": 50 + 3 + 5, "off_clock": 40}


def test_a_repeated_stamp_places_none_of_its_messages() -> None:
    """Two messages on one sample: which is the run's own cannot be told; both are left off,
    counted as duplicates, and the sample is missing."""
    own = T0 + offset_ns(np.arange(100), FS)
    stamps = np.concatenate([own, own[[10, 10, 20]]])
    p = place(stamps, SampleClock(T0, FS, 100), own=True)
    assert p.counts == {"duplicate": 5}
    assert not p.present[10] and not p.present[20] and p.present.sum() == 98


def test_a_bench_stream_keeps_its_own_phase_and_its_samples_around_the_run() -> None:
    """A bench clock 0.4 periods after the road's (a driver with its own phase): its samples
    are placed on the nearest sample; those before and after the run (a free-running bench) are
    neither placed nor counted; a sample 10 min away, or off the stream's phase, is counted."""
    n = 1000
    k = np.arange(-300, n + 300)
    bench = T0 + offset_ns(k, FS) + 400_000
    stray = np.array([T0 - 600 * 10**9, T0 + 100 * MS + 123])
    p = place(np.concatenate([bench, stray]), SampleClock(T0, FS, n), own=False)
    inside = (k >= 0) & (k < n)
    assert np.array_equal(p.k[: k.size][inside], k[inside])
    assert np.array_equal(p.around[: k.size], ~inside)
    assert p.counts == {"outside": 1, "off_clock": 1}


def test_the_stamp_to_index_logic_has_one_home() -> None:
    """No analysis module divides stamps by a sample period itself: they use samplegrid."""
    import re

    pattern = re.compile(r"//\s*period|\.stamps\[[^\]]*\]\s*-")
    files = [
        REPO / "bench_nodes/vbench_core/indicators.py",
        *sorted((REPO / "analysis").glob("*.py")),
        REPO / "bench_nodes/vbench_cli/run.py",
    ]
    assert [str(f) for f in files if pattern.search(f.read_text())] == []


# --- bags: a good run with foreign and bad messages mixed in --------------------------------


def write_bag(
    folder: Path,
    extra: Sequence[Extra] = (),
    edit: Callable | None = None,
    info_changes: dict[str, str] | None = None,
    events: Sequence[Event] = (),
) -> Path:
    """A good 10 s run (the road a random walk, the sprung acceleration its second difference
    delayed 3 samples, pull-wire and pull-rod sines on offsets) plus ``extra`` messages written
    after the run's own; ``edit(topic, k, values)`` may change the run's own values, and
    ``info_changes`` its run metadata; ``events`` go on the event log (its channel only then),
    each logged at its stamp (at the first sample's, if before it)."""
    rng = np.random.default_rng(1)
    w = np.cumsum(rng.normal(0.0, 2e-5, N))
    acc = np.zeros(N)
    acc[4:] = np.diff(w, 2)[:-2] * FS**2
    t = np.arange(N) / FS
    wire = 0.1 + 5e-3 * np.sin(2 * np.pi * 2.0 * t)
    rod = 0.05 + 1e-3 * np.sin(2 * np.pi * 10.0 * t)
    info = {
        "suspension": "hp_original",
        "road": "white noise",
        "seed": "1",
        "speed_kmh": "15.0",
        "fs_hz": str(FS),
        "ramp_in_samples": str(RAMP_IN),
        "run_samples": str(RUN),
        "ramp_out_samples": str(RAMP_OUT),
        "tyre_stiffness_n_per_m": "200000.0",
        "tyre_damping_n_s_per_m": "50.0",
        "start_ns": str(T0 - 2 * 10**9),
        "suspension_yaml": "name: hp_original\ntype: test\n",
        **(info_changes or {}),
    }
    codecs = {
        SP: lambda n: JointStateCodec(contract.FRAME_ACTUATOR, ["actuator"], n, n, 0),
        FB: lambda n: JointStateCodec(contract.FRAME_ACTUATOR, ["actuator"], n, n, n),
        DISP: lambda n: JointStateCodec(contract.FRAME_BENCH, ["suspension", "tyre"], n, 0, 2),
    }
    imu = ImuCodec(contract.FRAME_SPRUNG_MASS)

    def encode(topic: str, stamp: int, values: tuple[float, ...]) -> bytes:
        sec, nsec = divmod(stamp, 10**9)
        if topic == ACC:
            d = [0.0] * IMU_DOUBLES
            d[IMU_LINEAR_ACCEL + 2] = values[0] if values else float("nan")
            return imu.encode(sec, nsec, d)
        c = codecs[topic](len(values))
        if topic == DISP:
            return c.encode(sec, nsec, values, (), (0.0, 0.0))
        return c.encode(sec, nsec, values, [0.0] * len(values), [0.0] * c.counts[2])

    own = {
        SP: lambda k: (w[k],),
        FB: lambda k: (w[k],),
        ACC: lambda k: (acc[k],),
        DISP: lambda k: (wire[k], rod[k]),
    }
    bw = BagWriter(folder, (*STREAMS, contract.EVENTS) if events else STREAMS, info)
    for e in events:
        data = encode_log(e.stamp_ns, e.level, e.who, e.text)
        bw.write(contract.EVENTS.name, data, max(e.stamp_ns, T0), max(e.stamp_ns, T0))
    for k in range(N):
        ns = sampletime.stamp_ns(T0, k, FS)
        for topic, values in own.items():
            v = values(k)
            v = edit(topic, k, v) if edit is not None else v
            bw.write(topic, encode(topic, ns, v), ns, ns)
    log = sampletime.stamp_ns(T0, N, FS)
    for topic, stamp, values in extra:
        bw.write(topic, encode(topic, stamp, values), log, log)
    bw.close({"outcome": "incomplete"})
    return folder


def _nan_at(topic: str, ks: set[int]) -> Callable:
    def edit(t: str, k: int, v: tuple[float, ...]) -> tuple[float, ...]:
        return tuple(float("nan") for _ in v) if t == topic and k in ks else v

    return edit


def _empty_at(topic: str, ks: set[int]) -> Callable:
    def edit(t: str, k: int, v: tuple[float, ...]) -> tuple[float, ...]:
        return () if t == topic and k in ks else v

    return edit


def _on(k: int) -> int:
    return sampletime.stamp_ns(T0, k, FS)


ZEROS: list[Extra] = [(SP, 0, (0.0,))] * 300  # the rogue publisher of defect 9: unset stamps
# (case, extra messages, edit of the run's own, expected findings or the refusal's words)
CASES: dict[str, tuple[list[Extra], Callable | None, dict | str]] = {
    "zero": (ZEROS, None, {SP: {"outside": 300}}),
    "zero_and_far_future": (
        [
            *ZEROS,
            (SP, FAR_S * 10**9, (0.0,)),
            (ACC, 0, (0.0,)),
            (ACC, FAR_S * 10**9, (1.0,)),
            (DISP, 0, (0.1, 0.05)),
            (FB, FAR_S * 10**9 + 999_999_999, (0.0,)),
        ],
        None,
        {SP: {"outside": 301}, ACC: {"outside": 2}, DISP: {"outside": 1}, FB: {"outside": 1}},
    ),
    "repeated": (
        [(SP, T0 + 3 * MS + 77, (0.0,))] * 100 + [(SP, _on(200), (0.0,))] * 20,
        None,
        {SP: {"off_clock": 100, "duplicate": 21}},
    ),
    "decreasing": (
        [(SP, T0 + 7 * 10**9 + 123 - j * 10 * MS, (0.001,)) for j in range(300)]
        + [(ACC, T0 + 8_500 * MS + 123_457 - j * 333_333, (5.0,)) for j in range(50)],
        None,
        {SP: {"off_clock": 300}, ACC: {"off_clock": 50}},
    ),
    "decreasing_on_the_clock": (
        [(SP, _on(7500 - j), (0.0,)) for j in range(100)],
        None,
        "setpoint samples missing in the analysis window (100 of 3000; "
        f"{SP} 200 on a sample another message has)",
    ),
    "empty_foreign": (
        [(SP, 0, ())] * 20 + [(DISP, 0, ())] * 5 + [(FB, T0 + 1000, ())],
        None,
        {SP: {"outside": 20}, DISP: {"outside": 5}, FB: {"off_clock": 1}},
    ),
    "nan_in_the_ramp_out": ([], _nan_at(DISP, {9500, 9501}), {DISP: {"nonfinite": 2}}),
    "nan_in_the_window": (
        [],
        _nan_at(ACC, {7000, 7001, 7002}),
        f"{ACC}: 3 accelerometer samples NaN or empty in the analysis window",
    ),
    "nan_setpoint_in_the_window": (
        [],
        _nan_at(SP, {6500}),
        f"{SP}: 1 setpoint samples NaN or empty",
    ),
    "empty_in_the_window": (
        [],
        _empty_at(DISP, {6100}),
        f"{DISP}: 1 pull-wire samples NaN or empty",
    ),
    "all_empty": (
        [],
        _empty_at(DISP, set(range(N))),
        f"{DISP}: 3000 pull-wire samples NaN or empty",
    ),
    "mixed": (
        [
            *ZEROS,
            (SP, FAR_S * 10**9, (0.0,)),
            (SP, T0 + 3 * MS + 77, (0.0,)),
            (ACC, 5, (0.0,)),
            (DISP, FAR_S * 10**9, ()),
        ],
        _nan_at(FB, {10}),
        {
            SP: {"outside": 301, "off_clock": 1},
            ACC: {"outside": 1},
            DISP: {"outside": 1},
            FB: {"nonfinite": 1},
        },
    ),
}


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("foreign")
    out = {"clean": write_bag(root / "clean")}
    for name, (extra, edit, _) in CASES.items():
        out[name] = write_bag(root / name, extra, edit)
    return out


def own(stderr: str) -> str:
    """stderr without compare's warnings on the analysis window (these runs have 3 s of it, on
    purpose: short bags) and the road's waviness (a random walk), which other tests cover."""
    skip = ("the analysis window is", "the played road fits waviness")
    return "".join(ln for ln in stderr.splitlines(keepends=True) if not any(k in ln for k in skip))


def vbench(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [vbench_exe(), *args], capture_output=True, text=True, cwd=REPO, timeout=300
    )


@pytest.fixture(scope="module")
def clean(bags: dict[str, Path]) -> dict:
    r = vbench("compare", str(bags["clean"]), "--json")
    assert r.returncode == 0 and own(r.stderr) == "", r.stderr
    return json.loads(r.stdout)["runs"][0]


@pytest.mark.parametrize("case", list(CASES))
def test_compare_answers_in_one_line_or_reports_the_findings(
    bags: dict[str, Path], clean: dict, case: str
) -> None:
    """Foreign messages only: exit 0, one warning line naming them, the table on stdout, and
    every figure exactly the clean run's (the evidence did not move the grid). Bad values in
    what the analysis uses: one line naming the topic and the count, exit 2."""
    _, _, want = CASES[case]
    bag = str(bags[case])
    text, js = vbench("compare", bag), vbench("compare", bag, "--json")
    for r in (text, js):
        assert "Traceback" not in r.stderr, r.stderr
        assert len(own(r.stderr).strip().splitlines()) == 1, r.stderr
    if isinstance(want, str):
        assert text.returncode == js.returncode == 2 and text.stdout == js.stdout == ""
        assert want in text.stderr and text.stderr.startswith("vbench: "), text.stderr
        return
    assert text.returncode == js.returncode == 0, text.stderr
    run = json.loads(js.stdout)["runs"][0]
    assert run["findings"] == want
    line = f"warning: '{bag}': not used: {describe(run['findings'])}\n"
    assert own(text.stderr) == own(js.stderr) == line and text.stdout.startswith("metric")
    values = {k: v for k, v in run.items() if isinstance(v, float)}
    assert all(np.isfinite(v) for v in values.values()), values
    assert values == {k: v for k, v in clean.items() if isinstance(v, float)}


@pytest.mark.parametrize("case", ["zero_and_far_future", "mixed", "nan_in_the_window"])
def test_view_answers_in_one_line_and_plots_only_the_runs_own_samples(
    bags: dict[str, Path], tmp_path: Path, case: str
) -> None:
    """``vbench view --save``: the .rrd's time series hold the run's own samples only (no
    point 54 years before the run), the info page names what was left off; or one line."""
    from tests.analysis.test_rerun_view import read_rrd

    out = tmp_path / "x.rrd"
    r = vbench("view", str(bags[case]), "--rrd", str(out))
    assert "Traceback" not in r.stderr, r.stderr
    _, _, want = CASES[case]
    if isinstance(want, str):
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and want in r.stderr
        return
    assert r.returncode == 0, r.stderr
    _, times, _, _ = read_rrd(out)
    for leaf in ("road", "sprung_accel", "deflection", "tyre_load"):
        t = np.array(times[f"/runs/hp_original/{leaf}"])
        assert t.size == N and t.min() == 0 and t.max() == offset_ns(np.array([N - 1]), FS)[0]
    from rerun.chunk import RrdReader

    pages = [
        c.to_record_batch().to_pylist()
        for c in RrdReader(out).stream()
        if c.entity_path == "/info/hp_original"
    ]
    assert describe(from_bag(load(bags[case])).findings) in str(pages)


@pytest.mark.parametrize("case", ["zero_and_far_future", "nan_in_the_window", "all_empty"])
def test_the_run_summary_reports_findings_or_one_line(
    bags: dict[str, Path], capsys: pytest.CaptureFixture[str], case: str
) -> None:
    """``vbench run``'s summary of such a bag: the metrics with a warning line naming what was
    left off the grid, or ``no metrics`` with the one-line reason."""
    s = {
        "bag": str(bags[case]),
        "outcome": "incomplete",
        "outcome_reason": "tripped",
        "wall_s": 1.0,
        "road_wall_s": 1.0,
        "speedup": 1.0,
        **bag_metrics(bags[case]),
    }
    print_summary(s)
    out = capsys.readouterr().out
    _, _, want = CASES[case]
    if isinstance(want, str):
        assert want in s["metrics_error"] and "rms_accel_mps2" not in s
        assert out.count(want) == 1 and f"no metrics: '{load(bags[case]).path}': " in out
        return
    assert s["findings"] == want and np.isfinite(s["rms_accel_mps2"])
    assert f"warning: not used in the metrics: {describe(s['findings'])}\n" in out
    json.dumps(s)  # `vbench run --json` prints it


def test_memory_is_bounded_by_the_runs_duration_times_its_rate(bags: dict[str, Path]) -> None:
    """A stamp at 0 and one in 2038 beside the run's own: the analysis allocates what it does
    for the clean run (before the change: a grid from 0 to 1.7e18 ns, 13 TiB, a MemoryError),
    within a small multiple of the grid's n * 8 bytes."""
    peaks = {}
    for case in ("clean", "zero_and_far_future"):
        bag = load(bags[case])
        tracemalloc.start()
        try:
            from_bag(bag)
            summarise(bags[case])
            peaks[case] = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    assert peaks["zero_and_far_future"] <= 1.1 * peaks["clean"] + 64 * 1024, peaks
    bag = load(bags["zero_and_far_future"])
    tracemalloc.start()
    try:
        from_bag(bag)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 40 * N * 8, peak
