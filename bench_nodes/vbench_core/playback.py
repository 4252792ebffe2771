"""How a road profile is played on the actuator: ramps, stop tapers and the state machine.

Pure Python/numpy, no ROS. The road node calls :meth:`Player.next` once per sample.

States: ``idle -> ramp_in -> run -> ramp_out -> done``. Ramp-in plays the road that precedes
the record multiplied by a raised-cosine taper ``s(tau) = (1 - cos(pi tau)) / 2``; ramp-out plays
the road that follows it multiplied by ``1 - s``. Because ``s`` and ``s'`` vanish at both ends,
position and velocity are continuous everywhere and start and end at exactly zero. A stop
request (or an e-stop, or an envelope guard trip) tapers the *current* multiplier to zero over
the stop ramp, from wherever the run is; the road keeps playing under the taper, so the motion
stays smooth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from vbench_core.errors import ConfigError

if TYPE_CHECKING:  # the road module (scipy) is not imported by a driver's setpoint buffer
    from vbench_core.road import RoadProfile

MAX_RAMP_S = 20.0
"""Longest ramp or stop taper a profile supports (s); ``road.PAD_S`` covers two of them."""

State = Literal["idle", "ramp_in", "run", "ramp_out", "stopping", "done"]


def raised_cosine(tau: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """``s(tau)`` and ``ds/dtau`` of the raised-cosine taper, tau clipped to [0, 1]."""
    t = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    ds = np.where((t == 0.0) | (t == 1.0), 0.0, 0.5 * np.pi * np.sin(np.pi * t))  # exact ends
    return 0.5 * (1.0 - np.cos(np.pi * t)), ds


def ramp_samples(ramp_s: float, fs_hz: int, name: str = "ramp") -> int:
    """Samples in a ramp of ``ramp_s`` seconds (at least 1, at most MAX_RAMP_S)."""
    if not math.isfinite(ramp_s) or ramp_s <= 0.0 or ramp_s > MAX_RAMP_S:
        raise ConfigError(f"{name} must be in (0, {MAX_RAMP_S:g}] s, got {ramp_s!r}")
    return max(1, round(ramp_s * fs_hz))


@dataclass(frozen=True)
class Sample:
    """One setpoint: global sample index, position (m), velocity (m/s) and the state."""

    k: int
    w_m: float
    w_dot_mps: float
    state: State


def played(profile: RoadProfile, ramp_in_s: float, ramp_out_s: float) -> tuple[np.ndarray, ...]:
    """The whole nominal schedule, vectorised: (w_m, w_dot_mps, road_index) arrays.

    Length is ``M_in + N + M_out``; samples ``M_in .. M_in + N - 1`` are the stationary record.
    """
    fs = profile.fs_hz
    m_in = ramp_samples(ramp_in_s, fs, "ramp-in")
    m_out = ramp_samples(ramp_out_s, fs, "ramp-out")
    n = profile.n_samples
    r = np.arange(-m_in, n + m_out)
    w, wd = profile.extended(r)
    mult = np.ones(r.size)
    dmult = np.zeros(r.size)
    s, ds = raised_cosine(np.arange(m_in) / m_in)
    mult[:m_in], dmult[:m_in] = s, ds * fs / m_in
    s, ds = raised_cosine(np.arange(1, m_out + 1) / m_out)
    mult[m_in + n :], dmult[m_in + n :] = 1.0 - s, -ds * fs / m_out
    return mult * w, mult * wd + dmult * w, r


class Player:
    """Sample-by-sample playback with stop and e-stop tapers."""

    def __init__(
        self,
        profile: RoadProfile,
        ramp_in_s: float,
        ramp_out_s: float,
        stop_ramp_s: float,
        estop_ramp_s: float,
    ) -> None:
        self.profile = profile
        fs = profile.fs_hz
        self.m_in = ramp_samples(ramp_in_s, fs, "ramp-in")
        self.m_out = ramp_samples(ramp_out_s, fs, "ramp-out")
        self.m_stop = ramp_samples(stop_ramp_s, fs, "stop ramp")
        self.m_estop = ramp_samples(estop_ramp_s, fs, "e-stop ramp")
        self.w_nom, self.wd_nom, _ = played(profile, ramp_in_s, ramp_out_s)
        self.total = self.w_nom.size
        self.k = 0
        self.state: State = "idle"
        self.stop_reason: str | None = None
        # the stop taper: starts after sample _stop_k0 - 1 with multiplier _stop_m and slope
        self._stop_k0 = 0
        self._stop_m = 1.0
        self._stop_dm = 0.0
        self._stop_len = 1

    def multiplier(self, k: int) -> tuple[float, float]:
        """Taper multiplier at global sample ``k`` and its time derivative (1/s)."""
        fs, n = self.profile.fs_hz, self.profile.n_samples
        if self.state == "stopping":
            return stop_taper(
                (k - self._stop_k0 + 1) / self._stop_len,
                self._stop_m,
                self._stop_dm,
                self._stop_len / fs,
            )
        if k < 0:
            return 0.0, 0.0
        if k < self.m_in:
            s, ds = raised_cosine(k / self.m_in)
            return float(s), float(ds) * fs / self.m_in
        if k < self.m_in + n:
            return 1.0, 0.0
        s, ds = raised_cosine((k - self.m_in - n + 1) / self.m_out)
        return 1.0 - float(s), -float(ds) * fs / self.m_out

    def nominal_state(self, k: int) -> State:
        """The state the nominal schedule is in at sample ``k``."""
        if k < self.m_in:
            return "ramp_in"
        if k < self.m_in + self.profile.n_samples:
            return "run"
        return "ramp_out" if k < self.total else "done"

    def request_stop(self, reason: str, emergency: bool = False) -> None:
        """Taper out from the current sample over the stop (or e-stop) ramp.

        The taper starts from the multiplier of the last sample sent *and its slope* (C1), so a
        stop during ramp-in or ramp-out puts no kink into the velocity. A request is ignored
        when the taper already under way (a stop, or the nominal ramp-out) ends sooner.
        """
        if self.state == "done":
            return
        length = self.m_estop if emergency else self.m_stop
        if self.state == "stopping":
            remaining: int | None = self._stop_len - (self.k - self._stop_k0)
        elif self.k >= self.m_in + self.profile.n_samples:
            remaining = self.total - self.k
        else:
            remaining = None
        if remaining is not None and length >= remaining:
            self.stop_reason = self.stop_reason or reason
            return
        m, dm = self.multiplier(self.k - 1) if self.state != "idle" else (0.0, 0.0)
        if dm > 0.0:
            # cap the overshoot of the C1 term (max of g is 4/27) at the headroom below 1
            dm = min(dm, max(0.0, 1.0 - m) * 27.0 / 4.0 * self.profile.fs_hz / length)
        self._stop_k0, self._stop_m, self._stop_dm, self._stop_len = self.k, m, dm, length
        self.state = "stopping"
        self.stop_reason = reason

    def next(self) -> Sample | None:
        """The next setpoint, or None when the run is over (for good: a stopped run never
        resumes, however often it is asked)."""
        k = self.k
        if self.state == "done":
            return None
        if self.state == "stopping":
            if k - self._stop_k0 + 1 > self._stop_len:
                self.state = "done"
                return None
            mult, dmult = self.multiplier(k)
            (w,), (wd,) = self.profile.extended(np.array([k - self.m_in]))
            self.k += 1
            return Sample(k, mult * float(w), mult * float(wd) + dmult * float(w), "stopping")
        if k >= self.total:
            self.state = "done"
            return None
        self.state = self.nominal_state(k)
        self.k += 1
        return Sample(k, float(self.w_nom[k]), float(self.wd_nom[k]), self.state)


def settle(from_m: float, k0: int, n: int, fs_hz: int) -> list[Sample]:
    """A raised-cosine taper from ``from_m`` (m) to exactly 0 over ``n`` samples, numbered from
    ``k0``: what the road node sends after the envelope guard held the actuator away from the
    player's taper (the player ended at 0; the actuator did not). The velocity is that of the
    taper, C0 at its start (the guard's own limits still apply to every sample)."""
    tau = np.arange(1, n + 1) / n
    s, ds = raised_cosine(tau)
    w = from_m * (1.0 - s)
    wd = -from_m * ds * fs_hz / n
    return [Sample(k0 + i, float(w[i]), float(wd[i]), "stopping") for i in range(n)]


def stop_taper(tau: float, m0: float, dm0: float, length_s: float) -> tuple[float, float]:
    """Stop taper from multiplier ``m0`` with slope ``dm0`` (1/s) to 0 over ``length_s`` (s).

    ``m(tau) = m0 (1 - s(tau)) + dm0 T g(tau)`` with ``g = tau (1 - tau)^2``: ``g(0) = 0``,
    ``g'(0) = 1`` and ``g(1) = g'(1) = 0``, so value and slope match at both ends.
    """
    t = min(max(tau, 0.0), 1.0)
    s, ds = raised_cosine(t)
    g, dg = t * (1.0 - t) ** 2, (1.0 - t) * (1.0 - 3.0 * t)
    m = m0 * (1.0 - float(s)) + dm0 * length_s * g
    return m, -m0 * float(ds) / length_s + dm0 * dg
