"""``vbench run``, ``vbench campaign`` and ``vbench bag recover``."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

from analysis import rerun_view
from analysis.bag_indicators import bag_metrics
from bench_nodes.foxglove_bridge import DEFAULT_HOST, DEFAULT_PORT
from bench_nodes.runner import RunSpec, execute, progress_line
from vbench_bag.recover import recover
from vbench_cli import listen
from vbench_cli.road import add_road_args, refuse_road_with_drive, spec_from_args
from vbench_cli.simulate import specimen_line
from vbench_core import contract, envelope, run_metadata
from vbench_core.drive import load_drive, require_drive
from vbench_core.errors import ConfigError, VbenchError
from vbench_core.exitcodes import outcome_exit
from vbench_core.grammar import OneLineParser, example, renamed
from vbench_core.playback import played, ramp_samples
from vbench_core.road import generate
from vbench_core.safety import load_limits
from vbench_core.samplegrid import describe
from vbench_physics import limits
from vbench_physics.model import simulate
from vbench_physics.sensors import load_sensors
from vbench_physics.suspension import load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle


def register(sub: Any) -> None:
    """Add the ``run`` and ``bag`` commands (``campaign``: :mod:`vbench_cli.campaign`)."""
    r = sub.add_parser(
        "run",
        help="run the bench: drive the actuator, watch limits, record",
        epilog=example(
            "vbench run --suspension hp_original --road D --speed-kmh 15 --duration-s 30 "
            "--highpass-hz 0.1 --seed 1 --out bags/mine"
        ),
    )
    _run_command_args(r)
    r.set_defaults(func=cmd_run)
    b = sub.add_parser("bag", help="bag tools")
    bsub = b.add_subparsers(dest="bag_command", required=True, parser_class=type(b))
    rec = bsub.add_parser(
        "recover",
        help="check a bag and repair it after a crash or damage",
        description="Check a bag and repair it after a crash or damage: the verdict per topic "
        "(kept, lost), exit 0 when intact or repaired, 2 when it cannot be recovered. A repair "
        "writes beside the damaged file; nothing the bag holds is overwritten.",
        epilog=example("vbench bag recover bags/mine/hp_original_D_15kmh_s1_20261224-080000"),
    )
    rec.add_argument(
        "bag", type=Path, help="a bag folder (metadata.yaml and its .mcap files) or one .mcap file"
    )
    rec.add_argument(
        "--json",
        action="store_true",
        help="print the verdict as JSON: kept and lost per topic, problems, files",
    )
    rec.set_defaults(func=cmd_recover)


def _run_command_args(r: argparse.ArgumentParser) -> None:
    """The arguments of ``vbench run``."""
    r.add_argument("--suspension", required=True, help="shipped name or YAML path")
    r.add_argument("--out", type=Path, default=Path("bags"), help="folder for the bag")
    r.add_argument("--name", help="bag name (default: suspension, road and time)")
    r.add_argument(
        "--drive",
        type=Path,
        help="play this drive file (t_s,w_m[,w_dot_mps]) instead of a generated road",
    )
    add_run_args(r)
    add_road_args(r, required=False)


def run_parser(
    prog: str = "vbench run", parser_class: type[OneLineParser] = OneLineParser
) -> argparse.ArgumentParser:
    """A parser of ``vbench run``'s arguments alone (``bench check --move`` plays its motion
    as a run; the console validates a run with it)."""
    p = parser_class(prog=prog)
    _run_command_args(p)
    return p


def add_run_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("bench")
    g.add_argument("--hardware", action="store_true", help="drive the real bench (no sim)")
    g.add_argument("--realtime", action="store_true", help="pace by the 1 kHz sample clock")
    g.add_argument(
        "--flow-window",
        type=int,
        default=None,
        help="accelerated lockstep: samples ahead of the safety check, which bounds "
        f"the trip latency (default {contract.SAFETY_GATE_SAMPLES})",
    )
    g.add_argument(
        "--domain-id",
        type=int,
        metavar="N",
        help="ROS domain of the run (required with --hardware unless ROS_DOMAIN_ID is set)",
    )
    g.add_argument(
        "--network",
        action="store_true",
        help="simulated run: discover over the network (default: localhost only, "
        "so a rehearsal can never reach a real bench)",
    )
    g.add_argument(
        "--lead-s",
        type=float,
        default=contract.SETPOINT_LEAD_S,
        help="hardware: setpoints are stamped this far ahead of the bench's clock "
        "and played by stamp (s, default %(default)s)",
    )
    g.add_argument("--safety", type=Path, help="safety limits YAML (default: shipped)")
    g.add_argument("--vehicle", type=Path, help="vehicle YAML (simulation)")
    g.add_argument("--actuator-config", type=Path, help="actuator YAML (simulation)")
    g.add_argument("--sensors", type=Path, help="sensors YAML (simulation)")
    g.add_argument("--json", action="store_true", help="machine-readable summary on stdout")
    g.add_argument(
        "--rerun",
        nargs="?",
        const="rerun+http://127.0.0.1:9876/proxy",
        metavar="URL",
        help="stream the run, decimated, to a Rerun viewer (default: start or reuse "
        "one on localhost)",
    )
    g.add_argument(
        "--rerun-bind",
        default="127.0.0.1",
        metavar="ADDR",
        help="address the viewer that --rerun starts listens on (default "
        "%(default)s: localhost only; 0.0.0.0 lets the network watch)",
    )
    g.add_argument(
        "--rrd",
        type=Path,
        metavar="FILE",
        help="write the live Rerun stream to this .rrd file instead of a viewer",
    )
    renamed(p, "--rerun-save", "--rrd FILE")
    g.add_argument(
        "--foxglove",
        nargs="?",
        const=f"{DEFAULT_HOST}:{DEFAULT_PORT}",
        metavar="ADDR:PORT",
        help="serve the run's topics live over the Foxglove WebSocket protocol (default "
        "%(const)s: localhost only; another ADDR lets the network watch)",
    )


def prepare(args: argparse.Namespace, suspension: str, bag: Path, spec: Any) -> RunSpec:
    """Validate everything and build the RunSpec (raises before any process starts); a drive
    file (``spec`` None) is pre-flighted here and named, with its SHA-256, in the run metadata;
    the road node reads it (and checks the SHA) itself."""
    if bag.exists():
        raise VbenchError(f"bag '{bag}' exists; refusing to overwrite it")
    flow_window = contract.SAFETY_GATE_SAMPLES if args.flow_window is None else args.flow_window
    if flow_window < contract.SAFETY_ACK_EVERY:
        # the road waits for the supervisor's answers, which come every SAFETY_ACK_EVERY
        # samples: a smaller window waits for an answer that never comes (a 5 s trip)
        raise ConfigError(
            f"--flow-window must be >= {contract.SAFETY_ACK_EVERY} (the safety "
            f"supervisor answers every {contract.SAFETY_ACK_EVERY} samples), "
            f"got {flow_window}"
        )
    if not 0.05 <= args.lead_s <= 5.0:
        raise ConfigError(f"--lead-s must be in [0.05, 5] s, got {args.lead_s:g}")
    veh = load_vehicle(args.vehicle)
    act = load_actuator(args.actuator_config)
    sen = load_sensors(args.sensors)
    susp = load_suspension(suspension)
    susp.bind(veh)
    lim = load_limits(args.safety)  # validated before anything runs
    env = envelope.load_envelope(args.envelope)
    ramps = (args.ramp_in_s, args.ramp_out_s)
    if spec is None:  # a drive file (vbench_core.drive) stands for the road
        prof = load_drive(args.drive, args.fs)
        require_drive(prof, env, *ramps, lim)
        path = str(Path(args.drive).resolve())
        source = run_metadata.drive_source(prof, path, args.seed)
        road_params = run_metadata.drive_params(prof, path, args.seed, args.fs, *ramps)
    else:
        prof = generate(spec, args.fs, args.seed)
        envelope.require(prof, env, *ramps)
        source = run_metadata.road_source(spec, args.seed)
        road_params = run_metadata.road_params(spec, args.seed, args.fs, *ramps)
    specimen = specimen_checks(susp, veh, sen, lim)
    run_info = run_metadata.run_info(
        (susp, veh, act, sen),
        prof,
        source,
        {**predicted_limits(prof, args, veh, act, susp), **specimen, **static_readings(lim)},
        envelope_file=args.envelope,
        fs_hz=args.fs,
        ramp_s=ramps,
        hardware=args.hardware,
        realtime=args.realtime,
        lead_s=args.lead_s,
    )
    m_in = ramp_samples(args.ramp_in_s, args.fs)
    m_out = ramp_samples(args.ramp_out_s, args.fs)
    return RunSpec(
        bag=bag,
        suspension=suspension,
        road_params=road_params,
        run_info=run_info,
        hardware=args.hardware,
        realtime=args.realtime,
        flow_window=flow_window,
        lead_s=args.lead_s,
        safety_file=str(args.safety or ""),
        vehicle_file=str(args.vehicle or ""),
        actuator_file=str(args.actuator_config or ""),
        sensors_file=str(args.sensors or ""),
        specimen=specimen,
        envelope_file=str(args.envelope or ""),
        total_samples=m_in + prof.n_samples + m_out,
        rerun=_rerun_params(args, susp.name, veh, sen),
        foxglove=_foxglove_params(args),
    )


def specimen_checks(susp: Any, veh: Any, sen: Any, lim: Any) -> dict[str, float]:
    """The supervisor's specimen checks (m, s; 0: not checked), its parameters and the run's
    metadata. End-stop contact is checked only where the pull-wire can see it before the
    bench's own travel trip: the HP struts' stops (+/-300 mm) lie beyond both."""
    stop = limits.travel_to_end_stop_m(susp, veh)
    wire_span = min(sen.wire_offset_m, sen.wire_range_m - sen.wire_offset_m)
    seen = math.isfinite(stop) and stop < min(wire_span, lim.travel_trip_m)
    return {
        "end_stop_travel_m": stop if seen else 0.0,
        "static_tyre_deflection_m": veh.static_tyre_load_n / veh.tyre_stiffness_n_per_m,
        "tyre_time_constant_s": veh.tyre_damping_n_s_per_m / veh.tyre_stiffness_n_per_m,
    }


def static_readings(lim: Any) -> dict[str, float]:
    """The sensors' static readings (m) the specimen checks are taken from, for the metadata
    (compare applies the same checks to the recorded sensors)."""
    return {"wire_offset_m": lim.wire_offset_m, "rod_offset_m": lim.rod_offset_m}


def predicted_limits(prof: Any, args: argparse.Namespace, veh: Any, act: Any, susp: Any) -> dict:
    """The suspension's pressures and limits (``vbench simulate --json``'s keys) over the
    setpoints this run will play, from the simulated bench's own kernel."""
    w, wd, _ = played(prof, args.ramp_in_s, args.ramp_out_s)
    r = simulate(veh, susp, w, wd, args.fs, act)
    rep = limits.from_response(susp, veh, r).as_dict()
    return {k: rep[k] for k in LIMIT_KEYS}


