"""ISO 8608 random road profiles as actuator drive signals (pure numpy/scipy, no ROS).

Displacement PSD (ISO 8608, one-sided, spatial): ``Gd(n) = Gd(n0) * (n / n0) ** -w`` in m^3, with
``n0 = 0.1 cycles/m``. A vehicle at speed ``u`` (m/s) turns spatial frequency ``n`` into time
frequency ``f = n * u`` and the PSD into ``G(f) = Gd(n) / u`` (m^2/Hz).

Two generators, both band-limited to ``[n_lo, n_hi]`` (default the ISO band 0.011-2.83 cycles/m):

* ``spectral``: a sum of cosines on the record's own FFT grid (``n_k = k / L``, ``L = u * T``),
  deterministic amplitudes and seeded uniform phases (Shinozuka). Each component carries the
  ISO variance of its frequency cell ``[(k - 1/2) / L, (k + 1/2) / L]``. Only cells wholly inside
  the band carry power: the in-band part of a cell cut by a band edge is added to the adjacent
  whole cell, so the record has no content outside the band. Its plain variance and its in-band
  sigma (:func:`vbench_core.iso8608.band_sigma`, which counts each bin by the fraction of its
  cell inside the band) both equal the standard to rounding, for every seed, once the record
  holds the band's longest wavelength (``u T >= 1 / n_lo``, 91 m for the ISO band; a shorter
  one lacks those lines, and ``road check`` says so). The profile is periodic in ``T``.
* ``filtered``: the paper's Eq. 7, a first-order filter of white noise,
  ``dw/dt = -2 pi alpha n_d0 u w + 2 pi n0 beta sqrt(Gd(n0) u) q(t)``, with ``q`` of unit
  one-sided PSD. It is discretised exactly (an AR(1) process with ``phi = exp(-a / fs)`` and the
  exact innovation variance), not by Euler steps. The result is band-limited in the FFT domain
  on a record padded by :data:`PAD_S` on each side, so that the played ramps are genuine road.

The (alpha, beta) correction of Eq. 7 (derived in :func:`filter_correction`): with
``alpha = beta = 1`` and ``n_d0 = 0.011`` the corner sits on the band edge and only about 89 %
of the standard sigma lies in the band. ``beta`` restores the in-band variance exactly;
``alpha`` moves the corner below the band edge. Fidelity is judged per octave of the band
(:func:`octave_edges`): we take the largest ``alpha`` for which no octave's mean PSD is more
than :data:`FILTER_OCTAVE_TOL_DB` off the ISO line, ``beta`` then puts the in-band variance on
the standard. For the ISO band that gives alpha ~ 0.27, beta ~ 1.011: the lowest octave sits
0.07 dB below the line, the upper ones 0.1 dB above it. (The earlier construction, a 1 dB
deficit allowed at the band edge, gave alpha 0.65, beta 1.062 and lifted the upper octaves by
0.52 dB, +12.7 % in PSD.) A small alpha costs nothing after the band mask: what lies below the
band, where the process approaches a random walk, is removed.

Leakage: the FFT treats the padded record as one period, so the jump between its last and
first sample (the process's own excursion over the record, large when the correlation time
``1 / (2 pi alpha n_d0 u)`` is long) would leak a ``1/f^2`` sawtooth spectrum into the band, a
bias of order ``1 / (a T)`` in PSD (about +7 % at 10 km/h). The chord that joins the ends is
therefore removed first (``x_k - (x_{N-1} - x_0) k / N``): for a random walk this makes every
DFT coefficient exactly ``E_m / (1 - z_m)`` of the innovations, the ``n^-2`` spectrum without
leakage; for the AR(1) the remainder is of order ``alpha^2 / (a T)``. The chord itself is a
sub-band component and the band mask would remove most of it anyway.

Velocity is the exact derivative of the band-limited signal (``j 2 pi f X(f)`` in the FFT
domain), so it is smooth, and not raw white noise.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Literal

import numpy as np
import scipy.fft as sfft
from scipy.optimize import brentq
from scipy.signal import lfilter

from vbench_core.errors import ConfigError
from vbench_core.iso8608 import BAND_CPM, GD_N0_M3, N0_CPM, band_variance

FILTER_OCTAVE_TOL_DB = 0.1
"""Filtered method: largest deviation of any octave's mean PSD from the ISO line (dB), sets
alpha. Well inside the +/-0.5 dB asked of the generator, so that one realisation's scatter, not
the construction, dominates what a record shows."""
PAD_S = 45.0
"""Filtered method: road generated beyond each end of the record (s), used by ramps; it covers
two of the longest (``playback.MAX_RAMP_S``)."""

Method = Literal["spectral", "filtered"]
METHODS: tuple[str, ...] = ("spectral", "filtered")


@dataclass(frozen=True)
class RoadSpec:
    """What road to play.

    Attributes:
        gd_n0_m3: Gd(n0), the displacement PSD at n0 = 0.1 cycles/m (m^3).
        speed_mps: vehicle speed u (m/s).
        duration_s: length T of the stationary record (s).
        waviness: ISO exponent w (2 for the standard classes).
        n_lo: lower band limit (cycles/m).
        n_hi: upper band limit (cycles/m).
        method: "spectral" or "filtered" (Eq. 7).
        highpass_hz: corner of a zero-phase 2nd-order Butterworth high-pass applied to the
            drive signal (Hz), or None. Used to fit long wavelengths into the actuator stroke.
        road_class: the ISO class letter, if the spec came from one.
        n_d0: Eq. 7 spatial cut-off frequency (cycles/m).
    """

    gd_n0_m3: float
    speed_mps: float
    duration_s: float
    waviness: float = 2.0
    n_lo: float = BAND_CPM[0]
    n_hi: float = BAND_CPM[1]
    method: Method = "spectral"
    highpass_hz: float | None = None
    road_class: str | None = None
    n_d0: float = BAND_CPM[0]

    @property
    def f_lo_hz(self) -> float:
        """Lower band limit in time frequency (Hz)."""
        return self.n_lo * self.speed_mps

    @property
    def f_hi_hz(self) -> float:
        """Upper band limit in time frequency (Hz)."""
        return self.n_hi * self.speed_mps

    def label(self) -> str:
        """Short human label, e.g. ``ISO D, 10.0 km/h, 200 s``."""
        what = f"ISO {self.road_class}" if self.road_class else f"Gd(n0)={self.gd_n0_m3:.3g} m^3"
        return f"{what}, {self.speed_mps * 3.6:.1f} km/h, {self.duration_s:g} s"


def _finite_positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ConfigError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def make_spec(
    *,
    road_class: str | None = None,
    gd_n0_m3: float | None = None,
    speed_kmh: float,
    duration_s: float,
    waviness: float = 2.0,
    n_lo: float = BAND_CPM[0],
    n_hi: float = BAND_CPM[1],
    method: str = "spectral",
    highpass_hz: float | None = None,
) -> RoadSpec:
    """Validate user input and build a :class:`RoadSpec`.

    Exactly one of ``road_class`` (A-H) and ``gd_n0_m3`` must be given. Speed is in km/h.

    Raises:
        ConfigError: on any invalid value, naming it.
    """
    if (road_class is None) == (gd_n0_m3 is None):
        raise ConfigError("give exactly one of a road class (A-H) and a custom Gd(n0)")
    if road_class is not None:
        key = str(road_class).strip().upper()
        if key not in GD_N0_M3:
            raise ConfigError(f"unknown ISO 8608 road class {road_class!r} (expected one of A-H)")
        gd = GD_N0_M3[key]
    else:
        key = None
        gd = _finite_positive("Gd(n0)", gd_n0_m3)  # type: ignore[arg-type]
        if not 1e-9 <= gd <= 1.0:
            raise ConfigError(f"Gd(n0) = {gd:g} m^3 is outside the plausible 1e-9..1 m^3")
    speed = _finite_positive("speed", speed_kmh)
    if speed > 200.0:
        raise ConfigError(f"speed {speed:g} km/h is above the 200 km/h this bench supports")
    duration = _finite_positive("duration", duration_s)
    w = _finite_positive("waviness w", waviness)
    if not 0.5 <= w <= 4.0:
        raise ConfigError(f"waviness w = {w:g} is outside 0.5..4")
    lo = _finite_positive("band lower limit n_lo", n_lo)
    hi = _finite_positive("band upper limit n_hi", n_hi)
    if lo >= hi:
        raise ConfigError(f"band limits must satisfy n_lo < n_hi, got {lo:g} >= {hi:g} cycles/m")
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r} (expected 'spectral' or 'filtered')")
    if method == "filtered" and abs(w - 2.0) > 1e-12:
        raise ConfigError("the filtered method (Eq. 7) only makes w = 2; use --method spectral")
    hp = None if highpass_hz is None else _finite_positive("high-pass corner", highpass_hz)
    return RoadSpec(
        gd_n0_m3=gd,
        speed_mps=speed / 3.6,
        duration_s=duration,
        waviness=w,
        n_lo=lo,
        n_hi=hi,
        method=method,  # type: ignore[arg-type]
        highpass_hz=hp,
        road_class=key,
    )


def iso_sigma(spec: RoadSpec) -> float:
    """The standard in-band RMS of the spec's road (m), e.g. class D: 30.45 mm."""
    return math.sqrt(band_variance(spec.gd_n0_m3, spec.waviness, spec.n_lo, spec.n_hi))


