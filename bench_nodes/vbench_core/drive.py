"""Drive files: any actuator signal, read, resampled to the bench rate, checked and played.

Pure numpy/scipy, no ROS. A drive file is a CSV with a header: ``t_s``, ``w_m`` and optionally
``w_dot_mps`` (other columns are ignored, so a ``vbench simulate --csv`` file plays its ``w_m``).
Without ``w_dot_mps`` the velocity is ``np.gradient(w, 1 / fs)``, the same differentiation that
pre-flight applies to the velocity to get the acceleration.

A drive sampled at another rate is resampled to the bench rate by a polyphase filter
(``scipy.signal.resample_poly``). Going down, content above :data:`ALIAS_EDGE` of the new
Nyquist frequency would alias or be cut away silently; a drive with more than
:data:`ALIAS_TOLERANCE` of its variance there is refused.

Playback: a drive is played as one period, as the spectral road is. The ramp-in plays its last
seconds and the ramp-out its first ones under the raised-cosine tapers of
:mod:`vbench_core.playback`, and the run segment is the file's samples unchanged. A drive whose
end does not meet its start has a jump there, which the step check of :func:`check_drive` refuses
(the envelope guard would trip on it).
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np
from scipy.signal import resample_poly

from vbench_core.envelope import Envelope, Preflight, check
from vbench_core.errors import ConfigError, PreflightError
from vbench_core.playback import played
from vbench_core.safety import Limits

ALIAS_EDGE = 0.9
"""Share of the new Nyquist frequency above which down-sampled content counts as aliasing."""
ALIAS_TOLERANCE = 1e-4
"""Largest share of a drive's variance allowed above ALIAS_EDGE x Nyquist when down-sampling."""
MIN_SAMPLES = 16
MAX_SAMPLES = 50_000_000
DRIVE_COLUMNS = ("t_s", "w_m", "w_dot_mps")


