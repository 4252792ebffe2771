"""Drive signals for identification and transmissibility: log sine sweeps and band-limited noise.

Pure numpy, no ROS. Every generator returns ``(w_m, w_dot_mps)`` at ``fs_hz``, the velocity
exact (analytic for the sweep, ``j 2 pi f X(f)`` for the noise), so pre-flight sees the motion
that is played.

* :func:`log_sweep`: exponential sine sweep (Farina 2000), ``f(t) = f1 (f2 / f1) ** (t / T)``,
  phase ``2 pi f1 L (exp(t / L) - 1)`` with ``L = T / ln(f2 / f1)``. Its amplitude is given in
  displacement, velocity or acceleration (constant over the sweep, so displacement falls as
  ``1 / f`` or ``1 / f^2``) and is capped at every frequency to a share of the actuator's
  stroke, velocity and acceleration limits. Raised-cosine fades at both ends make it start
  and end at rest, so it joins itself when played as one period.
* :func:`multisine`: random-phase multisine on the record's FFT grid (Schroeder-free, seeded
  uniform phases), deterministic amplitudes with a displacement PSD ``~ f^-slope`` in the band
  and nothing outside, scaled to the RMS asked for. Periodic in the record length.
* :func:`pink_noise`: Gaussian noise with a ``1 / f`` PSD in the band (complex normal
  amplitudes on the FFT grid), scaled to the RMS asked for. Periodic in the record length.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from vbench_core.envelope import Envelope
from vbench_core.errors import ConfigError

Quantity = Literal["displacement", "velocity", "acceleration"]
LIMIT_SHARE = 0.8
"""Share of each actuator limit a sweep may use (the rest is margin for the ramps and fades)."""


def _positive(name: str, v: float) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
        raise ConfigError(f"{name} must be a finite number > 0, got {v!r}")
    return float(v)


def _band(f_lo: float, f_hi: float, fs_hz: int, duration_s: float) -> tuple[float, float]:
    lo, hi = _positive("band low frequency (Hz)", f_lo), _positive("band high frequency (Hz)", f_hi)
    if lo >= hi:
        raise ConfigError(f"the band needs low < high, got {lo:g} >= {hi:g} Hz")
    if hi >= fs_hz / 2.0:
        raise ConfigError(f"band top {hi:g} Hz is not below the Nyquist {fs_hz / 2:g} Hz")
    if lo < 2.0 / _positive("duration (s)", duration_s):
        raise ConfigError(
            f"a {duration_s:g} s record resolves nothing below {2.0 / duration_s:g} Hz; "
            f"lengthen it or raise the band's low frequency {lo:g} Hz"
        )
    return lo, hi


def sweep_amplitude_m(
    f_hz: np.ndarray, amplitude: float, quantity: Quantity, env: Envelope | None
) -> np.ndarray:
    """Displacement amplitude (m) of a sweep at ``f_hz``: the asked amplitude in ``quantity``
    (m, m/s or m/s^2), capped to LIMIT_SHARE of the envelope's stroke, velocity and
    acceleration."""
    om = 2.0 * np.pi * np.asarray(f_hz, dtype=float)
    power = {"displacement": 0, "velocity": 1, "acceleration": 2}[quantity]
    a = amplitude / om**power
    if env is not None:
        a = np.minimum.reduce(
            [
                a,
                np.full_like(a, LIMIT_SHARE * env.stroke_m),
                LIMIT_SHARE * env.velocity_mps / om,
                LIMIT_SHARE * env.acceleration_mps2 / om**2,
            ]
        )
    return a


def log_sweep(
    f_start_hz: float,
    f_stop_hz: float,
    duration_s: float,
    fs_hz: int,
    amplitude: float,
    quantity: Quantity = "displacement",
    env: Envelope | None = None,
    fade_s: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Exponential sine sweep from ``f_start_hz`` to ``f_stop_hz`` over ``duration_s``.

    Args:
        amplitude: in m, m/s or m/s^2 according to ``quantity``.
        env: the actuator envelope that caps the amplitude (None: no cap).
        fade_s: raised-cosine fade-in and fade-out (s).

    Returns:
        ``(w_m, w_dot_mps)``.

    Raises:
        ConfigError: on a bad band, duration, amplitude or fade.
    """
    f1, f2 = _band(f_start_hz, f_stop_hz, fs_hz, duration_s)
    amp = _positive("amplitude", amplitude)
    if quantity not in ("displacement", "velocity", "acceleration"):
        raise ConfigError(f"unknown sweep quantity {quantity!r}")
    if not 0.0 < fade_s <= duration_s / 4:
        raise ConfigError(f"fade must be in (0, {duration_s / 4:g}] s, got {fade_s!r}")
    n = round(duration_s * fs_hz)
    t = np.arange(n) / fs_hz
    big_l = duration_s / math.log(f2 / f1)
    phase = 2.0 * np.pi * f1 * big_l * (np.exp(t / big_l) - 1.0)
    f_t = f1 * np.exp(t / big_l)  # instantaneous frequency, d(phase)/dt / 2 pi
    fade = np.ones(n)
    m = round(fade_s * fs_hz)
    ramp = 0.5 * (1.0 - np.cos(np.pi * np.arange(m) / m))
    fade[:m], fade[n - m :] = ramp, ramp[::-1]
    a_t = sweep_amplitude_m(f_t, amp, quantity, env) * fade
    w = a_t * np.sin(phase)
    wd = np.gradient(a_t, 1.0 / fs_hz) * np.sin(phase) + a_t * 2.0 * np.pi * f_t * np.cos(phase)
    return w, wd


def _synthesise(
    spectrum: np.ndarray, f: np.ndarray, n: int, rms_m: float
) -> tuple[np.ndarray, ...]:
    w = np.fft.irfft(spectrum, n)
    scale = rms_m / float(np.std(w))
    return w * scale, np.fft.irfft(spectrum * (2j * np.pi * f), n) * scale


def multisine(
    f_lo_hz: float,
    f_hi_hz: float,
    duration_s: float,
    fs_hz: int,
    rms_m: float,
    seed: int,
    slope: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Random-phase multisine: every FFT line in ``[f_lo, f_hi]`` with PSD ``~ f^-slope``.

    Returns:
        ``(w_m, w_dot_mps)`` with RMS ``rms_m`` (m).
    """
    lo, hi = _band(f_lo_hz, f_hi_hz, fs_hz, duration_s)
    n = round(duration_s * fs_hz)
    f = np.fft.rfftfreq(n, 1.0 / fs_hz)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, f.size)
    inband = (f >= lo) & (f <= hi)
    amp = np.where(inband, np.maximum(f, lo) ** (-slope / 2.0), 0.0)
    return _synthesise(amp * np.exp(1j * phase), f, n, _positive("RMS (m)", rms_m))


def pink_noise(
    f_lo_hz: float, f_hi_hz: float, duration_s: float, fs_hz: int, rms_m: float, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian noise with a ``1 / f`` displacement PSD in ``[f_lo, f_hi]``, none outside.

    Returns:
        ``(w_m, w_dot_mps)`` with RMS ``rms_m`` (m).
    """
    lo, hi = _band(f_lo_hz, f_hi_hz, fs_hz, duration_s)
    n = round(duration_s * fs_hz)
    f = np.fft.rfftfreq(n, 1.0 / fs_hz)
    rng = np.random.default_rng(seed)
    z = rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)
    inband = (f >= lo) & (f <= hi)
    amp = np.where(inband, 1.0 / np.sqrt(np.maximum(f, lo)), 0.0)
    return _synthesise(amp * z, f, n, _positive("RMS (m)", rms_m))
