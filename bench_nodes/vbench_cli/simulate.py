"""``vbench simulate``: the simulated bench's physics core, with no ROS."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from vbench_cli.road import add_road_args, refuse_road_with_drive, spec_from_args
from vbench_core import envelope
from vbench_core.drive import check_drive, load_drive, require_drive
from vbench_core.errors import ConfigError, VbenchError
from vbench_core.grammar import example, renamed
from vbench_core.indicators import analysis_window, from_sensors, from_states, spring_tyre_load
from vbench_core.playback import played, ramp_samples
from vbench_core.road import generate
from vbench_physics import limits
from vbench_physics.model import simulate
from vbench_physics.sensors import load_sensors
from vbench_physics.suspension import load_suspension
from vbench_physics.vehicle import Vehicle, load_actuator, load_vehicle


def register(sub: Any) -> None:
    """Add the ``simulate`` command."""
    p = sub.add_parser(
        "simulate",
        help="run the simulated bench offline (no ROS)",
        epilog=example(
            "vbench simulate --suspension hp_original --road D --speed-kmh 15 --duration-s 200 "
            "--highpass-hz 0.1 --csv run.csv"
        ),
    )
    p.add_argument("--suspension", required=True, help="shipped name or YAML path")
    p.add_argument("--vehicle", type=Path, help="vehicle YAML (default: Table 1)")
    p.add_argument(
        "--sprung-mass-kg",
        metavar="KG|empty",
        help="the sprung mass (kg) instead of the vehicle's, or 'empty' for its "
        "empty_sprung_mass_kg (the empty tank, 1650 kg shipped)",
    )
    p.add_argument(
        "--actuator",
        choices=("servo", "ideal"),
        help="actuator model override (default: the actuator YAML's)",
    )
    p.add_argument("--actuator-config", type=Path, help="actuator YAML (default: shipped)")
    p.add_argument("--sensors", type=Path, help="sensors YAML (default: shipped)")
    p.add_argument(
        "--settle-s",
        type=float,
        default=5.0,
        help="time after the ramp-in left out of the analysis window",
    )
    p.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    p.add_argument("--csv", type=Path, metavar="FILE", help="write the time histories as CSV")
    renamed(p, "--out", "--csv FILE (--out names a folder in every command)")
    p.add_argument("--drive", type=Path, help="play this drive file instead of a road")
    add_road_args(p, required=False)
    p.set_defaults(func=cmd_simulate)


def with_sprung_mass(veh: Vehicle, given: str | None) -> Vehicle:
    """The vehicle with ``--sprung-mass-kg`` applied: a number (kg) or ``empty``."""
    if given is None:
        return veh
    if given == "empty":
        if veh.empty_sprung_mass_kg is None:
            raise ConfigError(
                "--sprung-mass-kg empty: the vehicle file has no empty_sprung_mass_kg"
            )
        return veh.carrying(veh.empty_sprung_mass_kg)
    try:
        m = float(given)
    except ValueError:
        m = math.nan
    if not (math.isfinite(m) and 1.0 <= m <= 1e5):
        raise ConfigError(
            f"--sprung-mass-kg must be a number in 1..1e5 kg or 'empty', got {given!r}"
        )
    return veh.carrying(m)


def run_simulation(args: argparse.Namespace) -> dict[str, Any]:
    """Everything ``vbench simulate`` reports (and writes, with --csv)."""
    refuse_road_with_drive(args)
    spec = None if args.drive else spec_from_args(args)
    if args.seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {args.seed}")
    if args.csv is not None and args.csv.exists():
        raise VbenchError(f"'{args.csv}' exists; refusing to overwrite it")
    veh = with_sprung_mass(load_vehicle(args.vehicle), args.sprung_mass_kg)
    act = load_actuator(args.actuator_config, args.actuator)
    sen = load_sensors(args.sensors)
    susp = load_suspension(args.suspension)
    susp.bind(veh)  # validates the physics (rod vs bore, precharge vs load) before the road
    env = envelope.load_envelope(args.envelope)
    if args.drive:
        prof = load_drive(args.drive, args.fs)
        req, chk = require_drive, check_drive
    else:
        prof = generate(spec, args.fs, args.seed)
        req, chk = envelope.require, envelope.check
    pre = (
        req(prof, env, args.ramp_in_s, args.ramp_out_s)
        if act.mode == "servo"
        else chk(prof, env, args.ramp_in_s, args.ramp_out_s)
    )
    w, wd, _ = played(prof, args.ramp_in_s, args.ramp_out_s)
    m_in = ramp_samples(args.ramp_in_s, args.fs)
    try:
        win = analysis_window(m_in, prof.n_samples, args.fs, args.settle_s)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    r = simulate(veh, susp, w, wd, args.fs, act, sen, args.seed)
    spring = spring_tyre_load(veh.tyre_stiffness_n_per_m, r.tyre_deflection_m)
    true = from_states(r.a_s, r.deflection_m, r.f_tyre_n, win, spring)
    rd = r.sensors
    assert rd is not None
    meas = from_sensors(
        rd.accel_mps2[:, 2],
        rd.wire_m,
        rd.rod_m,
        args.fs,
        veh.tyre_stiffness_n_per_m,
        veh.tyre_damping_n_s_per_m,
        win,
    )
    report: dict[str, Any] = {
        "suspension": susp.name,
        "suspension_type": susp.type,
        "sprung_mass_kg": veh.sprung_mass_kg,
        "road": prof.label() if spec is None else spec.label(),
        "seed": args.seed,
        "method": "drive file" if spec is None else spec.method,
        **({"drive_file": str(args.drive), "drive_sha256": prof.sha256} if spec is None else {}),
        "actuator": act.mode,
        "fs_hz": args.fs,
        "window_s": [win.start / args.fs, win.stop / args.fs],
        **true.as_dict(),
        **meas.as_dict("_sensor"),
        "peak_deflection_m": float(
            np.max(np.abs(r.deflection_m[win.slice] - np.mean(r.deflection_m[win.slice])))
        ),
        "mean_deflection_m": float(np.mean(r.deflection_m[win.slice])),
        "lift_off_samples": int(r.lift_off.sum()),
        "end_stop_samples": int(r.end_stop.sum()),
        "accel_saturated_samples": int(rd.accel_saturated.sum()),
        "displacement_saturated_samples": int((rd.wire_saturated | rd.rod_saturated).sum()),
        "preflight_ok": pre.ok,
        **limits.from_response(susp, veh, r).as_dict(),
    }
    if args.csv is not None:
        _write_csv(args.csv, r, args.fs)
        report["csv"] = str(args.csv)
    return report


def _write_csv(out: Path, r: Any, fs: float) -> None:
    rd = r.sensors
    cols = {
        "t_s": np.arange(r.w_m.size) / fs,
        "w_m": r.w_m,
        "x_a_m": r.x_a,
        "x_u_m": r.x_u,
        "x_s_m": r.x_s,
        "a_s_mps2": r.a_s,
        "deflection_m": r.deflection_m,
        "tyre_deflection_m": r.tyre_deflection_m,
        "f_susp_n": r.f_susp_n,
        "f_tyre_n": r.f_tyre_n,
        "f_act_n": r.f_act_n,
        "accel_z_mps2": rd.accel_mps2[:, 2],
        "wire_m": rd.wire_m,
        "rod_m": rd.rod_m,
        "saturated": (rd.accel_saturated | rd.wire_saturated | rd.rod_saturated).astype(float),
    }
    tmp = out.with_name(out.name + ".part")
    with tmp.open("w") as fh:
        fh.write(",".join(cols) + "\n")
        np.savetxt(fh, np.column_stack(list(cols.values())), fmt="%.9g", delimiter=",")
    tmp.replace(out)


SPECIMEN_LABELS = {"end_stop_contact": "end-stop contact", "tyre_lift_off": "tyre lift-off"}


def specimen_line(events: dict[str, dict[str, Any]], checked: list[str] | None = None) -> str:
    """The specimen limits (``limit_events``) as one line: samples, and the first one's time;
    a limit not in ``checked`` (when given) is 'not checked'."""
    parts = []
    for key, label in SPECIMEN_LABELS.items():
        if checked is not None and key not in checked:
            parts.append(f"{label} not checked")
            continue
        e = events.get(key, {"samples": 0, "first_s": None})
        n = e["samples"]
        t = e.get("first_s")
        at = f" from {t:.3f} s" if t is not None else ""
        parts.append(f"{label} {n} samples{at}" if n else f"{label} none")
    return "specimen: " + "; ".join(parts)


def cmd_simulate(args: argparse.Namespace) -> int:
    """``vbench simulate``."""
    rep = run_simulation(args)
    if args.json:
        json.dump(rep, sys.stdout, indent=2)
        print()
        return 0
    print(
        f"{rep['suspension']} ({rep['suspension_type']}) on {rep['road']}, seed {rep['seed']}, "
        f"{rep['actuator']} actuator, window {rep['window_s'][0]:g}-{rep['window_s'][1]:g} s"
    )
    print(f"{'':34}{'true':>12}{'sensors':>12}")
    for key, label, scale, unit in (
        ("rms_accel_mps2", "RMS sprung acceleration", 1.0, "m/s^2"),
        ("rms_deflection_m", "RMS suspension deflection", 1e3, "mm"),
        ("rms_tire_load_n", "RMS tyre dynamic load", 1.0, "N"),
        ("rms_tire_load_spring_n", "RMS tyre load, k_t x deflection", 1.0, "N"),
    ):
        print(
            f"{label + ' (' + unit + ')':34}{rep[key] * scale:>12.4g}"
            f"{rep[key + '_sensor'] * scale:>12.4g}"
        )
    if rep["static_pressure_pa"] is not None:
        print(
            f"chamber pressure (abs): static {rep['static_pressure_pa'] / 1e6:.2f} MPa, "
            f"max {rep['max_pressure_pa'] / 1e6:.2f}, min {rep['min_pressure_pa'] / 1e6:.2f}; "
            f"limits violated: {', '.join(rep['limits_violated']) or 'none'}"
        )
    print(specimen_line(rep["limit_events"]))
    if rep.get("csv"):
        print(f"time histories: {rep['csv']}")
    return 0