@dataclass(frozen=True)
class Drive:
    """A drive at the bench rate: sample k at t = k / fs (SI units).

    It offers the profile interface of :class:`vbench_core.road.RoadProfile` that playback and
    pre-flight use (``fs_hz``, ``n_samples``, ``w_m``, ``extended``), as one period.

    Attributes:
        fs_hz: sample rate (Hz).
        w_m: displacement setpoints (m).
        w_dot_mps: velocity setpoints (m/s).
        source: the file it came from, or what made it.
        sha256: SHA-256 of the file's bytes ("" if not from a file).
        file_fs_hz: the file's own sample rate (Hz), before any resampling.
    """

    fs_hz: int
    w_m: np.ndarray = field(repr=False)
    w_dot_mps: np.ndarray = field(repr=False)
    source: str = ""
    sha256: str = ""
    file_fs_hz: float = 0.0
    periodic: bool = True

    @property
    def n_samples(self) -> int:
        """Samples in the drive."""
        return int(self.w_m.size)

    @property
    def t_s(self) -> np.ndarray:
        """Sample times (s)."""
        return np.arange(self.n_samples) / self.fs_hz

    @property
    def duration_s(self) -> float:
        """Length of the drive (s)."""
        return self.n_samples / self.fs_hz

    def extended(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Displacement (m) and velocity (m/s) at sample indices ``k``, the drive as one period."""
        idx = np.mod(np.asarray(k, dtype=np.int64), self.n_samples)
        return self.w_m[idx], self.w_dot_mps[idx]

    def label(self) -> str:
        """Short human label, e.g. ``drive sweep.csv, 30 s``."""
        return f"drive {Path(self.source).name or self.source}, {self.duration_s:g} s"


def make_drive(w_m: np.ndarray, w_dot_mps: np.ndarray | None, fs_hz: int, source: str) -> Drive:
    """A validated in-memory drive; the velocity is ``np.gradient(w)`` when not given.

    Raises:
        ConfigError: on a non-finite, too short or too long signal, or a bad rate.
    """
    if isinstance(fs_hz, bool) or not isinstance(fs_hz, int | np.integer) or fs_hz <= 0:
        raise ConfigError(f"sample rate must be a positive integer in Hz, got {fs_hz!r}")
    w = np.ascontiguousarray(w_m, dtype=float)
    if w.ndim != 1 or not MIN_SAMPLES <= w.size <= MAX_SAMPLES:
        raise ConfigError(
            f"{source}: a drive needs {MIN_SAMPLES}..{MAX_SAMPLES} samples, got {w.size}"
        )
    wd = (
        np.gradient(w, 1.0 / fs_hz)
        if w_dot_mps is None
        else np.ascontiguousarray(w_dot_mps, dtype=float)
    )
    if wd.shape != w.shape:
        raise ConfigError(f"{source}: w_m and w_dot_mps differ in length")
    for name, a in (("w_m", w), ("w_dot_mps", wd)):
        bad = np.nonzero(~np.isfinite(a))[0]
        if bad.size:
            raise ConfigError(f"{source}: {name} is not finite at sample {int(bad[0])}")
    return Drive(int(fs_hz), w, wd, source, "", float(fs_hz))


def file_sha256(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_columns(path: str | Path, what: str = "drive") -> dict[str, np.ndarray]:
    """Read a CSV with a header line into named float columns.

    Raises:
        ConfigError: for a missing or unreadable file, no header, a non-numeric or ragged row,
            or no data rows; the message names the file (and the row).
    """
    p = Path(path)
    try:
        with p.open() as fh:
            header = fh.readline().strip()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # "no data": checked below
                data = np.loadtxt(fh, delimiter=",", ndmin=2)
    except FileNotFoundError:
        raise ConfigError(f"{what} file '{p}' not found") from None
    except IsADirectoryError:
        raise ConfigError(f"{what} file '{p}' is a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read {what} file '{p}': {exc}") from None
    except ValueError as exc:
        raise ConfigError(f"{what} file '{p}': not a numeric CSV ({exc})") from None
    names = [c.strip() for c in header.split(",")]
    if not header or any(not n for n in names) or len(set(names)) != len(names):
        raise ConfigError(f"{what} file '{p}': the first line must name the columns")
    if data.size == 0:
        raise ConfigError(f"{what} file '{p}' has no data rows")
    if data.shape[1] != len(names):
        raise ConfigError(
            f"{what} file '{p}': {data.shape[1]} values per row for {len(names)} columns"
        )
    return {n: data[:, i] for i, n in enumerate(names)}


def sample_rate(t_s: np.ndarray, source: str) -> float:
    """The uniform sample rate (Hz) of the times ``t_s``.

    Raises:
        ConfigError: if the times are not increasing or not uniformly spaced (beyond the
            rounding of a time written with 6 decimals).
    """
    t = np.asarray(t_s, dtype=float)
    if t.size < 2 or not np.all(np.isfinite(t)):
        raise ConfigError(f"{source}: t_s must hold at least 2 finite times")
    dt = np.diff(t)
    if np.any(dt <= 0.0):
        row = int(np.nonzero(dt <= 0.0)[0][0]) + 2
        raise ConfigError(f"{source}: t_s does not increase at data row {row}")
    period = (t[-1] - t[0]) / (t.size - 1)
    tol = max(1e-3 * period, 1.01e-6)  # %.6f rounding of each time is at most 0.5 us
    off = np.abs(t - t[0] - period * np.arange(t.size))
    if off.max() > tol:
        row = int(np.argmax(off)) + 1
        raise ConfigError(
            f"{source}: t_s is not uniformly sampled (data row {row} is "
            f"{off.max() * 1e3:.3g} ms off the {1 / period:g} Hz grid)"
        )
    return 1.0 / period


def resample(x: np.ndarray, fs_from_hz: float, fs_to_hz: int, source: str) -> np.ndarray:
    """Resample ``x`` from ``fs_from_hz`` to ``fs_to_hz`` (polyphase, zero-phase FIR).

    Raises:
        ConfigError: when down-sampling would alias (content above ALIAS_EDGE x the new
            Nyquist), or when the ratio of the rates is not a simple fraction.
    """
    if abs(fs_from_hz - fs_to_hz) <= 1e-9 * fs_to_hz:
        return np.asarray(x, dtype=float)
    ratio = Fraction(fs_to_hz / fs_from_hz).limit_denominator(10_000)
    if abs(float(ratio) * fs_from_hz - fs_to_hz) > 1e-6 * fs_to_hz:
        raise ConfigError(
            f"{source}: cannot resample {fs_from_hz:g} Hz to {fs_to_hz} Hz (no simple ratio)"
        )
    if fs_to_hz < fs_from_hz:
        edge = ALIAS_EDGE * fs_to_hz / 2.0
        share = share_above(x, fs_from_hz, edge)
        if share > ALIAS_TOLERANCE:
            raise ConfigError(
                f"{source}: resampling {fs_from_hz:g} Hz to {fs_to_hz} Hz would alias: "
                f"{share:.2%} of the drive's variance lies above {edge:g} Hz (allowed "
                f"{ALIAS_TOLERANCE:.2%}); low-pass it below {edge:g} Hz first"
            )
    return resample_poly(np.asarray(x, dtype=float), ratio.numerator, ratio.denominator)


def share_above(x: np.ndarray, fs_hz: float, f_hz: float) -> float:
    """Share of the (mean-removed) variance of ``x`` above ``f_hz`` (dimensionless)."""
    a = np.asarray(x, dtype=float)
    p = np.abs(np.fft.rfft(a - a.mean())) ** 2
    f = np.fft.rfftfreq(a.size, 1.0 / fs_hz)
    total = float(p[1:].sum())
    return float(p[f > f_hz].sum() / total) if total > 0.0 else 0.0


def load_drive(path: str | Path, fs_hz: int) -> Drive:
    """Read a drive file and bring it to ``fs_hz`` (Hz); see the module docstring.

    Raises:
        ConfigError: for a missing column, a bad or non-uniform time base, non-finite values,
            a resampling that would alias, or a length out of range.
    """
    p = Path(path)
    cols = read_columns(p, "drive")
    src = f"drive file '{p}'"
    for c in DRIVE_COLUMNS[:2]:
        if c not in cols:
            raise ConfigError(f"{src}: no column '{c}' (columns: {', '.join(cols)})")
    fs_file = sample_rate(cols["t_s"], src)
    w = resample(cols["w_m"], fs_file, fs_hz, src)
    wd = cols.get("w_dot_mps")
    if wd is not None:
        wd = resample(wd, fs_file, fs_hz, src)
    d = make_drive(w, wd, fs_hz, src)
    return Drive(d.fs_hz, d.w_m, d.w_dot_mps, str(p), file_sha256(p), fs_file)


def write_drive(path: str | Path, w_m: np.ndarray, w_dot_mps: np.ndarray, fs_hz: int) -> Path:
    """Write ``t_s,w_m,w_dot_mps`` (atomically, via a ``.part`` file); never overwrites.

    Raises:
        ConfigError: if the file exists or its folder does not.
    """
    p = Path(path)
    if p.exists():
        raise ConfigError(f"'{p}' exists; refusing to overwrite it")
    if not p.parent.is_dir():
        raise ConfigError(f"directory '{p.parent}' does not exist")
    write_columns(p, {"t_s": np.arange(np.size(w_m)) / fs_hz, "w_m": w_m, "w_dot_mps": w_dot_mps})
    return p


def write_columns(path: Path, cols: dict[str, np.ndarray]) -> None:
    """Write named columns as CSV (times to 1 us, values to 10 significant digits)."""
    tmp = path.with_name(path.name + ".part")
    fmt = ["%.6f" if n == "t_s" else "%.9e" for n in cols]
    with tmp.open("w") as fh:
        fh.write(",".join(cols) + "\n")
        np.savetxt(fh, np.column_stack(list(cols.values())), fmt=fmt, delimiter=",")
    tmp.replace(path)


def check_drive(
    drive: Drive,
    env: Envelope,
    ramp_in_s: float = 2.0,
    ramp_out_s: float = 2.0,
    limits: Limits | None = None,
) -> Preflight:
    """:func:`vbench_core.envelope.check` of the played drive, plus a step check, and with
    ``limits`` the safety supervisor's setpoint trip limits.

    A generated road is smooth by construction; a drive file may jump (a bad join of its end
    to its start, a glitch). A step larger than the velocity limit allows in one sample is
    refused: the envelope guard would have to act on it. The supervisor trips on a setpoint
    beyond its stroke or velocity trip limit (a little inside the envelope): such a drive
    would only be played up to a trip, so it is refused before it starts.
    """
    pre = check(drive, env, ramp_in_s, ramp_out_s)  # type: ignore[arg-type]
    w, wd, _ = played(drive, ramp_in_s, ramp_out_s)  # type: ignore[arg-type]
    extra: list[str] = []
    if limits is not None:
        for name, x, lim, unit in (
            ("stroke", w, limits.stroke_trip_m, "m"),
            ("velocity", wd, limits.velocity_trip_mps, "m/s"),
        ):
            i = int(np.argmax(np.abs(x)))
            if abs(x[i]) > lim:
                t = i / drive.fs_hz
                extra.append(
                    f"setpoint {name} {abs(x[i]):.4g} {unit} at t={t:.2f} s is beyond "
                    f"the safety supervisor's trip limit {lim:g} {unit}"
                )
    step = np.abs(np.diff(w)) * drive.fs_hz
    i = int(np.argmax(step))
    if step[i] > env.velocity_mps:
        m_in = round(ramp_in_s * drive.fs_hz)
        where = (
            " (where the drive's end meets its start: fade it in and out)"
            if i + 1 in (m_in, m_in + drive.n_samples)
            else ""
        )
        msg = (
            f"a step of {abs(w[i + 1] - w[i]) * 1e3:.2f} mm between samples at "
            f"t={(i + 1) / drive.fs_hz:.3f} s exceeds the {env.velocity_mps:g} m/s velocity "
            f"limit{where}"
        )
        extra.append(msg)
    if extra:
        pre = Preflight(**{**pre.__dict__, "violations": (*pre.violations, *extra)})
    return pre


def require_drive(
    drive: Drive,
    env: Envelope,
    ramp_in_s: float = 2.0,
    ramp_out_s: float = 2.0,
    limits: Limits | None = None,
) -> Preflight:
    """Run :func:`check_drive`; raise :class:`PreflightError` with a fix when it fails.

    The fix offered is the largest scale factor (of 0.9, 0.8, ... 0.1) at which the drive fits.
    """
    pre = check_drive(drive, env, ramp_in_s, ramp_out_s, limits)
    if pre.ok:
        return pre
    fix = "no scaling of it fits"
    for s in (0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1):
        scaled = Drive(drive.fs_hz, drive.w_m * s, drive.w_dot_mps * s, drive.source)
        if check_drive(scaled, env, ramp_in_s, ramp_out_s, limits).ok:
            fix = f"would fit scaled by {s:g}"
            break
    raise PreflightError(
        f"pre-flight refused {drive.label()}: " + "; ".join(pre.violations) + "; " + fix
    )