LIMIT_KEYS = (
    "static_pressure_pa",
    "max_pressure_pa",
    "min_pressure_pa",
    "limits_violated",
    "limit_events",
)


def configure_network(args: argparse.Namespace) -> str:
    """Set this process's (and so its children's) ROS domain and discovery range; returns the
    line to print. Raises before any participant exists.

    A simulated run discovers on localhost only unless ``--network``; the real bench
    (``--hardware``) needs an explicit domain and pacing by the sample clock, and keeps the
    operator's discovery range.
    """
    hardware = getattr(args, "hardware", False)
    if hardware and not args.realtime:
        raise ConfigError(
            "--hardware runs on the bench's sample clock only: add --realtime "
            "(an accelerated or flow-windowed run cannot drive a real "
            "actuator)"
        )
    if hardware and args.flow_window is not None:
        raise ConfigError(
            "--hardware takes no --flow-window: the real bench is never flow-windowed"
        )
    if hardware and args.network:
        raise ConfigError(
            "--network is for simulated runs; with --hardware set "
            "ROS_AUTOMATIC_DISCOVERY_RANGE yourself"
        )
    if args.domain_id is not None:
        if not 0 <= args.domain_id <= 232:
            raise ConfigError(f"--domain-id must be in 0..232, got {args.domain_id}")
        os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    elif hardware and not os.environ.get("ROS_DOMAIN_ID"):
        raise ConfigError("--hardware needs an explicit ROS domain: --domain-id N or ROS_DOMAIN_ID")
    if not hardware:
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET" if args.network else "LOCALHOST"
    info = run_metadata.network_info()
    line = f"ROS domain {info['ros_domain_id']}, discovery {info['ros_discovery_range']}"
    if args.network and not hardware:
        line += " (--network: this run can reach, and be reached by, the lab network)"
    return line


