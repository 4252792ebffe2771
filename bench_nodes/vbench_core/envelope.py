"""The servo actuator envelope, pre-flight checks of a drive profile, and the per-sample guard.

Pure numpy, no ROS. The envelope is data (``config/envelope.yaml``): the paper's actuator
(section 2.6.1) has a +/-100 mm stroke, a 0.1-200 Hz band and at least 100 kN of dynamic force.

Velocity and acceleration are not in the paper; :func:`derive_limits` derives them from the
rated force, the moving mass and a typical 100 kN servo-hydraulic actuator's data (the YAML
cites them). A valve-controlled actuator delivers load pressure ``P_L = F / A`` only by giving
up valve pressure drop: with a symmetric valve on a double-ended (equal-area) piston,
``|v| A = Q_R sqrt((P_s - sign(v) P_L) / dP_R)``, ``Q_R`` the valve's rated flow at its rated
drop ``dP_R``. Hence:

* piston area ``A = F_rated / (2/3 P_s)``: the rated dynamic force is delivered with one third
  of the supply pressure left across the valve (the valve-sizing rule of Moog's servovalve
  guide), and the stall force is ``A P_s = 1.5 F_rated``;
* no-load velocity ``v_nl = Q_R sqrt(P_s / dP_R) / A`` (``velocity_mps``, the hard ceiling);
* the force-velocity limit ``(v / v_nl)^2 <= 1 - sign(v) F / F_stall`` (checked per sample);
  the rated force is still available up to ``v_nl / sqrt(3)``;
* acceleration ``a = (F_rated - W) / m_p``, ``W`` the static weight of the rig and ``m_p`` the
  mass rigidly moved by the rod (piston, rod, platen). The unsprung and sprung masses sit behind
  the tyre spring and reach the rod only through it: at low frequency the whole 2800 kg moves
  (but there the stroke bounds acceleration to (2 pi f)^2 x 0.1 m, 3.9 m/s^2 at 1 Hz), above
  the wheel-hop frequency (7 Hz) they barely move. What the tyre and masses cost in force at
  each frequency is the force check's job, with the same quarter-car.

The force check runs the played profile through a linear quarter-car on the bench (nominal
suspension, the bench's tyre, Table 1 masses) in the frequency domain:
``F = (m_s + m_u + m_p) g + m_p a + k_t (w - x_u) + c_t (w' - x_u')``, with ``m_p`` the actuator's
own moving mass. Content below the actuator's rated band (0.1 Hz) is reported as a warning, not
refused: a position-controlled servo-hydraulic actuator follows quasi-static motion, and what
such content really costs, stroke, is checked directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from vbench_core.errors import ConfigError, PreflightError
from vbench_core.iso8608 import CLASSES, GD_N0_M3
from vbench_core.playback import played
from vbench_core.road import RoadProfile, RoadSpec, generate
from vbench_core.yamlconfig import read_yaml, validate

G_MPS2 = 9.80665
DEFAULT_ENVELOPE = Path(__file__).with_name("config") / "envelope.yaml"


@dataclass(frozen=True)
class Envelope:
    """Actuator limits (SI units)."""

    stroke_m: float  # +/- from neutral
    velocity_mps: float
    acceleration_mps2: float
    force_n: float
    band_lo_hz: float
    band_hi_hz: float
    max_out_of_band_fraction: float  # share of road variance allowed above the band
    sprung_mass_kg: float
    unsprung_mass_kg: float
    platen_mass_kg: float
    tyre_stiffness_n_per_m: float
    tyre_damping_n_s_per_m: float
    nominal_suspension_stiffness_n_per_m: float
    nominal_suspension_damping_n_s_per_m: float
    stall_load_n: float | None = None  # A P_s; None: no force-velocity check


_RANGES: dict[str, tuple[float, float]] = {
    "stroke_m": (1e-3, 1.0),
    "velocity_mps": (1e-3, 10.0),
    "acceleration_mps2": (1e-2, 1000.0),
    "force_n": (1.0, 1e7),
    "band_lo_hz": (0.0, 100.0),
    "band_hi_hz": (1.0, 5000.0),
    "max_out_of_band_fraction": (0.0, 1.0),
    "sprung_mass_kg": (1.0, 1e5),
    "unsprung_mass_kg": (1.0, 1e4),
    "platen_mass_kg": (0.0, 1e4),
    "tyre_stiffness_n_per_m": (1e3, 1e8),
    "tyre_damping_n_s_per_m": (0.0, 1e6),
    "nominal_suspension_stiffness_n_per_m": (1e2, 1e8),
    "nominal_suspension_damping_n_s_per_m": (0.0, 1e6),
    "stall_load_n": (1.0, 1e7),
}
_OPTIONAL: dict[str, Any] = {"stall_load_n": None}


@dataclass(frozen=True)
class DerivedLimits:
    """Actuator limits derived from its data (SI units); see the module docstring."""

    piston_area_m2: float
    stall_load_n: float
    no_load_velocity_mps: float
    rated_force_velocity_mps: float
    acceleration_mps2: float


def derive_limits(
    rated_force_n: float,
    supply_pressure_pa: float,
    valve_rated_flow_m3_per_s: float,
    valve_rated_drop_pa: float,
    moving_mass_kg: float,
    static_load_n: float,
) -> DerivedLimits:
    """Velocity and acceleration limits of a valve-controlled actuator (module docstring).

    Args:
        rated_force_n: rated dynamic force, delivered at 2/3 of the supply pressure (N).
        supply_pressure_pa: hydraulic supply pressure P_s (Pa).
        valve_rated_flow_m3_per_s: servo valve rated flow Q_R (m^3/s) at ``valve_rated_drop_pa``.
        valve_rated_drop_pa: the total valve drop at which Q_R is rated (Pa; 1000 psi typically).
        moving_mass_kg: mass rigidly moved by the rod (kg).
        static_load_n: static weight the actuator carries (N).

    Returns:
        Piston area, stall force, no-load velocity, the velocity up to which the rated force is
        available, and the rigid-body acceleration limit.
    """
    area = rated_force_n / (2.0 / 3.0 * supply_pressure_pa)
    v_nl = valve_rated_flow_m3_per_s * math.sqrt(supply_pressure_pa / valve_rated_drop_pa) / area
    return DerivedLimits(
        piston_area_m2=area,
        stall_load_n=area * supply_pressure_pa,
        no_load_velocity_mps=v_nl,
        rated_force_velocity_mps=v_nl / math.sqrt(3.0),
        acceleration_mps2=(rated_force_n - static_load_n) / moving_mass_kg,
    )


def valve_margin(v_mps: np.ndarray, force_n: np.ndarray, env: Envelope) -> np.ndarray:
    """Per sample, ``1 - sign(v) F / F_stall - (v / v_nl)^2`` (dimensionless): < 0 where the
    servo valve cannot pass the flow for velocity ``v`` while the piston carries force ``F``
    (N). All ones when the envelope has no stall force."""
    v = np.asarray(v_mps, dtype=float)
    if env.stall_load_n is None:
        return np.ones_like(v)
    f = np.asarray(force_n, dtype=float)
    s = np.where(v == 0.0, np.sign(f), np.sign(v))  # at rest the valve holds |F| <= F_stall
    return 1.0 - s * f / env.stall_load_n - (v / env.velocity_mps) ** 2


def valve_force_n(v_mps: float, env: Envelope) -> float:
    """Largest force (N) in the direction of motion the valve allows at velocity ``v_mps``."""
    if env.stall_load_n is None:
        return math.inf
    return env.stall_load_n * (1.0 - (v_mps / env.velocity_mps) ** 2)


def load_envelope(path: str | Path | None = None) -> Envelope:
    """Load and validate an envelope YAML file (defaults to the shipped one).

    Raises:
        ConfigError: naming the file and the key, for a missing, unreadable or bad file.
    """
    p = Path(path) if path is not None else DEFAULT_ENVELOPE
    data, _ = read_yaml(p, "envelope")
    return envelope_from_dict(data, str(p))


def envelope_from_dict(data: Any, source: str = "<envelope>") -> Envelope:
    """Validate a mapping as an :class:`Envelope`; errors name ``source`` and the key."""
    env = Envelope(**validate(data, dict(_RANGES), source, "envelope", _OPTIONAL))
    if env.band_lo_hz >= env.band_hi_hz:
        raise ConfigError(f"envelope file '{source}': band_lo_hz must be below band_hi_hz")
    if env.stall_load_n is not None and env.stall_load_n < env.force_n:
        raise ConfigError(f"envelope file '{source}': stall_load_n must be at least force_n")
    return env


@dataclass(frozen=True)
class Preflight:
    """What a played profile demands of the actuator, and whether the envelope allows it."""

    peak_stroke_m: float
    peak_stroke_t_s: float
    peak_velocity_mps: float
    peak_velocity_t_s: float
    peak_accel_mps2: float
    peak_force_n: float
    below_band_fraction: float
    above_band_fraction: float
    violations: tuple[str, ...]
    warnings: tuple[str, ...]

    @property
    def ok(self) -> bool:
        """True when nothing leaves the envelope."""
        return not self.violations


def check(
    profile: RoadProfile, env: Envelope, ramp_in_s: float = 2.0, ramp_out_s: float = 2.0
) -> Preflight:
    """Check the whole played profile (ramp-in, record, ramp-out) against ``env``.

    Times in the result and in the messages are on the played clock: t = 0 at the first sample
    of ramp-in.
    """
    fs = profile.fs_hz
    w, wd, _ = played(profile, ramp_in_s, ramp_out_s)
    acc = np.gradient(wd, 1.0 / fs)
    i_w, i_v = int(np.argmax(np.abs(w))), int(np.argmax(np.abs(wd)))
    peak_w, peak_v, peak_a = float(abs(w[i_w])), float(abs(wd[i_v])), float(np.max(np.abs(acc)))
    f_act = actuator_force(w, fs, env)
    force = float(np.max(np.abs(f_act)))
    # above v_nl the velocity check speaks; below it, the valve's force-velocity limit
    margin = np.where(np.abs(wd) > env.velocity_mps, np.inf, valve_margin(wd, f_act, env))
    i_m = int(np.argmin(margin))
    below, above = _out_of_band(profile.w_m, fs, env)
    v: list[str] = []
    if peak_w > env.stroke_m:
        v.append(
            f"peak stroke {peak_w * 1e3:.1f} mm at t={i_w / fs:.2f} s exceeds "
            f"+/-{env.stroke_m * 1e3:.0f} mm by {(peak_w - env.stroke_m) * 1e3:.1f} mm"
        )
    if peak_v > env.velocity_mps:
        v.append(
            f"peak velocity {peak_v:.3f} m/s at t={i_v / fs:.2f} s exceeds "
            f"{env.velocity_mps:g} m/s by {peak_v - env.velocity_mps:.3f} m/s"
        )
    if peak_a > env.acceleration_mps2:
        v.append(
            f"peak acceleration {peak_a:.1f} m/s^2 exceeds {env.acceleration_mps2:g} m/s^2 "
            f"by {peak_a - env.acceleration_mps2:.1f} m/s^2"
        )
    if force > env.force_n:
        v.append(f"estimated force {force / 1e3:.1f} kN exceeds {env.force_n / 1e3:g} kN")
    if margin[i_m] < 0.0:
        vi = float(wd[i_m])
        v.append(
            f"servo valve: {abs(f_act[i_m]) / 1e3:.1f} kN at {abs(vi):.3f} m/s "
            f"(t={i_m / fs:.2f} s) exceeds the {max(valve_force_n(vi, env), 0.0) / 1e3:.1f} kN "
            f"the valve delivers at that speed"
        )
    warn: list[str] = []
    if below > env.max_out_of_band_fraction:
        warn.append(
            f"{below:.0%} of the played road variance lies below the actuator rated band "
            f"({env.band_lo_hz:g} Hz); it costs stroke, which is checked"
        )
    if above > env.max_out_of_band_fraction:
        v.append(
            f"{above:.0%} of the road variance lies above the actuator band "
            f"({env.band_hi_hz:g} Hz; allowed {env.max_out_of_band_fraction:.0%})"
        )
    return Preflight(
        peak_w, i_w / fs, peak_v, i_v / fs, peak_a, force, below, above, tuple(v), tuple(warn)
    )


def actuator_force(w_m: np.ndarray, fs_hz: int, env: Envelope) -> np.ndarray:
    """Actuator force (N) for a played displacement that starts and ends at rest.

    Linear quarter-car on the bench, solved per frequency bin; the record is treated as one
    period, which is exact in the limit because it starts and ends at zero with zero velocity.
    """
    n = w_m.size
    om = 2.0 * np.pi * np.fft.rfftfreq(n, 1.0 / fs_hz)
    s = 1j * om
    wf = np.fft.rfft(w_m)
    ms, mu, mp = env.sprung_mass_kg, env.unsprung_mass_kg, env.platen_mass_kg
    zs = env.nominal_suspension_stiffness_n_per_m + s * env.nominal_suspension_damping_n_s_per_m
    zt = env.tyre_stiffness_n_per_m + s * env.tyre_damping_n_s_per_m
    # [ms s^2 + zs, -zs; -zs, mu s^2 + zs + zt] [xs; xu] = [0; zt w]
    a11, a22 = ms * s**2 + zs, mu * s**2 + zs + zt
    xu = zt * wf * a11 / (a11 * a22 - zs * zs)
    f_dyn = np.fft.irfft(mp * s**2 * wf + zt * (wf - xu), n)
    return (ms + mu + mp) * G_MPS2 + f_dyn


def _out_of_band(w_m: np.ndarray, fs: int, env: Envelope) -> tuple[float, float]:
    x = w_m - w_m.mean()
    p = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(x.size, 1.0 / fs)
    total = float(p[1:].sum())
    if total <= 0.0:
        return 0.0, 0.0
    return float(p[1:][f[1:] < env.band_lo_hz].sum() / total), float(
        p[1:][f[1:] > env.band_hi_hz].sum() / total
    )


def suggest(
    spec: RoadSpec, fs_hz: int, seed: int, env: Envelope, ramp_in_s: float, ramp_out_s: float
) -> list[str]:
    """Changes that would make this road fit, found by trying them (same seed)."""

    def fits(s: RoadSpec) -> bool:
        return check(generate(s, fs_hz, seed), env, ramp_in_s, ramp_out_s).ok

    hp0 = spec.highpass_hz or 0.0
    corners = [hp for hp in (env.band_lo_hz, 0.15, 0.2, 0.3, 0.5, 1.0) if hp > hp0 and hp > 0]
    out: list[str] = []
    for hp in corners:
        if fits(replace(spec, highpass_hz=hp)):
            out.append(f"a high-pass corner of {hp:g} Hz (--highpass-hz {hp:g})")
            break
    hp_base = max(hp0, env.band_lo_hz) or None
    # The highest lower speed that fits, with the first high-pass (from the current one up)
    # that fits its stroke: velocity falls with speed, stroke does not, so both are tried.
    found = False
    for kmh in (35, 30, 25, 20, 15, 10, 7.5, 5):
        u = kmh / 3.6
        if u >= spec.speed_mps:
            continue
        for hp in (hp_base, *[c for c in corners if c > (hp_base or 0.0)]):
            if fits(replace(spec, speed_mps=u, highpass_hz=hp)):
                extra = f" --highpass-hz {hp:g}" if hp and hp != spec.highpass_hz else ""
                out.append(f"a lower speed of {kmh:g} km/h (--speed-kmh {kmh:g}{extra})")
                found = True
                break
        if found:
            break
    if spec.road_class:
        for c in reversed(CLASSES[: CLASSES.index(spec.road_class)]):
            if fits(replace(spec, road_class=c, gd_n0_m3=GD_N0_M3[c])):
                out.append(f"a smoother road class {c} (--class {c})")
                break
    return out


def require(
    profile: RoadProfile, env: Envelope, ramp_in_s: float = 2.0, ramp_out_s: float = 2.0
) -> Preflight:
    """Run :func:`check` and raise :class:`PreflightError` with the fixes when it fails."""
    result = check(profile, env, ramp_in_s, ramp_out_s)
    if not result.ok:
        fixes = suggest(profile.spec, profile.fs_hz, profile.seed, env, ramp_in_s, ramp_out_s)
        fix = "; would fit: " + ", or ".join(fixes) if fixes else "; no simple fix found"
        raise PreflightError(
            f"pre-flight refused {profile.spec.label()}: " + "; ".join(result.violations) + fix
        )
    return result


class EnvelopeGuard:
    """Last line of defence in the road node: no sent setpoint ever leaves the envelope.

    Each sample is clamped to the stroke, its step from the previous sample is limited to the
    velocity limit, and its velocity field is clamped. ``apply`` reports whether it had to act;
    the node then trips and tapers out.
    """

    def __init__(self, env: Envelope, fs_hz: int) -> None:
        self.env = env
        self.max_step_m = env.velocity_mps / fs_hz
        self.prev_m = 0.0

    def apply(self, w_m: float, w_dot_mps: float) -> tuple[float, float, bool]:
        """Return the (possibly limited) position and velocity, and whether limiting acted."""
        e = self.env
        acted = abs(w_m) > e.stroke_m or abs(w_dot_mps) > e.velocity_mps
        w = min(max(w_m, -e.stroke_m), e.stroke_m)
        step = w - self.prev_m
        if abs(step) > self.max_step_m:
            acted = True
            w = self.prev_m + math.copysign(self.max_step_m, step)
        v = min(max(w_dot_mps, -e.velocity_mps), e.velocity_mps)
        self.prev_m = w
        return w, v, acted
