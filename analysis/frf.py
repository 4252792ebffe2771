"""The bench's frequency response, from played setpoints to a response channel (numpy/scipy).

Identification (:func:`identify`): the H1 estimate ``H1 = Pxy / Pxx`` with coherence
``gamma^2 = |Pxy|^2 / (Pxx Pyy)``, from one or more records. The Welch spectra of
:func:`analysis.spectra.cross_spectra` are averaged over the records, each weighted by its
number of segments, which is Welch's average over all the segments together. H1 is unbiased by
noise on the response (sensor noise); the coherence says where the estimate can be trusted
(noise, too little input, nonlinearity).

Channels are the indicators of ``vbench compare`` (:data:`CHANNELS`): ``accel`` (sprung
acceleration, m/s^2), ``deflection`` (suspension deflection, m) and ``tyre_load`` (tyre
dynamic load, N). From a bag they are read from the sensors exactly as ``vbench compare`` reads
them; from ``vbench simulate --csv`` they are the columns named in :data:`CHANNELS`.

Inverse (:func:`inverse`): the regularised, coherence-weighted, band-limited inverse used by
drive iteration, ``Hinv = gamma^2 conj(H) / (|H|^2 + lambda)`` inside the band and 0 outside,
with ``lambda = reg * max_band |H|^2`` (Tikhonov), as in MTS RPC and Simcenter TWR practice:
where the bench barely responds, or the estimate is poor, the correction is small.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from analysis.recorded import from_bag
from analysis.spectra import cross_spectra, h1_coherence
from vbench_bag.reader import BagReadError, load
from vbench_core.errors import ConfigError
from vbench_core.indicators import tyre_load_from_rod
from vbench_core.samplegrid import describe

CHANNELS: dict[str, tuple[str, str]] = {
    "accel": ("a_s_mps2", "m/s^2"),
    "deflection": ("deflection_m", "m"),
    "tyre_load": ("f_tyre_n", "N"),
}
"""Response channel (the ``vbench compare`` name): its ``vbench simulate`` CSV column, unit."""
CHANNEL_ALIASES = {
    **{name: name for name in CHANNELS},
    **{col: name for name, (col, _) in CHANNELS.items()},
    "accel_z_mps2": "accel",
    "rms_accel": "accel",
    "rms_deflection": "deflection",
    "rms_tyre_load": "tyre_load",
}


def channel_name(name: str) -> str:
    """The channel a name stands for (``accel``, ``a_s_mps2``, ``rms_accel`` ... -> ``accel``).

    Raises:
        ConfigError: for a name that is no channel.
    """
    try:
        return CHANNEL_ALIASES[name]
    except KeyError:
        raise ConfigError(
            f"unknown response channel {name!r} (expected one of {', '.join(CHANNELS)}, or the "
            f"simulate columns {', '.join(c for c, _ in CHANNELS.values())})"
        ) from None


@dataclass(frozen=True)
class Record:
    """A played drive and the response it gave, on one sample grid (SI units)."""

    fs_hz: int
    w_m: np.ndarray = field(repr=False)
    response: np.ndarray = field(repr=False)
    source: str = ""


@dataclass(frozen=True)
class Frf:
    """A frequency response from the actuator setpoint (m) to a channel (its unit per m)."""

    channel: str
    f_hz: np.ndarray = field(repr=False)
    h: np.ndarray = field(repr=False)
    coherence: np.ndarray = field(repr=False)
    fs_hz: int
    n_segments: int
    seg_s: float
    sources: tuple[str, ...] = ()

    @property
    def unit(self) -> str:
        """Unit of H: the channel's unit per metre of setpoint."""
        return f"({CHANNELS[self.channel][1]})/m"


def identify(records: list[Record], channel: str, seg_s: float = 10.0) -> Frf:
    """H1 and coherence from one or more records, their Welch spectra averaged (see module).

    Raises:
        ConfigError: on no records, different sample rates, or a record shorter than a segment.
    """
    if not records:
        raise ConfigError("identification needs at least one record")
    fs = records[0].fs_hz
    sxx = syy = sxy = None
    total = 0
    for r in records:
        if r.fs_hz != fs:
            raise ConfigError(f"{r.source}: sampled at {r.fs_hz} Hz, the first at {fs} Hz")
        try:
            f, pxx, pyy, pxy, n = cross_spectra(r.w_m, r.response, fs, seg_s)
        except ValueError as exc:
            raise ConfigError(f"{r.source}: {exc}") from None
        sxx = pxx * n if sxx is None else sxx + pxx * n
        syy = pyy * n if syy is None else syy + pyy * n
        sxy = pxy * n if sxy is None else sxy + pxy * n
        total += n
    h, coh = h1_coherence(sxx, syy, sxy)  # type: ignore[arg-type]
    return Frf(
        channel_name(channel),
        f,
        np.nan_to_num(h),
        coh,
        fs,
        total,
        seg_s,
        tuple(r.source for r in records),
    )


def save_frf(frf: Frf, path: str | Path) -> Path:
    """Write an FRF as ``.npz`` (atomically); never overwrites.

    Raises:
        ConfigError: if the file exists or its folder does not.
    """
    p = Path(path)
    if p.exists():
        raise ConfigError(f"'{p}' exists; refusing to overwrite it")
    if not p.parent.is_dir():
        raise ConfigError(f"directory '{p.parent}' does not exist")
    tmp = p.with_name(p.name + ".part.npz")
    np.savez(
        tmp,
        channel=frf.channel,
        f_hz=frf.f_hz,
        h=frf.h,
        coherence=frf.coherence,
        fs_hz=frf.fs_hz,
        n_segments=frf.n_segments,
        seg_s=frf.seg_s,
        sources=np.array(frf.sources, dtype=str),
    )
    tmp.replace(p)
    return p