def fit_segment_s(spec: RoadSpec) -> float | None:
    """Welch segment (s) of a road's ISO 8608 fit (``road check``, the plot): None (the exact
    periodogram) for a spectral road without a high-pass, which is periodic in its length; else
    20 s, or a quarter of a shorter road (at least 4 segments, 7 with overlap)."""
    periodic = spec.method == "spectral" and spec.highpass_hz is None
    return None if periodic else min(20.0, spec.duration_s / 4.0)


def octave_edges(n_lo: float, n_hi: float) -> np.ndarray:
    """Edges (cycles/m) of the octaves of a band: ``n_lo 2^k``, the last one ending at ``n_hi``.

    The band holds ``round(log2(n_hi / n_lo))`` octaves (at least one); the last absorbs the
    remainder. The ISO band 0.011-2.83 cycles/m is 8.007 octaves: 0.011-0.022, ...,
    1.408-2.83.
    """
    k = max(1, round(math.log2(n_hi / n_lo)))
    edges = n_lo * 2.0 ** np.arange(k + 1, dtype=float)
    edges[-1] = n_hi
    return edges


def _eq7_band_integral(nc: float, a: float, b: float) -> float:
    """Integral of ``1 / (n^2 + nc^2)`` over [a, b] (m, in units of Gd(n0) n0^2 = 1)."""
    return (math.atan(b / nc) - math.atan(a / nc)) / nc


