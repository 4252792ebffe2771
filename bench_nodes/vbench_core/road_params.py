"""The road node's parameters: names, types, defaults and checks (pure; no ROS).

:class:`RoadNodeParams` is the one list of the road node's ROS parameters. The node declares
:meth:`RoadNodeParams.declarations` (each default's type is the parameter's type) and builds the
dataclass from the declared values with :meth:`RoadNodeParams.from_values`, which checks them.
:func:`road_source` and :func:`prepare` turn them into the profile to play and its pre-flight.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from vbench_core import contract, iso8608
from vbench_core.drive import Drive, load_drive, require_drive
from vbench_core.envelope import Envelope, Preflight, require
from vbench_core.errors import VbenchError
from vbench_core.motion import raised_cosine_motion
from vbench_core.road import RoadProfile, generate, make_spec

ANSWER_TOPICS = {"feedback": contract.ACTUATOR_FEEDBACK, "safety": contract.SAFETY_CHECKED}
"""``answer_topic``: the topic whose stamps answer the setpoints sent."""


@dataclass(frozen=True)
class RoadNodeParams:
    """The road node's parameters (see ``bench_nodes.road_node`` for what they do)."""

    road_class: str = "D"
    gd_n0_m3: float = 0.0
    waviness: float = 2.0
    speed_kmh: float = 10.0
    duration_s: float = 200.0
    seed: int = 1
    method: str = "spectral"
    fs_hz: int = contract.SAMPLE_RATE_HZ
    highpass_hz: float = 0.1
    band_lo_cpm: float = iso8608.BAND_CPM[0]
    band_hi_cpm: float = iso8608.BAND_CPM[1]
    ramp_in_s: float = 2.0
    ramp_out_s: float = 2.0
    stop_ramp_s: float = 2.0
    estop_ramp_s: float = 0.5
    envelope_file: str = ""
    rate: float = 1.0
    min_subscribers: int = 1
    subscriber_timeout_s: float = 120.0  # a first run compiles the kernel (numba)
    flow_window: int = 0
    recorder_lead: int = 5000
    wait_recorder: bool = False
    answer_topic: str = "feedback"
    gate_window: int = 0
    wait_bench: bool = False
    bench_stream_subscribers: int = 0  # readers the bench's streams must have matched
    drive_file: str = ""
    drive_sha256: str = ""
    lead_s: float = 0.0
    motion_amplitude_m: float = 0.0  # > 0: play vbench_core.motion, not a road
    motion_period_s: float = 2.0

    @classmethod
    def declarations(cls) -> list[tuple[str, Any]]:
        """``(name, default)`` pairs for ``Node.declare_parameters``, in declaration order."""
        return [(f.name, f.default) for f in fields(cls)]

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> RoadNodeParams:
        """The parameters from the declared values (name: value), checked.

        Raises:
            VbenchError: a rate <= 0, a negative window, an unknown ``answer_topic``, a
                ``lead_s`` outside [0, 10] s, or a lead on a gated road.
        """
        p = cls(**{f.name: values[f.name] for f in fields(cls)})
        if not float(p.rate) > 0.0:
            raise VbenchError(f"rate must be > 0, got {float(p.rate)!r}")
        for key in ("flow_window", "gate_window"):
            if int(values[key]) < 0:
                raise VbenchError(f"{key} must be >= 0, got {values[key]}")
        if p.answer_topic not in ANSWER_TOPICS:
            raise VbenchError(
                f"answer_topic must be one of {', '.join(ANSWER_TOPICS)}, got {p.answer_topic!r}"
            )
        if not 0.0 <= float(p.lead_s) <= 10.0:
            raise VbenchError(f"lead_s must be in [0, 10] s, got {float(p.lead_s)!r}")
        if p.lead_s and p.window:
            raise VbenchError(
                "lead_s (play stamps on the bench's clock) needs an ungated road "
                "(flow_window = gate_window = 0)"
            )
        return p

    @property
    def window(self) -> int:
        """Samples that may await their answer: the flow window, else the gate window (0: the
        road is not gated)."""
        return int(self.flow_window) or int(self.gate_window)


def road_source(p: RoadNodeParams) -> RoadProfile:
    """The profile the node plays, from its parameters: the generated ISO 8608 road, or the
    test motion of ``vbench bench check --move`` when ``motion_amplitude_m`` > 0.

    Everything downstream (pre-flight, ramps, tapers, guard, stamps) takes a
    :class:`RoadProfile`, i.e. the record's ``w_m``, ``w_dot_mps`` and what precedes and
    follows it; another source of samples (a drive file) plugs in here.
    """
    fs_hz = int(p.fs_hz)
    if p.motion_amplitude_m > 0.0:
        return raised_cosine_motion(p.motion_amplitude_m, p.motion_period_s, p.duration_s, fs_hz)
    spec = make_spec(
        road_class=p.road_class or None,
        gd_n0_m3=p.gd_n0_m3 or None,
        speed_kmh=p.speed_kmh,
        duration_s=p.duration_s,
        waviness=p.waviness,
        method=p.method,
        highpass_hz=p.highpass_hz or None,
        n_lo=p.band_lo_cpm,
        n_hi=p.band_hi_cpm,
    )
    return generate(spec, fs_hz, int(p.seed))


def prepare(p: RoadNodeParams, env: Envelope) -> tuple[RoadProfile | Drive, Preflight, str]:
    """The profile to play (a drive file's, else :func:`road_source`'s), its pre-flight against
    the envelope, and a one-line label for the log.

    Raises:
        VbenchError: the drive file changed since the run was prepared (``drive_sha256``), or
            the profile fails pre-flight.
    """
    fs_hz = int(p.fs_hz)
    if p.drive_file:  # a drive file instead of the generated road (vbench_core.drive)
        drive = load_drive(p.drive_file, fs_hz)
        if p.drive_sha256 and drive.sha256 != p.drive_sha256:
            raise VbenchError(
                f"drive file '{p.drive_file}' changed since the run was prepared (SHA-256 differs)"
            )
        return drive, require_drive(drive, env, p.ramp_in_s, p.ramp_out_s), drive.label()
    profile = road_source(p)  # the samples to play (w, w_dot): the one seam
    sp = profile.spec
    label = (
        f"raised-cosine motion {p.motion_amplitude_m * 1e3:g} mm, {p.motion_period_s:g} s"
        if p.motion_amplitude_m > 0.0
        else f"{sp.label()}, seed {p.seed}, {sp.method}"
    )
    return profile, require(profile, env, p.ramp_in_s, p.ramp_out_s), label