def load_frf(path: str | Path) -> Frf:
    """Read an FRF written by :func:`save_frf`.

    Raises:
        ConfigError: for a missing file, or one that is not such an FRF.
    """
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as z:
            frf = Frf(
                str(z["channel"]),
                z["f_hz"].astype(float),
                z["h"].astype(complex),
                z["coherence"].astype(float),
                int(z["fs_hz"]),
                int(z["n_segments"]),
                float(z["seg_s"]),
                tuple(str(s) for s in z["sources"]),
            )
    except FileNotFoundError:
        raise ConfigError(f"FRF file '{p}' not found") from None
    except (OSError, ValueError, KeyError, EOFError) as exc:
        raise ConfigError(f"FRF file '{p}' is not a vbench FRF ({exc})") from None
    if frf.channel not in CHANNELS:
        raise ConfigError(f"FRF file '{p}': unknown channel {frf.channel!r}")
    n = frf.f_hz.size
    if n < 2 or frf.h.shape != (n,) or frf.coherence.shape != (n,):
        raise ConfigError(f"FRF file '{p}': f_hz, h and coherence differ in shape")
    if not (np.all(np.isfinite(frf.h)) and np.all(np.isfinite(frf.f_hz))):
        raise ConfigError(f"FRF file '{p}': non-finite values")
    return frf


def on_grid(frf: Frf, f_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """H and coherence linearly interpolated to ``f_hz`` (real and imaginary parts apart);
    0 beyond the identified range."""
    f = np.asarray(f_hz, dtype=float)
    re = np.interp(f, frf.f_hz, frf.h.real, left=0.0, right=0.0)
    im = np.interp(f, frf.f_hz, frf.h.imag, left=0.0, right=0.0)
    coh = np.interp(f, frf.f_hz, frf.coherence, left=0.0, right=0.0)
    return re + 1j * im, coh


def inverse(
    frf: Frf, f_hz: np.ndarray, band_hz: tuple[float, float], reg: float = 1e-3
) -> np.ndarray:
    """Regularised, coherence-weighted, band-limited inverse on the grid ``f_hz`` (m per unit
    of the channel); see the module docstring.

    Raises:
        ConfigError: on a band outside the FRF's range, or a bad ``reg``.
    """
    lo, hi = band_hz
    if not 0.0 < lo < hi or hi > frf.f_hz[-1]:
        raise ConfigError(
            f"inverse band {lo:g}-{hi:g} Hz must lie inside the FRF's 0-{frf.f_hz[-1]:g} Hz"
        )
    if not 0.0 < reg < 1.0:
        raise ConfigError(f"regularisation must be in (0, 1), got {reg!r}")
    h, coh = on_grid(frf, f_hz)
    f = np.asarray(f_hz, dtype=float)
    band = (f >= lo) & (f <= hi)
    sel = (frf.f_hz >= lo) & (frf.f_hz <= hi)
    if not np.any(band) or not np.any(sel):
        raise ConfigError(f"no frequency line inside the band {lo:g}-{hi:g} Hz")
    lam = reg * float(np.max(np.abs(frf.h[sel]) ** 2))
    out = np.zeros(f.size, dtype=complex)
    out[band] = coh[band] * np.conj(h[band]) / (np.abs(h[band]) ** 2 + lam)
    return out


def channel_from_sensors(
    channel: str,
    accel_z: np.ndarray,
    wire_m: np.ndarray,
    rod_m: np.ndarray,
    fs_hz: float,
    k_t: float,
    c_t: float,
) -> np.ndarray:
    """A channel from sensor readings, as ``vbench compare`` reads it: the accelerometer, the
    pull-wire's extension, or the tyre load ``k_t dx + c_t dx'`` from the pull-rod (SI units).
    Offsets are left in; every use removes the mean."""
    name = channel_name(channel)
    if name == "accel":
        return np.asarray(accel_z, dtype=float)
    if name == "deflection":
        return np.asarray(wire_m, dtype=float)
    return tyre_load_from_rod(rod_m, fs_hz, k_t, c_t)


def record_from_bag(path: str | Path, channel: str, whole: bool = True) -> tuple[Record, int, int]:
    """A bag's played setpoint and a channel as a :class:`Record`.

    With ``whole`` the record is everything played, ramps included (for identification: a
    sweep or a burst then starts and ends at rest inside the record, and the first Welch
    segment does not cut its start away); otherwise the run segment only (the drive's own
    samples, for drive iteration).

    Returns:
        ``(record, ramp_in_samples, run_samples)``.

    Raises:
        BagReadError: for a bag that cannot be read, or samples missing.
    """

    bag = load(path)
    rec = from_bag(bag, settle_s=0.0)
    run = bag.run
    try:
        m_in, n_run = int(run["ramp_in_samples"]), int(run["run_samples"])
        m_out = int(run.get("ramp_out_samples", "0"))
        kt, ct = float(run["tyre_stiffness_n_per_m"]), float(run["tyre_damping_n_s_per_m"])
    except (KeyError, ValueError) as exc:
        raise BagReadError(f"'{bag.path}': run metadata lacks {exc}") from None
    seg = slice(0, m_in + n_run + m_out) if whole else slice(m_in, m_in + n_run)
    w = rec.road_m[seg]
    y = channel_from_sensors(channel, rec.accel_z, rec.wire_m, rec.rod_m, rec.fs_hz, kt, ct)
    y = y[seg]
    if w.size < seg.stop - seg.start or y.size < w.size or np.isnan(w).any() or np.isnan(y).any():
        left = f" (not used: {describe(rec.findings)})" if rec.findings else ""
        raise BagReadError(f"'{bag.path}': samples missing in the played record{left}")
    return Record(rec.fs_hz, w, y, str(path)), m_in, n_run