def filter_octave_db(
    alpha: float, beta: float, n_lo: float, n_hi: float, n_d0: float = BAND_CPM[0]
) -> np.ndarray:
    """Mean PSD of corrected Eq. 7 in each octave of the band, relative to ISO w = 2 (dB).

    The corrected continuous PSD, relative to the ISO line, is
    ``R(n) = beta^2 n^2 / (n^2 + n_c^2)`` with corner ``n_c = alpha * n_d0``; an octave's mean
    is its variance over the ISO variance of the same octave.
    """
    nc = alpha * n_d0
    e = octave_edges(n_lo, n_hi)
    return np.array(
        [
            10.0 * math.log10(beta**2 * _eq7_band_integral(nc, a, b) / (1.0 / a - 1.0 / b))
            for a, b in itertools.pairwise(e)
        ]
    )


@lru_cache(maxsize=64)
def filter_correction(
    n_lo: float, n_hi: float, n_d0: float = BAND_CPM[0], tol_db: float = FILTER_OCTAVE_TOL_DB
) -> tuple[float, float]:
    """The (alpha, beta) correction of Eq. 7 for a band [n_lo, n_hi] (dimensionless).

    Two conditions fix the pair (``R(n)`` as in :func:`filter_octave_db`):

    1. in-band variance equals the standard:
       ``beta^2 / n_c * [atan(n_hi / n_c) - atan(n_lo / n_c)] = 1 / n_lo - 1 / n_hi``;
    2. the largest octave deviation ``max |filter_octave_db|`` equals ``tol_db``.

    Under condition 1 the deviations shrink monotonically to zero as alpha -> 0 (the pure
    ``n^-2`` line, beta -> 1), so a bracketing root-find is exact.
    """
    target_var = 1.0 / n_lo - 1.0 / n_hi

    def beta_of(alpha: float) -> float:
        return math.sqrt(target_var / _eq7_band_integral(alpha * n_d0, n_lo, n_hi))

    def excess(alpha: float) -> float:
        dev = filter_octave_db(alpha, beta_of(alpha), n_lo, n_hi, n_d0)
        return float(np.max(np.abs(dev))) - tol_db

    alpha = brentq(excess, 1e-6, 1e3, xtol=1e-14, rtol=1e-12)
    return alpha, beta_of(alpha)


@dataclass(frozen=True)
class FilterCoefficients:
    """Exact AR(1) discretisation of Eq. 7 at sample rate fs."""

    a_per_s: float  # 2 pi alpha n_d0 u
    b: float  # 2 pi n0 beta sqrt(Gd u)
    phi: float  # exp(-a / fs)
    variance_m2: float  # stationary variance b^2 / (4 a)
    innovation_std_m: float  # sqrt(var (1 - phi^2))


