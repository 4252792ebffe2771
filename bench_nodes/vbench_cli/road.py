"""``vbench road check`` and ``vbench road generate``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from analysis.road_plot import plot_road_psd
from vbench_core import envelope, iso8608
from vbench_core.errors import ConfigError, VbenchError
from vbench_core.exitcodes import EXIT_PREFLIGHT_FAILED
from vbench_core.grammar import example, renamed
from vbench_core.playback import played
from vbench_core.road import (
    METHODS,
    RoadProfile,
    RoadSpec,
    fit_segment_s,
    generate,
    iso_sigma,
    make_spec,
    without_highpass,
)


def add_road_args(p: argparse.ArgumentParser, *, fs: bool = True, required: bool = True) -> None:
    """Arguments that define a road (shared by every command that plays one); with
    ``required=False`` the command checks them itself (a drive file can stand for the road)."""
    g = p.add_argument_group("road")
    g.add_argument("--class", "--road", dest="road_class", metavar="A-H", help="ISO 8608 class")
    g.add_argument("--gd-n0", type=float, metavar="M3", help="custom Gd(n0) in m^3 (not --class)")
    g.add_argument("--waviness", type=float, default=2.0, help="ISO exponent w")
    g.add_argument("--speed-kmh", type=float, required=required, help="vehicle speed (km/h)")
    g.add_argument("--duration-s", type=float, required=required, help="stationary record (s)")
    g.add_argument("--seed", type=int, default=1, help="road seed")
    g.add_argument("--method", choices=METHODS, default="spectral", help="generator")
    g.add_argument(
        "--highpass-hz",
        type=float,
        help="zero-phase 2nd-order high-pass corner (Hz; default: none)",
    )
    g.add_argument("--band-lo", type=float, default=iso8608.BAND_CPM[0], help="band low limit")
    g.add_argument("--band-hi", type=float, default=iso8608.BAND_CPM[1], help="band high limit")
    if fs:
        g.add_argument("--fs", type=int, default=1000, help="sample rate")
    a = p.add_argument_group("actuator")
    a.add_argument("--envelope", type=Path, help="envelope YAML (default: shipped)")
    a.add_argument("--ramp-in-s", type=float, default=2.0, help="raised-cosine ramp-in")
    a.add_argument("--ramp-out-s", type=float, default=2.0, help="raised-cosine ramp-out")


def spec_from_args(args: argparse.Namespace) -> RoadSpec:
    """Build a validated RoadSpec from parsed arguments."""
    if args.road_class is None and args.gd_n0 is None:
        raise ConfigError("give a road class (--class A-H) or a custom --gd-n0")
    for name in ("speed_kmh", "duration_s"):
        if getattr(args, name) is None:
            raise ConfigError(f"give --{name.replace('_', '-')} (or a --drive file)")
    return make_spec(
        road_class=args.road_class,
        gd_n0_m3=args.gd_n0,
        speed_kmh=args.speed_kmh,
        duration_s=args.duration_s,
        waviness=args.waviness,
        n_lo=args.band_lo,
        n_hi=args.band_hi,
        method=args.method,
        highpass_hz=args.highpass_hz,
    )


def refuse_road_with_drive(args: argparse.Namespace) -> None:
    """A ``--drive`` file stands for the whole road: refuse road arguments beside it."""
    given = [
        n
        for n in ("road_class", "gd_n0", "speed_kmh", "duration_s")
        if getattr(args, n, None) is not None
    ]
    if getattr(args, "drive", None) is not None and given:
        flag = {"road_class": "--class", "gd_n0": "--gd-n0"}.get(given[0], "--" + given[0])
        raise ConfigError(f"--drive plays a file: {flag.replace('_', '-')} does not apply")


def register(sub: Any) -> None:
    """Add the ``road`` command group."""
    road = sub.add_parser("road", help="ISO 8608 road profiles: check and export")
    rsub = road.add_subparsers(dest="road_command", required=True, parser_class=type(road))
    chk = rsub.add_parser(
        "check",
        help="check a road against ISO 8608 and the actuator envelope",
        epilog=example(
            "vbench road check --class D --speed-kmh 15 --duration-s 60 --highpass-hz 0.1 "
            "--plot road.png"
        ),
    )
    add_road_args(chk)
    chk.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    chk.add_argument("--plot", type=Path, metavar="PNG", help="write a PSD plot (PNG)")
    chk.set_defaults(func=cmd_check)
    gen = rsub.add_parser(
        "generate",
        help="export a drive profile as CSV (t_s,w_m,w_dot_mps)",
        epilog=example(
            "vbench road generate --class D --speed-kmh 10 --duration-s 200 --highpass-hz 0.1 "
            "--csv road.csv"
        ),
    )
    add_road_args(gen)
    gen.add_argument("--csv", type=Path, required=True, metavar="FILE", help="CSV file to write")
    renamed(gen, "--out", "--csv FILE (--out names a folder in every command)")
    gen.add_argument("--with-ramps", action="store_true", help="add ramp-in and ramp-out")
    gen.add_argument("--force", action="store_true", help="overwrite an existing file")
    gen.set_defaults(func=cmd_generate)


def _check_seed(seed: int) -> None:
    if seed < 0:
        raise ConfigError(f"--seed must be >= 0, got {seed}")


def _short_record(spec: RoadSpec) -> list[str]:
    """A warning when the record is shorter than the band's longest wavelength: its lowest
    lines are missing, so its in-band sigma falls short of the standard's."""
    length_m = spec.speed_mps * spec.duration_s
    if length_m * spec.n_lo >= 1.0:
        return []
    return [
        f"the record ({length_m:.1f} m of road) is shorter than the band's longest "
        f"wavelength (1/n_lo = {1.0 / spec.n_lo:.1f} m): the wavelengths beyond it are "
        "missing, so its in-band sigma is below the standard's"
    ]


