"""``vbench drive make|identify|iterate``: drive files, FRF identification and drive iteration.

The logic lives in pure modules: :mod:`vbench_core.drive` (files, resampling, pre-flight),
:mod:`vbench_core.drive_signals` (sweeps, noise), :mod:`analysis.frf` (H1, inverse) and
:mod:`analysis.drive_iteration` (the update and the stop rule). This module reads arguments,
plays drives (offline through the simulator, or as real ``vbench run --drive`` runs) and writes
the outputs.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from analysis.drive_iteration import Iteration, Settings
from analysis.frf import (
    CHANNELS,
    Record,
    channel_from_sensors,
    channel_name,
    identify,
    load_frf,
    record_from_bag,
    save_frf,
)
from vbench_cli.drive_report import PSD_BAND_HZ, write_report
from vbench_core import drive_signals as sig
from vbench_core.drive import (
    load_drive,
    make_drive,
    read_columns,
    require_drive,
    resample,
    sample_rate,
    write_drive,
)
from vbench_core.envelope import load_envelope
from vbench_core.errors import ConfigError, PreflightError, VbenchError
from vbench_core.eta import fmt_duration, remaining_s
from vbench_core.exitcodes import EXIT_NOT_CONVERGED
from vbench_core.grammar import example, renamed
from vbench_core.playback import played, ramp_samples
from vbench_core.safety import load_limits
from vbench_physics.model import simulate
from vbench_physics.sensors import load_sensors
from vbench_physics.suspension import load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle


def register(sub: Any) -> None:
    """Add the ``drive`` command group."""
    d = sub.add_parser("drive", help="drive files: make, identify the bench, iterate a target")
    dsub = d.add_subparsers(dest="drive_command", required=True, parser_class=type(d))
    mk = dsub.add_parser("make", help="write a sweep or noise drive file (t_s,w_m,w_dot_mps)")
    msub = mk.add_subparsers(dest="make_kind", required=True, parser_class=type(d))
    sw = msub.add_parser(
        "sweep",
        help="log sine sweep, amplitude capped to the actuator",
        epilog=example(
            "vbench drive make sweep --f-start-hz 0.1 --f-stop-hz 20 --velocity-mps 0.06 "
            "--duration-s 40 --fade-s 2 --csv sweep.csv"
        ),
    )
    sw.add_argument("--f-start-hz", type=float, required=True, help="start frequency")
    sw.add_argument("--f-stop-hz", type=float, required=True, help="stop frequency")
    amp = sw.add_mutually_exclusive_group(required=True)
    amp.add_argument("--displacement-m", type=float, help="constant displacement amplitude (m)")
    amp.add_argument("--velocity-mps", type=float, help="constant velocity amplitude (m/s)")
    amp.add_argument("--accel-mps2", type=float, help="constant acceleration amplitude (m/s^2)")
    sw.add_argument("--fade-s", type=float, default=1.0, help="fade in and out")
    no = msub.add_parser(
        "noise",
        help="band-limited noise for identification",
        epilog=example(
            "vbench drive make noise --kind multisine --band-lo-hz 0.2 --band-hi-hz 20 "
            "--rms-m 0.012 --slope 2 --duration-s 120 --seed 1 --csv noise1.csv"
        ),
    )
    no.add_argument(
        "--kind",
        dest="noise_kind",
        choices=("multisine", "pink"),
        default="multisine",
        help="random-phase multisine or pink noise",
    )
    no.add_argument("--band-lo-hz", type=float, required=True, help="band low edge")
    no.add_argument("--band-hi-hz", type=float, required=True, help="band high edge")
    no.add_argument("--rms-m", type=float, required=True, help="displacement RMS (m)")
    no.add_argument(
        "--slope",
        type=float,
        default=0.0,
        help="multisine: displacement PSD ~ f^-slope (0 flat, 2 road-like)",
    )
    no.add_argument("--seed", type=int, default=1, help="noise seed")
    for p in (sw, no):
        p.add_argument("--duration-s", type=float, required=True, help="length of the file")
        p.add_argument("--fs", type=int, default=1000, help="sample rate")
        p.add_argument("--envelope", type=Path, help="envelope YAML (default: shipped)")
        p.add_argument(
            "--csv", type=Path, required=True, metavar="FILE", help="drive file to write"
        )
        renamed(p, "--out", "--csv FILE (--out names a folder in every command)")
        p.set_defaults(func=cmd_make)
    idf = dsub.add_parser(
        "identify",
        help="H1 FRF (with coherence) from noise runs",
        epilog=example(
            "vbench drive identify noise_run1.csv noise_run2.csv --response accel --frf-out frf.npz"
        ),
    )
    idf.add_argument(
        "runs", nargs="+", type=Path, help="bags, or 'vbench simulate --csv' CSVs of drive runs"
    )
    idf.add_argument("--response", required=True, help="accel, deflection or tyre_load")
    idf.add_argument("--seg-s", type=float, default=10.0, help="Welch segment")
    idf.add_argument(
        "--frf-out", type=Path, required=True, metavar="FILE", help="FRF file to write (.npz)"
    )
    renamed(idf, "--out", "--frf-out FILE (--out names a folder in every command)")
    idf.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    idf.set_defaults(func=cmd_identify)
    it = dsub.add_parser(
        "iterate",
        help="find the drive that reproduces a target response",
        epilog=example(
            "vbench drive iterate --target target.csv --frf frf.npz --suspension hp_original "
            "--offline --out iter/"
        ),
    )
    it.add_argument("--target", type=Path, required=True, help="CSV: t_s and one channel")
    it.add_argument("--frf", type=Path, required=True, help="FRF from 'vbench drive identify'")
    it.add_argument("--suspension", required=True, help="shipped name or YAML path")
    it.add_argument(
        "--iterations", type=int, default=6, help="drives to play at most, drive 0 included"
    )
    it.add_argument("--out", type=Path, required=True, help="folder for the outputs (new)")
    it.add_argument("--gain", type=float, default=0.8, help="update gain g in (0, 1]")
    it.add_argument(
        "--first-gain",
        type=float,
        default=0.8,
        help="scale of drive 0, the inverse-FRF drive, in (0, 1]",
    )
    it.add_argument("--goal", type=float, default=0.02, help="relative RMS error to stop at")
    it.add_argument("--band-lo-hz", type=float, default=0.3, help="inverse band low edge")
    it.add_argument("--band-hi-hz", type=float, default=20.0, help="inverse band high edge")
    it.add_argument("--reg", type=float, default=1e-3, help="Tikhonov share of max |H|^2")
    it.add_argument("--offline", action="store_true", help="rehearse with the simulator")
    it.add_argument("--hardware", action="store_true", help="play on the real bench")
    it.add_argument("--seed", type=int, default=1, help="sensor noise seed (simulation)")
    it.add_argument("--fs", type=int, default=1000, help="bench sample rate")
    it.add_argument("--envelope", type=Path, help="envelope YAML (default: shipped)")
    it.add_argument("--safety", type=Path, help="safety limits YAML (default: shipped)")
    it.add_argument("--ramp-in-s", type=float, default=2.0, help="raised-cosine ramp-in")
    it.add_argument("--ramp-out-s", type=float, default=2.0, help="raised-cosine ramp-out")
    it.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    it.set_defaults(func=cmd_iterate)


def _new_file(path: Path) -> None:
    if path.exists():
        raise VbenchError(f"'{path}' exists; refusing to overwrite it")
    if not path.parent.is_dir():
        raise ConfigError(f"directory '{path.parent}' does not exist")


def cmd_make(args: argparse.Namespace) -> int:
    """``vbench drive make sweep|noise``: the file, refused if it fails pre-flight."""
    _new_file(args.csv)
    env = load_envelope(args.envelope)
    if args.make_kind == "sweep":
        asked = {
            "displacement": args.displacement_m,
            "velocity": args.velocity_mps,
            "acceleration": args.accel_mps2,
        }
        q, a = next((q, a) for q, a in asked.items() if a is not None)
        w, wd = sig.log_sweep(
            args.f_start_hz, args.f_stop_hz, args.duration_s, args.fs, a, q, env, args.fade_s
        )
        what = f"log sweep {args.f_start_hz:g}-{args.f_stop_hz:g} Hz, {q} amplitude {a:g}"
    else:
        if args.seed < 0:
            raise ConfigError(f"--seed must be >= 0, got {args.seed}")
        band = (args.band_lo_hz, args.band_hi_hz, args.duration_s, args.fs, args.rms_m, args.seed)
        w, wd = (
            sig.multisine(*band, slope=args.slope)
            if args.noise_kind == "multisine"
            else sig.pink_noise(*band)
        )
        what = f"{args.noise_kind} {args.band_lo_hz:g}-{args.band_hi_hz:g} Hz, RMS {args.rms_m:g} m"
    pre = require_drive(make_drive(w, wd, args.fs, what), env)
    write_drive(args.csv, w, wd, args.fs)
    print(
        f"wrote {args.csv}: {w.size} samples at {args.fs} Hz ({what}); peak stroke "
        f"{pre.peak_stroke_m * 1e3:.1f} mm, velocity {pre.peak_velocity_mps:.3f} m/s"
    )
    return 0


def _csv_record(path: Path, channel: str) -> Any:
    """A ``vbench simulate --csv`` CSV (or any CSV with t_s, w_m and the channel's column)."""
    cols = read_columns(path, "run")
    col = CHANNELS[channel_name(channel)][0]
    for c in ("t_s", "w_m", col):
        if c not in cols:
            raise ConfigError(f"run file '{path}': no column '{c}'")
    fs = sample_rate(cols["t_s"], f"run file '{path}'")
    if abs(fs - round(fs)) > 1e-6 * fs:
        raise ConfigError(f"run file '{path}': sample rate {fs:g} Hz is not an integer")
    return Record(round(fs), cols["w_m"], cols[col], str(path))


def load_records(paths: list[Path], channel: str) -> list[Any]:
    """Records of bags (their run segments) or of simulate CSVs."""
    return [
        _csv_record(p, channel) if p.suffix == ".csv" else record_from_bag(p, channel)[0]
        for p in paths
    ]


def cmd_identify(args: argparse.Namespace) -> int:
    """``vbench drive identify``."""
    _new_file(args.frf_out)
    frf = identify(load_records(args.runs, args.response), channel_name(args.response), args.seg_s)
    save_frf(frf, args.frf_out)
    good = frf.f_hz[frf.coherence > 0.9]
    rep = {
        "frf": str(args.frf_out),
        "channel": frf.channel,
        "unit": frf.unit,
        "fs_hz": frf.fs_hz,
        "n_segments": frf.n_segments,
        "runs": [str(p) for p in args.runs],
        "coherence_above_0.9_hz": [float(good.min()), float(good.max())] if good.size else [],
    }
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        span = rep["coherence_above_0.9_hz"]
        where = f"{span[0]:g}-{span[1]:g} Hz" if span else "nowhere"
        print(
            f"wrote {args.frf_out}: H1 setpoint -> {frf.channel} {frf.unit}, {frf.n_segments} "
            f"segments from {len(args.runs)} run(s); coherence > 0.9 within {where}"
        )
    return 0


def read_target(path: Path, fs_hz: int) -> tuple[str, np.ndarray]:
    """A target file: ``t_s`` and one column named for its channel; resampled to ``fs_hz``.

    Returns:
        ``(channel, samples)``.
    """
    cols = read_columns(path, "target")
    others = [c for c in cols if c != "t_s"]
    if "t_s" not in cols or len(others) != 1:
        raise ConfigError(
            f"target file '{path}': expected t_s and one channel column, got {', '.join(cols)}"
        )
    src = f"target file '{path}'"
    channel = channel_name(others[0])
    fs_file = sample_rate(cols["t_s"], src)
    y = resample(cols[others[0]], fs_file, fs_hz, src)
    if abs(fs_file - fs_hz) > 1e-6 * fs_hz:  # said, never silent
        print(
            f"note: {src} is sampled at {fs_file:g} Hz: resampled to the bench's {fs_hz} Hz "
            f"({y.size} samples)",
            file=sys.stderr,
        )
    if not np.all(np.isfinite(y)):
        raise ConfigError(f"{src}: non-finite values")
    return channel, y


class OfflineBench:
    """The simulator as the bench (``--offline``): a drive's played response, from sensors."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.veh = load_vehicle()
        self.act = load_actuator()
        self.sen = load_sensors()
        self.susp = load_suspension(args.suspension)
        self.susp.bind(self.veh)
        self.args = args

    def play(self, drive: Any, channel: str) -> np.ndarray:
        """The channel over the run segment (the drive's samples)."""
        a = self.args
        w, wd, _ = played(drive, a.ramp_in_s, a.ramp_out_s)
        r = simulate(self.veh, self.susp, w, wd, a.fs, self.act, self.sen, a.seed)
        rd = r.sensors
        y = channel_from_sensors(
            channel,
            rd.accel_mps2[:, 2],
            rd.wire_m,
            rd.rod_m,
            a.fs,
            self.veh.tyre_stiffness_n_per_m,
            self.veh.tyre_damping_n_s_per_m,
        )
        m_in = ramp_samples(a.ramp_in_s, a.fs)
        return y[m_in : m_in + drive.n_samples]


def _ros_play(args: argparse.Namespace, drive_file: Path, k: int, channel: str) -> tuple[Any, str]:
    """One real ``vbench run --drive``; returns (response over the run segment, bag)."""
    bags = args.out / "bags"
    cmd = [
        str(Path(sys.executable).with_name("vbench")),
        "run",
        "--suspension",
        args.suspension,
        "--drive",
        str(drive_file),
        "--out",
        str(bags),
        "--name",
        f"iteration_{k}",
        "--seed",
        str(args.seed),
        "--fs",
        str(args.fs),
        "--ramp-in-s",
        str(args.ramp_in_s),
        "--ramp-out-s",
        str(args.ramp_out_s),
        "--json",
    ]
    if args.envelope:
        cmd += ["--envelope", str(args.envelope)]
    if args.safety:
        cmd += ["--safety", str(args.safety)]
    if args.hardware:
        cmd.append("--hardware")
    r = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
    if r.returncode != 0:
        try:
            s = json.loads(r.stdout)
            tail = f"{s.get('outcome', '?')} ({s.get('outcome_reason', '')})"
        except ValueError:
            tail = (r.stderr.strip().splitlines() or ["no output"])[-1]
        raise VbenchError(f"iteration {k}: vbench run exited {r.returncode}: {tail}")
    bag = bags / f"iteration_{k}"
    return record_from_bag(bag, channel, whole=False)[0].response, str(bag)


def _setup(args: argparse.Namespace) -> tuple[str, np.ndarray, Iteration, Any, Any, Any]:
    """Check ``drive iterate``'s inputs; returns (channel, target, iteration, envelope,
    safety limits, the offline bench or None)."""
    if args.offline and args.hardware:
        raise ConfigError("--offline and --hardware exclude each other")
    if args.seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    channel, target = read_target(args.target, args.fs)
    frf = load_frf(args.frf)
    if frf.channel != channel:
        raise ConfigError(f"the FRF is to {frf.channel}, the target is {channel}")
    settings = Settings(
        args.gain,
        (args.band_lo_hz, args.band_hi_hz),
        args.reg,
        args.iterations,
        args.goal,
        args.first_gain,
    )
    it = Iteration(target, args.fs, frf, settings)
    env = load_envelope(args.envelope)
    limits = load_limits(args.safety)
    bench = OfflineBench(args) if args.offline else None
    return channel, target, it, env, limits, bench


def iteration_line(k: int, error: float, iterations: int, t0: float, now: float) -> str:
    """``iteration k/N: ... error (elapsed, ETA at most ...)``: the ETA is to the last drive
    ``--iterations`` allows, at the pace since ``t0`` (s); the goal may stop it sooner."""
    left = remaining_s((t0, 0), k + 1, iterations, now)
    eta = f", ETA at most {fmt_duration(left)}" if left is not None and k + 1 < iterations else ""
    return (
        f"iteration {k}/{iterations - 1}: relative RMS error {error:.4f} "
        f"({fmt_duration(now - t0)}{eta})"
    )


def _play_all(
    args: argparse.Namespace, it: Iteration, channel: str, env: Any, limits: Any, bench: Any
) -> tuple[list[dict[str, Any]], list[np.ndarray]]:
    """Play, compare and correct until the iteration stops; returns (rows, responses)."""
    rows: list[dict[str, Any]] = []
    responses: list[np.ndarray] = []
    k = 0
    t0 = time.monotonic()
    while True:
        path = write_drive(args.out / f"drive_{k}.csv", it.displacement(k), it.velocity(k), args.fs)
        drive = load_drive(path, args.fs)  # the file, as the road node will read it
        try:
            require_drive(drive, env, args.ramp_in_s, args.ramp_out_s, limits)
        except PreflightError as exc:
            it.stop_reason = f"drive {k} refused: {exc}"
            break
        if bench is not None:
            y, bag = bench.play(drive, channel), ""
        else:
            try:
                y, bag = _ros_play(args, path, k, channel)
            except VbenchError as exc:  # a run that did not complete: stop, keep the best
                it.stop_reason = str(exc)
                break
        responses.append(y)
        more = it.update(y)
        rows.append(
            {"rms_error": it.errors[-1], "drive": str(path), "bag": bag, "sha256": drive.sha256}
        )
        if not args.json:
            line = iteration_line(k, it.errors[-1], args.iterations, t0, time.monotonic())
            print(line, file=sys.stderr)
        if not more:
            break
        k += 1
    return rows, responses


def cmd_iterate(args: argparse.Namespace) -> int:
    """``vbench drive iterate``: play, compare, correct; see analysis.drive_iteration."""
    channel, target, it, env, limits, bench = _setup(args)
    if args.out.exists():
        raise VbenchError(f"'{args.out}' exists; refusing to overwrite it")
    args.out.mkdir(parents=True)
    it.first_drive()
    rows, responses = _play_all(args, it, channel, env, limits, bench)
    if not it.errors:
        raise VbenchError(it.stop_reason)
    best = it.best
    shutil.copyfile(rows[best]["drive"], args.out / "best_drive.csv")
    rep = write_report(args, it, channel, target, responses[best], rows)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print(
            f"{len(rows)} iteration(s); best {best}: relative RMS error "
            f"{rep['final_rms_error']:.4f}; PSD within {rep['psd_max_abs_db']:.2f} dB over "
            f"{PSD_BAND_HZ[0]:g}-{PSD_BAND_HZ[1]:g} Hz; {it.stop_reason}"
        )
        print(f"report: {rep['report']}")
    if not rep["converged"]:  # exit 1 says why, in one line
        print(
            f"goal {args.goal:g} not reached (best {rep['final_rms_error']:.3g}, iteration "
            f"{best}): {it.stop_reason}",
            file=sys.stderr,
        )
    return 0 if rep["converged"] else EXIT_NOT_CONVERGED