def filter_coefficients(spec: RoadSpec, fs_hz: float) -> FilterCoefficients:
    """Eq. 7 with the (alpha, beta) correction, discretised exactly at ``fs_hz``."""
    alpha, beta = filter_correction(spec.n_lo, spec.n_hi, spec.n_d0)
    u = spec.speed_mps
    a = 2.0 * math.pi * alpha * spec.n_d0 * u
    b = 2.0 * math.pi * N0_CPM * beta * math.sqrt(spec.gd_n0_m3 * u)
    var = b * b / (4.0 * a)  # q has unit one-sided PSD, i.e. two-sided 1/2
    phi = math.exp(-a / fs_hz)
    return FilterCoefficients(a, b, phi, var, math.sqrt(var * (1.0 - phi * phi)))


def filtered_psd(spec: RoadSpec, fs_hz: float, f_hz: np.ndarray) -> np.ndarray:
    """Exact one-sided PSD (m^2/Hz) of the discretised Eq. 7 process (before band-limiting)."""
    c = filter_coefficients(spec, fs_hz)
    z = np.exp(-2j * np.pi * np.asarray(f_hz, dtype=float) / fs_hz)
    return (2.0 / fs_hz) * c.innovation_std_m**2 / np.abs(1.0 - c.phi * z) ** 2