def road_report(args: argparse.Namespace) -> tuple[dict[str, Any], RoadProfile, RoadProfile]:
    """Compute everything ``road check`` reports; returns (report, iso profile, played one)."""
    spec = spec_from_args(args)
    _check_seed(args.seed)
    env = envelope.load_envelope(args.envelope)
    iso_prof = generate(without_highpass(spec), args.fs, args.seed)
    prof = iso_prof if spec.highpass_hz is None else generate(spec, args.fs, args.seed)
    u = spec.speed_mps
    try:
        fit: iso8608.IsoFit | None = iso8608.fit(
            iso_prof.w_m, args.fs, u, (spec.n_lo, spec.n_hi), seg_s=fit_segment_s(spec)
        )
        fit_error = ""
    except ValueError as exc:  # a record too short for the fit: say so, report the rest
        fit, fit_error = None, str(exc)
    played_fit, played_band = _played_fit(prof, args.fs)
    pre = envelope.check(prof, env, args.ramp_in_s, args.ramp_out_s)
    fixes = (
        []
        if pre.ok
        else envelope.suggest(spec, args.fs, args.seed, env, args.ramp_in_s, args.ramp_out_s)
    )
    report: dict[str, Any] = {
        "road": spec.label(),
        "road_class": spec.road_class,
        "gd_n0_m3": spec.gd_n0_m3,
        "speed_mps": u,
        "method": spec.method,
        "seed": args.seed,
        "fs_hz": args.fs,
        "highpass_hz": spec.highpass_hz,
        "sigma_band_m": iso8608.band_sigma(iso_prof.w_m, args.fs, u, spec.n_lo, spec.n_hi),
        "sigma_iso_m": iso_sigma(spec),
        "sigma_band_played_m": iso8608.band_sigma(prof.w_m, args.fs, u, spec.n_lo, spec.n_hi),
        # the played road (after the high-pass), fitted above 3x its corner, as compare fits it
        "played_fit_gd_n0_m3": played_fit.free_gd_n0_m3 if played_fit else None,
        "played_fit_w": played_fit.free_waviness if played_fit else None,
        "played_fit_class": played_fit.road_class if played_fit else None,
        "played_fit_band_cpm": list(played_band),
        "fitted_gd_n0_m3": fit.free_gd_n0_m3 if fit else None,  # Gd(n0) and w both free
        "fitted_w": fit.free_waviness if fit else None,
        "fitted_class": fit.road_class if fit else None,  # the standard's: w fixed at 2
        "fit_error": fit_error,
        "peak_stroke_m": pre.peak_stroke_m,
        "peak_stroke_t_s": pre.peak_stroke_t_s,
        "peak_velocity_mps": pre.peak_velocity_mps,
        "peak_accel_mps2": pre.peak_accel_mps2,
        "peak_force_n": pre.peak_force_n,
        "envelope": {
            "stroke_m": env.stroke_m,
            "velocity_mps": env.velocity_mps,
            "acceleration_mps2": env.acceleration_mps2,
            "force_n": env.force_n,
            "stall_load_n": env.stall_load_n,
        },
        "preflight_ok": pre.ok,
        "violations": list(pre.violations),
        "warnings": list(pre.warnings) + _short_record(spec),
        "suggestions": fixes,
    }
    return report, iso_prof, prof


def _played_fit(prof: RoadProfile, fs: int) -> tuple[iso8608.IsoFit | None, tuple[float, float]]:
    """The played road's ISO 8608 fit, and its band: above 3x the high-pass corner (there the
    filter has left the PSD alone), as ``vbench compare`` fits a recorded road."""
    spec = prof.spec
    u = spec.speed_mps
    hp = spec.highpass_hz or 0.0
    band = (max(spec.n_lo, 3.0 * hp / u), spec.n_hi)
    try:
        return iso8608.fit(prof.w_m, fs, u, band, seg_s=fit_segment_s(spec)), band
    except ValueError:
        return None, band