def _rerun_params(args: argparse.Namespace, name: str, veh: Any, sen: Any) -> dict | None:
    """The live bridge's parameters, or None; starts (or reuses) a local viewer when asked."""
    if args.rerun is None and args.rrd is None:
        return None
    params = {
        "name": name,
        "wire_offset_m": sen.wire_offset_m,
        "rod_offset_m": sen.rod_offset_m,
        "tyre_stiffness_n_per_m": veh.tyre_stiffness_n_per_m,
    }
    if args.rrd is not None:
        if args.rrd.exists():
            raise VbenchError(f"'{args.rrd}' exists; refusing to overwrite it")
        return {**params, "save": str(args.rrd.resolve())}
    if args.rerun == "rerun+http://127.0.0.1:9876/proxy":
        # a ViewerError (no display) is one line, exit 2
        rerun_view.spawn_viewer(rerun_view.viewer_executable(), bind=args.rerun_bind)
    return {**params, "url": args.rerun}


def _foxglove_params(args: argparse.Namespace) -> dict | None:
    """The Foxglove bridge's parameters (host, port), or None; a port that is taken, or an
    address that is not this machine's, is refused here, before any process starts."""
    if args.foxglove is None:
        return None
    host, port = listen.parse_endpoint(args.foxglove, "--foxglove")
    listen.require_free(host, port, "--foxglove")
    return {"host": host, "port": port}


