"""Sensor models of the bench (pure numpy): accelerometer, pull-wire and pull-rod.

Each reading is what the real sensor reports, in SI units: the true quantity plus mounting
offset and white noise, then saturated at the range and quantised by the ADC. A saturated
sample is flagged, never silently clipped. Noise comes from a seeded stream drawn in fixed
chunks, so a node that reads one sample at a time sees exactly the batch's noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vbench_core.yamlconfig import read_yaml, validate
from vbench_physics.vehicle import CONFIG_DIR

CHUNK = 4096
N_CHANNELS = 5  # accel x, y, z, wire, rod
SENSOR_SEED_OFFSET = 0x5E5501  # sensor noise stream = road seed + this (documented, fixed)


@dataclass(frozen=True)
class Sensors:
    """Sensor settings (SI units)."""

    accel_range_mps2: float
    accel_noise_density_mps2_per_rthz: float
    accel_adc_bits: float
    wire_range_m: float
    wire_offset_m: float
    wire_noise_m: float
    wire_adc_bits: float
    rod_range_m: float
    rod_offset_m: float
    rod_noise_m: float
    rod_adc_bits: float
    source_text: str = ""


SCHEMA = {
    "accel_range_mps2": (1.0, 2000.0),
    "accel_noise_density_mps2_per_rthz": (0.0, 1.0),
    "accel_adc_bits": (8.0, 32.0),
    "wire_range_m": (0.01, 5.0),
    "wire_offset_m": (0.0, 5.0),
    "wire_noise_m": (0.0, 0.01),
    "wire_adc_bits": (8.0, 32.0),
    "rod_range_m": (0.01, 5.0),
    "rod_offset_m": (0.0, 5.0),
    "rod_noise_m": (0.0, 0.01),
    "rod_adc_bits": (8.0, 32.0),
}


def load_sensors(path: str | Path | None = None) -> Sensors:
    """Load a sensors YAML (default: shipped)."""
    p = Path(path) if path else CONFIG_DIR / "sensors.yaml"
    data, text = read_yaml(p, "sensors")
    return Sensors(**validate(data, SCHEMA, str(p), "sensors"), source_text=text)


class NoiseStream:
    """Unit normal noise, N_CHANNELS per sample, drawn in chunks of CHUNK samples."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed + SENSOR_SEED_OFFSET)
        self.buf = np.empty((0, N_CHANNELS))
        self.i = 0

    def take(self, n: int) -> np.ndarray:
        """The next n samples of noise, shape (n, N_CHANNELS)."""
        out = np.empty((n, N_CHANNELS))
        got = 0
        while got < n:
            if self.i >= self.buf.shape[0]:
                self.buf = self.rng.standard_normal((CHUNK, N_CHANNELS))
                self.i = 0
            m = min(n - got, self.buf.shape[0] - self.i)
            out[got : got + m] = self.buf[self.i : self.i + m]
            self.i += m
            got += m
        return out


@dataclass(frozen=True)
class Readings:
    """Sensor readings (n samples): raw = before the ADC, value = what the sensor reports."""

    accel_raw_mps2: np.ndarray  # (n, 3) x, y, z
    accel_mps2: np.ndarray  # (n, 3)
    accel_saturated: np.ndarray  # (n,) bool, any axis
    wire_raw_m: np.ndarray
    wire_m: np.ndarray
    wire_saturated: np.ndarray
    rod_raw_m: np.ndarray
    rod_m: np.ndarray
    rod_saturated: np.ndarray


def _adc(x: np.ndarray, lo: float, hi: float, bits: float) -> tuple[np.ndarray, np.ndarray]:
    lsb = (hi - lo) / 2.0**bits
    sat = (x < lo) | (x > hi)
    q = lo + np.round((np.clip(x, lo, hi) - lo) / lsb) * lsb
    return q, sat


@dataclass(frozen=True)
class Reading:
    """One sample's readings in plain floats (as :class:`Readings`, without the raw values)."""

    accel_mps2: tuple[float, float, float]  # x, y, z
    accel_saturated: bool  # any axis
    wire_m: float
    wire_saturated: bool
    rod_m: float
    rod_saturated: bool


def accel_noise_sd(s: Sensors, fs_hz: float) -> float:
    """Standard deviation (m/s^2) of the accelerometer's white noise sampled at ``fs_hz``: its
    density over the Nyquist band."""
    return s.accel_noise_density_mps2_per_rthz * math.sqrt(fs_hz / 2.0)


def _adc_one(x: float, lo: float, hi: float, bits: float) -> tuple[float, bool]:
    """:func:`_adc` of one value, bit for bit: Python's ``round`` is numpy's (half to even)."""
    lsb = (hi - lo) / 2.0**bits
    return lo + round((min(max(x, lo), hi) - lo) / lsb) * lsb, x < lo or x > hi


def read_one(
    s: Sensors, fs_hz: float, accel_z: float, defl_m: float, tyre_m: float, noise: np.ndarray
) -> Reading:
    """:func:`read` for one sample with unit ``noise`` (5,), in plain floats and bit for bit
    the same values: the bench node's per-sample call (numpy on one-element arrays cost about
    30 us a sample, 30 times the physics step)."""
    sd_a = accel_noise_sd(s, fs_hz)
    n0, n1, n2, n3, n4 = noise.tolist()
    r = s.accel_range_mps2
    bits = s.accel_adc_bits
    ax, sx = _adc_one(0.0 + sd_a * n0, -r, r, bits)
    ay, sy = _adc_one(0.0 + sd_a * n1, -r, r, bits)
    az, sz = _adc_one(accel_z + sd_a * n2, -r, r, bits)
    wire, ws = _adc_one(
        s.wire_offset_m + defl_m + s.wire_noise_m * n3, 0.0, s.wire_range_m, s.wire_adc_bits
    )
    rod, rs = _adc_one(
        s.rod_offset_m + tyre_m + s.rod_noise_m * n4, 0.0, s.rod_range_m, s.rod_adc_bits
    )
    return Reading((ax, ay, az), sx or sy or sz, wire, ws, rod, rs)


def read(
    s: Sensors,
    fs_hz: float,
    accel_z: np.ndarray,
    defl_m: np.ndarray,
    tyre_m: np.ndarray,
    noise: np.ndarray,
) -> Readings:
    """Sensor readings for true sprung acceleration (m/s^2), suspension extension
    ``x_s - x_u`` (m) and tyre extension ``x_u - x_a`` (m), with unit ``noise`` (n, 5)."""
    sd_a = accel_noise_sd(s, fs_hz)
    acc = np.zeros((accel_z.size, 3))
    acc[:, 2] = accel_z
    acc += sd_a * noise[:, :3]
    r = s.accel_range_mps2
    acc_q, acc_sat = _adc(acc, -r, r, s.accel_adc_bits)
    wire = s.wire_offset_m + defl_m + s.wire_noise_m * noise[:, 3]
    wire_q, wire_sat = _adc(wire, 0.0, s.wire_range_m, s.wire_adc_bits)
    rod = s.rod_offset_m + tyre_m + s.rod_noise_m * noise[:, 4]
    rod_q, rod_sat = _adc(rod, 0.0, s.rod_range_m, s.rod_adc_bits)
    return Readings(acc, acc_q, acc_sat.any(axis=1), wire, wire_q, wire_sat, rod, rod_q, rod_sat)
