"""A small, slow test motion for a bench driver (pure numpy): ``vbench bench check --move``.

``w(t) = A (1 - cos(2 pi t / T)) / 2``: a raised cosine from rest to ``A`` and back every
``T`` seconds, so it starts and ends at exactly 0 m, 0 m/s, and its peak velocity
``pi A / T`` is tiny (1 mm over 2 s: 1.6 mm/s). It is returned as a periodic
:class:`vbench_core.road.RoadProfile`, so the road node plays it through the same pre-flight,
ramps, envelope guard, play stamps and safety chain as a road.
"""

from __future__ import annotations

import math

import numpy as np

from vbench_core.errors import ConfigError
from vbench_core.road import RoadProfile, RoadSpec

MAX_AMPLITUDE_M = 0.01
"""The largest test motion allowed (m): well inside any actuator envelope used here."""


def raised_cosine_motion(
    amplitude_m: float, period_s: float, duration_s: float, fs_hz: int
) -> RoadProfile:
    """The periodic test motion (``duration_s`` is rounded to whole periods).

    Raises:
        ConfigError: amplitude outside (0, MAX_AMPLITUDE_M] m, period outside [0.5, 60] s, or a
            duration shorter than one period.
    """
    if not (math.isfinite(amplitude_m) and 0.0 < amplitude_m <= MAX_AMPLITUDE_M):
        raise ConfigError(
            f"motion amplitude must be in (0, {MAX_AMPLITUDE_M * 1e3:g}] mm, "
            f"got {amplitude_m * 1e3:g} mm"
        )
    if not (math.isfinite(period_s) and 0.5 <= period_s <= 60.0):
        raise ConfigError(f"motion period must be in [0.5, 60] s, got {period_s:g} s")
    n_period = round(period_s * fs_hz)
    periods = round(duration_s / period_s)
    if periods < 1:
        raise ConfigError(f"motion duration {duration_s:g} s is shorter than its period")
    t = np.arange(n_period * periods) / fs_hz
    ph = 2.0 * np.pi * t / period_s
    w = 0.5 * amplitude_m * (1.0 - np.cos(ph))
    wd = 0.5 * amplitude_m * (2.0 * np.pi / period_s) * np.sin(ph)
    spec = RoadSpec(gd_n0_m3=0.0, speed_mps=1.0, duration_s=t.size / fs_hz)  # not a road
    return RoadProfile(spec, fs_hz, 0, w, wd, w, wd, 0, True)