def warn_network(args: argparse.Namespace) -> None:
    """Say so on stderr when ``--foxglove`` listens beyond localhost (once it is valid)."""
    if args.foxglove is not None:
        host, port = listen.parse_endpoint(args.foxglove, "--foxglove")
        line = listen.network_warning(host, port, "--foxglove")
        if line:
            print(line, file=sys.stderr)


def run_one(args: argparse.Namespace, run_spec: Any, quiet: bool = False) -> dict[str, Any]:
    """Execute a prepared run and add the indicators read back from its bag."""
    tty = sys.stderr.isatty()
    last = [0.0]
    seen: list[Any] = []

    def show(pr: Any) -> None:
        seen[:] = [pr]
        if quiet or args.json:
            return
        now = time.monotonic()
        if tty:
            print("\r" + progress_line(pr), end="", file=sys.stderr, flush=True)
        elif now - last[0] > 5.0:
            print(progress_line(pr), file=sys.stderr, flush=True)
            last[0] = now

    summary = execute(run_spec, show)
    if seen and not args.json and not quiet:
        # the status topic's last word comes before the road's end: the bar's last line is
        # the recorder's count of the setpoints, so a complete run ends at 100 %
        pr = seen[0]
        got = summary.get("topics", {}).get(contract.ACTUATOR_SETPOINT.name, {}).get("received")
        if got is not None and pr.total:
            pr.sample = min(int(got), pr.total)
        print(("\r" if tty else "") + progress_line(pr), file=sys.stderr, flush=True)
    elif tty and not args.json and not quiet:
        print(file=sys.stderr)
    summary.update(bag_metrics(run_spec.bag))
    # the pace of the road itself, first sample to last (startup and shutdown excluded)
    play_s = summary.get("play_s") or summary["road_wall_s"]
    summary["sample_s"] = run_spec.total_samples / 1000.0  # ramps included
    summary["speedup"] = summary["sample_s"] / max(play_s, 1e-9)
    return summary