def cmd_check(args: argparse.Namespace) -> int:
    """``vbench road check``."""
    report, _, prof = road_report(args)
    if args.plot is not None:
        fit, band = _played_fit(prof, args.fs)
        plot_road_psd(prof, args.plot, fit, band, (args.ramp_in_s, args.ramp_out_s))
        report["plot"] = str(args.plot)
    if args.json:
        json.dump(report, sys.stdout, indent=2)
        print()
    else:
        print(_format_check(report))
    return 0 if report["preflight_ok"] else EXIT_PREFLIGHT_FAILED


def _played_lines(r: dict[str, Any]) -> list[str]:
    """The road as played, after the high-pass: its sigma, and its fit above 3x the corner."""
    lo, hi = r["played_fit_band_cpm"]
    fit = (
        f"Gd(n0) {r['played_fit_gd_n0_m3'] * 1e6:.1f}e-6 m^3, w {r['played_fit_w']:.3f} -> class "
        f"{r['played_fit_class']} ({lo:.3g}-{hi:.3g} cycles/m)"
        if r["played_fit_class"]
        else "no fit (too few octaves above 3x the high-pass)"
    )
    return [f"played     sigma in band {r['sigma_band_played_m'] * 1e3:.2f} mm; fit {fit}"]


def _format_check(r: dict[str, Any]) -> str:
    e = r["envelope"]
    ratio = r["sigma_band_m"] / r["sigma_iso_m"]
    lines = [
        f"road       {r['road']}, seed {r['seed']}, {r['method']}, fs {r['fs_hz']} Hz"
        + (f", high-pass {r['highpass_hz']:g} Hz" if r["highpass_hz"] else ""),
        f"sigma      in band {r['sigma_band_m'] * 1e3:.2f} mm vs ISO "
        f"{r['sigma_iso_m'] * 1e3:.2f} mm ({(ratio - 1) * 100:+.2f} %)"
        + (", the generator's, before the high-pass" if r["highpass_hz"] else ""),
        (
            f"fit        Gd(n0) {r['fitted_gd_n0_m3'] * 1e6:.1f}e-6 m^3, w {r['fitted_w']:.3f}"
            f" -> class {r['fitted_class']}"
            + (" (before the high-pass)" if r["highpass_hz"] else "")
            if r["fitted_class"]
            else f"fit        none: {r['fit_error']}"
        ),
        *(_played_lines(r) if r["highpass_hz"] else []),
        f"stroke     peak {r['peak_stroke_m'] * 1e3:.1f} mm of +/-{e['stroke_m'] * 1e3:.0f} mm",
        f"velocity   peak {r['peak_velocity_mps']:.3f} m/s of {e['velocity_mps']:g} m/s",
        f"accel      peak {r['peak_accel_mps2']:.1f} m/s^2 of {e['acceleration_mps2']:g} m/s^2",
        f"force      peak {r['peak_force_n'] / 1e3:.1f} kN of {e['force_n'] / 1e3:g} kN",
        f"pre-flight {'PASS' if r['preflight_ok'] else 'FAIL'}",
    ]
    lines += [f"  refused: {v}" for v in r["violations"]]
    lines += [f"  warning: {w}" for w in r["warnings"]]
    lines += [f"  would fit: {s}" for s in r["suggestions"]]
    if r.get("plot"):
        lines.append(f"plot       {r['plot']}")
    return "\n".join(lines)


def cmd_generate(args: argparse.Namespace) -> int:
    """``vbench road generate``: the drive file, refused if it fails pre-flight."""
    spec = spec_from_args(args)
    _check_seed(args.seed)
    out: Path = args.csv
    if out.is_dir():  # --force overwrites a file, never a folder
        raise ConfigError(f"--csv '{out}' is a folder: give the drive file's name (a .csv)")
    if out.exists() and not args.force:
        raise VbenchError(f"'{out}' exists; refusing to overwrite it (use --force)")
    if not out.parent.is_dir():
        raise ConfigError(f"directory '{out.parent}' does not exist")
    env = envelope.load_envelope(args.envelope)
    prof = generate(spec, args.fs, args.seed)
    envelope.require(prof, env, args.ramp_in_s, args.ramp_out_s)
    if args.with_ramps:
        w, wd, _ = played(prof, args.ramp_in_s, args.ramp_out_s)
    else:
        w, wd = prof.w_m, prof.w_dot_mps
    t = np.arange(w.size) / args.fs
    tmp = out.with_name(out.name + ".part")
    with tmp.open("w") as fh:
        fh.write("t_s,w_m,w_dot_mps\n")
        np.savetxt(fh, np.column_stack([t, w, wd]), fmt=["%.6f", "%.9e", "%.9e"], delimiter=",")
    tmp.replace(out)
    print(f"wrote {out}: {w.size} samples at {args.fs} Hz ({spec.label()}, seed {args.seed})")
    return 0
