"""A run's metadata (the string map its bag records), the road node's parameters and the
run's default bag name, built from the configs as played."""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path
from typing import Any

from vbench_core import envelope
from vbench_core.playback import ramp_samples


def git_describe() -> str:
    """The software version: ``git describe --always --dirty`` of this checkout."""
    try:
        out = subprocess.run(
            ["git", "describe", "--always", "--dirty", "--tags"],
            capture_output=True,
            text=True,
            timeout=10,
            cwd=Path(__file__).resolve().parents[2],
        )
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def network_info() -> dict[str, str]:
    """The ROS domain and discovery range this process's participants use."""
    return {
        "ros_domain_id": os.environ.get("ROS_DOMAIN_ID") or "0",
        # Jazzy's default when the variable is unset is SUBNET (REP 2009)
        "ros_discovery_range": os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") or "SUBNET",
    }


def default_bag_name(suspension: str, spec: Any, seed: int, drive_file: Path | None) -> str:
    """The bag's name when none is given: suspension, road (class and speed in km/h, and
    seed) or drive file, and the local time."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    if drive_file is not None:
        return f"{Path(suspension).stem}_{drive_file.stem}_{stamp}"
    road = spec.road_class or "custom"
    return f"{Path(suspension).stem}_{road}_{spec.speed_mps * 3.6:g}kmh_s{seed}_{stamp}"


def road_source(spec: Any, seed: int) -> dict[str, str]:
    """The metadata naming a generated road (a ``vbench_core.road.RoadSpec``)."""
    return {
        "road": spec.label(),
        "road_class": spec.road_class or "",
        "gd_n0_m3": repr(spec.gd_n0_m3),
        "speed_kmh": repr(spec.speed_mps * 3.6),
        "duration_s": repr(spec.duration_s),
        "seed": str(seed),
        "method": spec.method,
        "highpass_hz": repr(spec.highpass_hz or 0.0),
        "band_cpm": f"{spec.n_lo!r}-{spec.n_hi!r}",
    }


def road_params(
    spec: Any, seed: int, fs_hz: int, ramp_in_s: float, ramp_out_s: float
) -> dict[str, Any]:
    """The road node's parameters that rebuild this very road (speed in km/h, band in
    cycles/m, ramps in s)."""
    return {
        "road_class": spec.road_class or "",
        "gd_n0_m3": spec.gd_n0_m3 if not spec.road_class else 0.0,
        "waviness": spec.waviness,
        "speed_kmh": spec.speed_mps * 3.6,
        "duration_s": spec.duration_s,
        "seed": seed,
        "method": spec.method,
        "fs_hz": fs_hz,
        "highpass_hz": spec.highpass_hz or 0.0,
        "band_lo_cpm": spec.n_lo,
        "band_hi_cpm": spec.n_hi,
        "ramp_in_s": ramp_in_s,
        "ramp_out_s": ramp_out_s,
    }


def drive_source(drive: Any, path: str, seed: int) -> dict[str, str]:
    """The metadata naming a drive file (a ``vbench_core.drive`` drive) by path and SHA-256."""
    return {
        "road": drive.label(),
        "drive_file": path,
        "drive_sha256": drive.sha256,
        "drive_file_fs_hz": repr(drive.file_fs_hz),
        "seed": str(seed),
    }


def drive_params(
    drive: Any, path: str, seed: int, fs_hz: int, ramp_in_s: float, ramp_out_s: float
) -> dict[str, Any]:
    """The road node's parameters of a drive-file run: it reads the file and checks its SHA."""
    return {
        "drive_file": path,
        "drive_sha256": drive.sha256,
        "seed": seed,
        "fs_hz": fs_hz,
        "ramp_in_s": ramp_in_s,
        "ramp_out_s": ramp_out_s,
    }


def run_mode(hardware: bool, realtime: bool) -> str:
    """The run's mode as its metadata names it."""
    if hardware:
        return "hardware"
    return "sim realtime" if realtime else "sim accelerated lockstep"


def run_info(
    configs: tuple[Any, Any, Any, Any],
    profile: Any,
    source: dict[str, str],
    limits: dict[str, Any],
    *,
    envelope_file: Path | None,
    fs_hz: int,
    ramp_s: tuple[float, float],
    hardware: bool,
    realtime: bool,
    lead_s: float,
) -> dict[str, str]:
    """The run metadata (a string map) of a run of ``profile`` (a road or a drive, described by
    ``source``).

    Args:
        configs: the loaded suspension, vehicle, actuator and sensors (``vbench_physics``).
        profile: the road or drive played (its ``n_samples``).
        source: the metadata naming the road or drive.
        limits: the suspension's predicted pressures (Pa) and limits, JSON-encoded here.
        envelope_file: the envelope YAML, or None for the shipped one.
        fs_hz: sample rate (Hz).
        ramp_s: ramp-in and ramp-out (s).
        hardware, realtime: the run's mode.
        lead_s: the hardware setpoint lead (s), recorded on hardware only.

    Returns:
        configs as played, samples, tyre, software, mode, limits and the ROS domain.
    """
    susp, veh, act, sen = configs
    info = {
        "suspension": susp.name,
        "suspension_type": susp.type,
        "suspension_yaml": susp.source_text,
        "vehicle_yaml": veh.source_text,
        "actuator_yaml": act.source_text,
        "sensors_yaml": sen.source_text,
        "envelope_yaml": Path(envelope_file).read_text()
        if envelope_file
        else envelope.DEFAULT_ENVELOPE.read_text(),
        **source,
        "fs_hz": str(fs_hz),
        "ramp_in_samples": str(ramp_samples(ramp_s[0], fs_hz)),
        "ramp_out_samples": str(ramp_samples(ramp_s[1], fs_hz)),
        "run_samples": str(profile.n_samples),
        "tyre_stiffness_n_per_m": repr(veh.tyre_stiffness_n_per_m),
        "tyre_damping_n_s_per_m": repr(veh.tyre_damping_n_s_per_m),
        "software": git_describe(),
        "start_time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "start_ns": str(time.time_ns()),
        "mode": run_mode(hardware, realtime),
        **{k: json.dumps(v) for k, v in limits.items()},
        "limits_source": "model prediction (the bench measures no chamber pressure)"
        if hardware
        else "the simulated bench's kernel on the played setpoints (the run's own physics)",
        **network_info(),
    }
    if hardware:
        info["setpoint_lead_s"] = repr(lead_s)
    return info
