"""How far an RMS from the sensor readings may lie from the true states' (derived, not measured).

A measured RMS of x + n (n white, independent of x, variance s2) over N samples is within
(s2 + 6 rms s / sqrt(N)) / (2 rms) of the true RMS: the noise power plus a 3-sigma cross term.
s2 = noise density^2 fs/2 + q^2/12 for the accelerometer, wire noise^2 + q^2/12 for the
pull-wire, q = range / 2^bits. The tyre load adds k_t and c_t times the rod's noise (the rate
through the 30 Hz low-pass) and 0.2 % for that low-pass's cut of the tyre-deflection rate above
30 Hz (the true load has it); its spring term alone, k_t times the rod's noise.
"""

from __future__ import annotations

import math

from vbench_physics.sensors import load_sensors
from vbench_physics.vehicle import load_vehicle

KEYS = ("rms_accel", "rms_deflection", "rms_tyre_load", "rms_tyre_load_spring")


def noise_power(fs_hz: float = 1000.0) -> dict[str, float]:
    """s2 per indicator (SI units squared), from the shipped sensor and vehicle files."""
    sen = load_sensors(None)
    veh = load_vehicle()
    q_a = 2 * sen.accel_range_mps2 / 2**sen.accel_adc_bits
    sig_rod = math.hypot(sen.rod_noise_m, sen.rod_range_m / 2**sen.rod_adc_bits / math.sqrt(12))
    rate = sig_rod * 2 * math.pi * math.sqrt(2 * 30.0**3 / (3 * fs_hz))
    kt, ct = veh.tyre_stiffness_n_per_m, veh.tyre_damping_n_s_per_m
    return {
        "rms_accel": sen.accel_noise_density_mps2_per_rthz**2 * fs_hz / 2 + q_a**2 / 12,
        "rms_deflection": sen.wire_noise_m**2 + (sen.wire_range_m / 2**sen.wire_adc_bits) ** 2 / 12,
        "rms_tyre_load": (kt * sig_rod) ** 2 + (ct * rate) ** 2,
        "rms_tyre_load_spring": (kt * sig_rod) ** 2,  # k_t x the rod alone, no rate
    }


def tolerance(key: str, true_rms: float, n: int, fs_hz: float = 1000.0) -> float:
    """Largest |RMS from the readings - true RMS| for indicator ``key`` over ``n`` samples."""
    s2 = noise_power(fs_hz)[key]
    tol = (s2 + 6 * true_rms * math.sqrt(s2 / n)) / (2 * true_rms)
    return tol + (0.002 * true_rms if key == "rms_tyre_load" else 0.0)
