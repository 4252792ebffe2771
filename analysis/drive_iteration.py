"""Drive iteration: the actuator drive that makes the bench reproduce a target response.

Pure numpy, no ROS and no I/O: the shell (``vbench drive iterate``) plays each drive and hands
the response back. The scheme is the one of the commercial road simulators (MTS RPC, Siemens
Simcenter TWR), with the inverse of :func:`analysis.frf.inverse`:

- drive 0: ``d0 = g0 F^-1[Hinv R]``, the target ``r`` through the inverse FRF, at a first gain
  ``0 < g0 <= 1`` (1 by default; RPC practice starts lower on a specimen that may be softer
  or harder at full level than the FRF says, and so do we on a nonlinear strut);
- drive k+1: ``d_{k+1} = d_k + g F^-1[Hinv (R - Y_k)]``, ``y_k`` the response to ``d_k`` and
  ``0 < g <= 1`` the gain;
- the error of iteration k is relative: ``rms(r - y_k) / rms(r)``, every signal mean-removed
  (a sensor's offset is no error);
- it stops when the error is at or below the goal, after the last iteration allowed, or when
  the error grows (the drive then kept is the best one played).

Signals are treated as one period (the FFT of the whole record), as the bench plays a drive
(:mod:`vbench_core.drive`); the velocity of every drive is its exact spectral derivative.
The FRF is not updated from the iterations: the gain and the coherence weighting carry the
mismatch of a nonlinear bench, as RPC does with a fixed FRF.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from analysis.frf import Frf, inverse
from vbench_core.errors import ConfigError


def rel_rms_error(target: np.ndarray, response: np.ndarray) -> float:
    """``rms(r - y) / rms(r)``, both mean-removed (dimensionless)."""
    r = np.asarray(target, dtype=float)
    y = np.asarray(response, dtype=float)
    r, y = r - r.mean(), y - y.mean()
    return float(np.sqrt(np.mean((r - y) ** 2) / np.mean(r * r)))


@dataclass
class Settings:
    """How to iterate: gain, inverse band (Hz), regularisation, iterations and error goal."""

    gain: float = 0.8
    band_hz: tuple[float, float] = (0.3, 30.0)
    reg: float = 1e-3
    iterations: int = 6
    goal: float = 0.05
    first_gain: float = 1.0

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming a setting out of range."""
        if not 0.0 < self.gain <= 1.0:
            raise ConfigError(f"gain must be in (0, 1], got {self.gain!r}")
        if not 0.0 < self.first_gain <= 1.0:
            raise ConfigError(f"first gain must be in (0, 1], got {self.first_gain!r}")
        if not 1 <= self.iterations <= 100:
            raise ConfigError(f"iterations must be 1..100, got {self.iterations!r}")
        if not 0.0 < self.goal < 1.0:
            raise ConfigError(f"error goal must be in (0, 1), got {self.goal!r}")


@dataclass
class Iteration:
    """The iteration's state: the drives made, the errors seen, and why it stopped."""

    target: np.ndarray
    fs_hz: int
    frf: Frf
    settings: Settings
    drives: list[np.ndarray] = field(default_factory=list)
    errors: list[float] = field(default_factory=list)
    stop_reason: str = ""
    _hinv: np.ndarray = field(init=False, repr=False)
    _f: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.settings.validate()
        if self.frf.fs_hz != self.fs_hz:
            raise ConfigError(f"the FRF was identified at {self.frf.fs_hz} Hz, not {self.fs_hz}")
        r = np.asarray(self.target, dtype=float)
        if r.ndim != 1 or r.size < 16 or not np.all(np.isfinite(r)) or np.std(r) == 0.0:
            raise ConfigError("the target must be a finite, non-constant time history")
        self.target = r - r.mean()
        self._f = np.fft.rfftfreq(r.size, 1.0 / self.fs_hz)
        self._hinv = inverse(self.frf, self._f, self.settings.band_hz, self.settings.reg)

    def _through_inverse(self, x: np.ndarray) -> np.ndarray:
        return np.fft.rfft(x - np.mean(x)) * self._hinv

    def first_drive(self) -> np.ndarray:
        """Drive 0, the target through the inverse FRF (m), times the first gain."""
        d = self.settings.first_gain * self._through_inverse(self.target)
        self.drives = [d]
        return self.displacement(0)

    def displacement(self, k: int) -> np.ndarray:
        """Displacement of drive ``k`` (m)."""
        return np.fft.irfft(self.drives[k], self.target.size)

    def velocity(self, k: int) -> np.ndarray:
        """Velocity of drive ``k`` (m/s), the exact derivative of its displacement."""
        return np.fft.irfft(self.drives[k] * (2j * np.pi * self._f), self.target.size)

    @property
    def best(self) -> int:
        """Index of the drive with the smallest error so far."""
        return int(np.argmin(self.errors))

    def update(self, response: np.ndarray) -> bool:
        """Take the response to the newest drive; make the next one unless it should stop.

        Returns:
            True if a new drive was made (play it next), False when the iteration is over
            (``stop_reason`` says why; :attr:`best` is the drive to keep).
        """
        y = np.asarray(response, dtype=float)
        if y.shape != self.target.shape:
            raise ConfigError(f"response has {y.size} samples, the target {self.target.size}")
        err = rel_rms_error(self.target, y)
        self.errors.append(err)
        k = len(self.errors) - 1
        if err <= self.settings.goal:
            self.stop_reason = f"error {err:.4f} at or below the goal {self.settings.goal:g}"
        elif k > 0 and err > self.errors[k - 1]:
            self.stop_reason = (
                f"error grew from {self.errors[k - 1]:.4f} to {err:.4f}; kept drive {self.best}"
            )
        elif len(self.errors) >= self.settings.iterations:
            self.stop_reason = f"{self.settings.iterations} iterations played"
        if self.stop_reason:
            return False
        step = self._through_inverse(self.target - (y - y.mean()))
        self.drives.append(self.drives[k] + self.settings.gain * step)
        return True