def print_summary(s: dict[str, Any]) -> None:
    """The one-screen summary of a run."""
    print(f"bag        {s['bag']}")
    print(
        f"outcome    {s['outcome'].upper()}"
        + (f" ({s['outcome_reason']})" if s.get("outcome_reason") else "")
    )
    pub = s.get("published", {})
    for topic, t in s.get("topics", {}).items():
        print(
            f"  {topic:<30} received {t['received']:>8} of {pub.get(topic)!s:>8}  gaps {t['gaps']}"
        )
    for p in s.get("problems", []):
        print(f"  problem: {p}")
    if s.get("findings"):
        print(f"warning: not used in the metrics: {describe(s['findings'])}")
    if "metrics_error" in s:
        print(f"no metrics: {s['metrics_error']}")
    if "rms_accel_mps2" in s:
        print(f"RMS sprung acceleration   {s['rms_accel_mps2']:.4f} m/s^2")
        print(f"RMS suspension deflection {s['rms_deflection_m'] * 1e3:.3f} mm")
        print(f"RMS tyre dynamic load     {s['rms_tire_load_n']:.1f} N")
    if "specimen_warnings" in s:
        if s["specimen_warnings"] is None:
            print("specimen: not reported (the supervisor left no result)")
        else:
            line = specimen_line(s["specimen_warnings"], s.get("specimen_checked"))
            print(line + " (supervisor, from the sensors)")
    sample_s = s.get("sample_s")
    play = s.get("play_s") or s["road_wall_s"]
    print(
        f"time       {sample_s:.1f} s of sample time played in {play:.1f} s of wall time "
        f"({s['speedup']:.2f}x real time); {s['wall_s']:.1f} s in all, start and stop included"
        if sample_s is not None
        else f"wall time  {s['wall_s']:.1f} s ({s['speedup']:.2f}x real time)"
    )


def refuse_out_file(out: Path, what: str) -> None:
    """``--out`` names a folder: an existing file there is one line, with what the folder is."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out '{out}' is a file: it names the folder {what}")
    through = next((q for q in out.parents if q.exists() and not q.is_dir()), None)
    if through is not None:
        raise ConfigError(
            f"--out '{out}' goes through the file '{through}': it names the folder {what}"
        )


def cmd_run(args: argparse.Namespace) -> int:
    """``vbench run``."""
    refuse_road_with_drive(args)
    spec = None if args.drive else spec_from_args(args)
    net = configure_network(args)  # before any ROS participant exists
    refuse_out_file(args.out, "the bag goes into (the bag's own name is --name)")
    default = run_metadata.default_bag_name(args.suspension, spec, args.seed, args.drive)
    bag = args.out / (args.name or default)
    plan = prepare(args, args.suspension, bag, spec)
    args.out.mkdir(parents=True, exist_ok=True)  # once everything is valid: a refusal leaves none
    if not args.json:
        print(net, file=sys.stderr)  # once everything is valid: a refusal stays one line
    warn_network(args)
    summary = run_one(args, plan)
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        print()
    else:
        print_summary(summary)
    return outcome_exit(summary["outcome"])


def cmd_recover(args: argparse.Namespace) -> int:
    """``vbench bag recover``: exit 0 when the bag is intact or was repaired (the verdict says
    what was lost), 2 when it cannot be recovered."""
    res = recover(args.bag)
    if args.json:
        json.dump(res, sys.stdout, indent=2)
        print()
    elif res["intact"]:
        print(f"{res['file']} is intact: nothing to recover (outcome {res['outcome']!r})")
    elif not res["damaged_copy"]:  # the MCAP is whole; metadata.yaml was rebuilt
        total = sum(res["messages"].values())
        print(
            f"{res['file']} is intact ({total} messages, outcome {res['outcome']!r}); "
            f"{res['problems'][-1]}"
        )
    else:
        total = sum(res["messages"].values())
        lost = sum(res["lost"].values())
        unknown = f"; uncounted: {'; '.join(res['lost_unknown'])}" if res["lost_unknown"] else ""
        print(
            f"recovered {total} messages into {res['file']}, lost {lost}{unknown} "
            f"(damaged original kept as {res['damaged_copy']}); run constants: "
            f"{res['run_constants']}"
        )
        for p in res["problems"]:
            print(f"  {p}")
    return 0