@dataclass(frozen=True)
class RoadProfile:
    """A generated drive profile.

    ``w_m`` and ``w_dot_mps`` are the stationary record of ``spec.duration_s`` at ``fs_hz``
    (sample ``k`` at ``t = k / fs``). :meth:`extended` reads the same road before and after
    the record, which is what the ramps play.
    """

    spec: RoadSpec
    fs_hz: int
    seed: int
    w_m: np.ndarray
    w_dot_mps: np.ndarray
    _ext_w: np.ndarray
    _ext_wd: np.ndarray
    _offset: int  # index in _ext_* of sample 0; for periodic profiles _ext is one period
    periodic: bool

    @property
    def n_samples(self) -> int:
        """Samples in the stationary record."""
        return int(self.w_m.size)

    @property
    def t_s(self) -> np.ndarray:
        """Sample times of the stationary record (s)."""
        return np.arange(self.n_samples) / self.fs_hz

    @property
    def pad_samples(self) -> int | None:
        """How far :meth:`extended` reaches on each side (samples); None if unbounded."""
        return None if self.periodic else self._offset

    def extended(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Road displacement (m) and velocity (m/s) at sample indices ``k`` (may be < 0 or >= N).

        Raises:
            ValueError: if an index lies beyond the generated padding.
        """
        k = np.asarray(k, dtype=np.int64)
        if self.periodic:
            idx = np.mod(k, self.n_samples)
        else:
            idx = k + self._offset
            if idx.size and (idx.min() < 0 or idx.max() >= self._ext_w.size):
                raise ValueError("sample index beyond the generated road padding")
        return self._ext_w[idx], self._ext_wd[idx]


def _band_mask(n_bins: int, dn: float, spec: RoadSpec) -> tuple[np.ndarray, np.ndarray]:
    """Per rfft bin: fraction of its cell [k-1/2, k+1/2]*dn inside the band, and its in-band
    ISO variance (m^2). Bin 0 (mean) is never in the band."""
    k = np.arange(n_bins, dtype=float)
    lo = np.maximum((k - 0.5) * dn, spec.n_lo)
    hi = np.minimum((k + 0.5) * dn, spec.n_hi)
    frac = np.clip((hi - lo) / dn, 0.0, 1.0)
    frac[0] = 0.0
    var = np.zeros(n_bins)
    inside = frac > 0.0
    c = spec.gd_n0_m3 * N0_CPM**spec.waviness
    w = spec.waviness
    if abs(w - 1.0) < 1e-12:
        var[inside] = c * np.log(hi[inside] / lo[inside])
    else:
        var[inside] = c * (lo[inside] ** (1 - w) - hi[inside] ** (1 - w)) / (w - 1)
    return frac, var


def _highpass_gain(f_hz: np.ndarray, corner_hz: float | None) -> np.ndarray:
    """Magnitude of a 2nd-order Butterworth high-pass, applied zero-phase."""
    if corner_hz is None:
        return np.ones_like(f_hz)
    r = (f_hz / corner_hz) ** 2
    return r / np.sqrt(1.0 + r * r)


def _check_rate(spec: RoadSpec, fs_hz: int) -> None:
    if fs_hz <= 2.0 * spec.f_hi_hz:
        raise ConfigError(
            f"sample rate {fs_hz} Hz must exceed twice the band's top frequency "
            f"({spec.n_hi:g} cycles/m x {spec.speed_mps:.3f} m/s = {spec.f_hi_hz:.2f} Hz)"
        )


def _validate_run(spec: RoadSpec, fs_hz: int, seed: int) -> tuple[int, int]:
    if isinstance(fs_hz, bool) or not isinstance(fs_hz, int | np.integer) or fs_hz <= 0:
        raise ConfigError(f"sample rate must be a positive integer in Hz, got {fs_hz!r}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed must be an integer >= 0, got {seed!r}")
    _check_rate(spec, int(fs_hz))
    n = round(spec.duration_s * fs_hz)
    if n < 16:
        raise ConfigError(f"duration {spec.duration_s:g} s gives fewer than 16 samples")
    if n > 50_000_000:
        raise ConfigError(f"duration {spec.duration_s:g} s at {fs_hz} Hz is over 5e7 samples")
    return int(fs_hz), n


def generate(spec: RoadSpec, fs_hz: int, seed: int) -> RoadProfile:
    """Generate the drive profile of ``spec`` at ``fs_hz`` (Hz) for ``seed``.

    The same arguments give bit-identical output (PCG64 stream, pinned numpy/scipy).

    Raises:
        ConfigError: for a sample rate at or below twice the band's top frequency, or bad seed.
    """
    fs_hz, n = _validate_run(spec, fs_hz, seed)
    rng = np.random.default_rng(seed)
    if spec.method == "spectral":
        return _spectral(spec, fs_hz, n, int(seed), rng)
    return _filtered(spec, fs_hz, n, int(seed), rng)


def _spectral(spec: RoadSpec, fs: int, n: int, seed: int, rng: np.random.Generator) -> RoadProfile:
    n_bins = n // 2 + 1
    dn = fs / (n * spec.speed_mps)  # 1 / L (cycles/m)
    # Phases are drawn for every bin, so a frequency keeps its phase whatever the band or class.
    phase = rng.uniform(0.0, 2.0 * np.pi, size=n_bins)
    frac, var = _band_mask(n_bins, dn, spec)
    full = np.nonzero(frac >= 1.0 - 1e-12)[0]
    if full.size == 0:
        raise ConfigError(
            f"a {spec.duration_s:g} s record cannot resolve the band "
            f"{spec.n_lo:g}-{spec.n_hi:g} cycles/m at {spec.speed_mps * 3.6:.1f} km/h"
        )
    # Only cells wholly inside the band carry power; the in-band part of a cell cut by a band
    # edge goes to the adjacent whole cell. The record then has no content outside the band:
    # its plain variance and its in-band variance both equal the standard.
    power = np.where(frac >= 1.0 - 1e-12, var, 0.0)
    power[full[0]] += var[: full[0]].sum()
    power[full[-1]] += var[full[-1] + 1 :].sum()
    if n % 2 == 0:
        power[-1] = 0.0  # the Nyquist bin cannot carry a random phase (band is far below it)
    f = np.arange(n_bins) * fs / n
    amp = np.sqrt(2.0 * power) * _highpass_gain(f, spec.highpass_hz)
    x = 0.5 * n * amp * np.exp(1j * phase)
    w = sfft.irfft(x, n)
    wd = sfft.irfft(x * (2j * np.pi * f), n)
    return RoadProfile(spec, fs, seed, w, wd, w, wd, 0, True)


def _filtered(spec: RoadSpec, fs: int, n: int, seed: int, rng: np.random.Generator) -> RoadProfile:
    c = filter_coefficients(spec, fs)
    pad = round(PAD_S * fs)
    n_ext = n + 2 * pad
    e = rng.standard_normal(n_ext)
    e[0] *= math.sqrt(c.variance_m2)  # start in the stationary distribution
    e[1:] *= c.innovation_std_m
    x_raw = lfilter([1.0], [1.0, -c.phi], e)
    # Remove the chord joining the ends, so the FFT's period has no jump to leak (module doc).
    x_raw -= (x_raw[-1] - x_raw[0]) * (np.arange(n_ext) / n_ext)
    n_bins = n_ext // 2 + 1
    frac, _ = _band_mask(n_bins, fs / (n_ext * spec.speed_mps), spec)
    f = np.arange(n_bins) * fs / n_ext
    x = sfft.rfft(x_raw) * (frac > 0.0) * _highpass_gain(f, spec.highpass_hz)
    w_ext = sfft.irfft(x, n_ext)
    wd_ext = sfft.irfft(x * (2j * np.pi * f), n_ext)
    return RoadProfile(
        spec, fs, seed, w_ext[pad : pad + n], wd_ext[pad : pad + n], w_ext, wd_ext, pad, False
    )


def without_highpass(spec: RoadSpec) -> RoadSpec:
    """The same spec with no high-pass (the ISO road before it is fitted to the actuator)."""
    return replace(spec, highpass_hz=None)
