"""The simulated bench as a batch API: ``simulate(vehicle, suspension, road, fs) -> Response``.

Pure numpy/numba, no ROS. :class:`Bench` steps the same kernel one setpoint at a time, for the
bench node. See :mod:`vbench_physics.kernel` for the state, the sign conventions and the stepping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vbench_physics.kernel import layout, runs, stepping
from vbench_physics.sensors import NoiseStream, Reading, Readings, Sensors, read, read_one
from vbench_physics.suspension import SuspensionConfig, load_suspension
from vbench_physics.vehicle import Actuator, Vehicle, load_actuator, load_vehicle, pack


@dataclass(frozen=True)
class Response:
    """A simulated run, sample k at t = k / fs (SI units).

    States: x_s, v_s, a_s (sprung), x_u, v_u (unsprung), x_a, v_a (actuator platen).
    Forces (dynamic part): f_susp_n (up on the sprung mass), f_tyre_n (compression positive),
    f_act_n (actuator, total). Flags: lift_off, end_stop. ``sensors`` holds the readings.
    """

    fs_hz: float
    w_m: np.ndarray
    x_s: np.ndarray
    v_s: np.ndarray
    a_s: np.ndarray
    x_u: np.ndarray
    v_u: np.ndarray
    x_a: np.ndarray
    v_a: np.ndarray
    f_susp_n: np.ndarray
    f_tyre_n: np.ndarray
    f_act_n: np.ndarray
    lift_off: np.ndarray
    end_stop: np.ndarray
    sensors: Readings | None
    aux: np.ndarray | None = None
    """(n, layout.N_AUX): chamber pressures, gas pressure, rod force, regime (layout.AUX_*)."""

    @property
    def deflection_m(self) -> np.ndarray:
        """Suspension extension x_s - x_u (m); the pull-wire reads this plus its offset."""
        return self.x_s - self.x_u

    @property
    def tyre_deflection_m(self) -> np.ndarray:
        """Tyre extension x_u - x_a (m); the pull-rod reads this plus its offset."""
        return self.x_u - self.x_a


def _f64(a: np.ndarray) -> np.ndarray:
    """``a`` as a C-contiguous, *writable* float64 array: numba compiles one machine-code
    version per array type, and a read-only array (a bag's or a cached road's) is another type,
    a second compile of a minute or more."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    return a if a.flags.writeable else a.copy()


def _y0(z: np.ndarray) -> np.ndarray:
    y = np.zeros(layout.N_STATE)
    y[6:8] = z
    return y


def simulate(
    vehicle: Vehicle,
    suspension: SuspensionConfig,
    w_m: np.ndarray,
    w_dot_mps: np.ndarray,
    fs_hz: float,
    actuator: Actuator,
    sensors: Sensors | None = None,
    noise_seed: int = 0,
) -> Response:
    """Run the bench on setpoints ``w_m`` (m) and ``w_dot_mps`` (m/s) sampled at ``fs_hz``."""
    kind, p, z = suspension.bind(vehicle)
    v = pack(vehicle, actuator)
    w, wd = _f64(w_m), _f64(w_dot_mps)
    out = runs.run_trace(kind, _f64(p), v, _y0(z), w, wd, 1.0 / fs_hz)
    cols = [out[:, i] for i in range(layout.O_PMAX)]
    xs, vs, a_s, xu, vu, xa, va, fsus, ft, fact, lift, stop = cols
    rd = None
    if sensors is not None:
        noise = NoiseStream(noise_seed).take(w.size)
        rd = read(sensors, fs_hz, a_s, xs - xu, xu - xa, noise)
    aux = np.ascontiguousarray(out[:, layout.O_PMAX :])
    return Response(
        fs_hz, w, xs, vs, a_s, xu, vu, xa, va, fsus, ft, fact, lift > 0.5, stop > 0.5, rd, aux
    )


@dataclass(frozen=True)
class BatchMetrics:
    """Per configuration, over the analysis window: mean-removed RMS and peaks (SI units)."""

    rms_accel_mps2: np.ndarray
    rms_deflection_m: np.ndarray
    rms_tire_load_n: np.ndarray
    peak_deflection_m: np.ndarray  # max |deflection - mean|
    lift_off_samples: np.ndarray
    end_stop_samples: np.ndarray
    extremes: np.ndarray
    """(m, 5) over the whole run: highest and lowest chamber pressure, highest gas pressure
    (Pa), highest rod force (N) and the extreme regime figure (see layout.N_RES)."""


def simulate_batch(
    vehicle: Vehicle,
    suspensions: list[tuple[int, np.ndarray, np.ndarray]],
    w_m: np.ndarray,
    w_dot_mps: np.ndarray,
    fs_hz: float,
    actuator: Actuator,
    window: tuple[int, int],
) -> BatchMetrics:
    """Many bound suspensions (``SuspensionConfig.bind``) on one road, in parallel."""
    kinds = np.array([s[0] for s in suspensions], dtype=np.int64)
    ps = _f64(np.stack([s[1] for s in suspensions]))
    y0s = _f64(np.stack([_y0(s[2]) for s in suspensions]))
    v = pack(vehicle, actuator)
    res = runs.run_metrics(
        kinds,
        ps,
        v,
        y0s,
        _f64(w_m),
        _f64(w_dot_mps),
        1.0 / fs_hz,
        int(window[0]),
        int(window[1]),
    )
    n = res[:, 0]

    def rms(s: np.ndarray, ss: np.ndarray) -> np.ndarray:
        return np.sqrt(np.maximum(ss / n - (s / n) ** 2, 0.0))

    mean_d = res[:, 3] / n
    peak = np.maximum(res[:, 8] - mean_d, mean_d - res[:, 7])
    return BatchMetrics(
        rms(res[:, 1], res[:, 2]),
        rms(res[:, 3], res[:, 4]),
        rms(res[:, 5], res[:, 6]),
        peak,
        res[:, 9],
        res[:, 10],
        res[:, 11:16],
    )


@dataclass(frozen=True)
class BenchSample:
    """One lockstep output: true states (see Response) and this sample's sensor readings."""

    out: np.ndarray  # kernel outputs, see layout.O_*
    readings: Reading


class Bench:
    """The bench stepped one setpoint at a time (lockstep): the bench node's model."""

    def __init__(
        self,
        vehicle: Vehicle,
        suspension: SuspensionConfig,
        fs_hz: float,
        actuator: Actuator,
        sensors: Sensors,
        noise_seed: int = 0,
    ) -> None:
        self.kind, p, z = suspension.bind(vehicle)
        self.p = _f64(p)
        self.v = pack(vehicle, actuator)
        self.y = _y0(z)
        self.k = np.empty(layout.N_K)
        stepping.start_derivative(self.kind, self.p, self.v, self.y, self.k)
        self.dt = 1.0 / fs_hz
        self.fs = fs_hz
        self.sensors = sensors
        self.noise = NoiseStream(noise_seed)
        self.out = np.zeros(layout.N_OUT)
        self.r_prev = 0.0
        self.rd_prev = 0.0
        # load the compiled kernel now (from numba's cache), not on the first setpoint
        runs.step_once(
            self.kind,
            self.p,
            self.v,
            self.y.copy(),
            self.k.copy(),
            0.0,
            0.0,
            0.0,
            0.0,
            self.dt,
            self.out.copy(),
        )

    def step(self, w_m: float, w_dot_mps: float) -> BenchSample:
        """Advance to the next sample with setpoint (w, w_dot); returns its outputs."""
        runs.step_once(
            self.kind,
            self.p,
            self.v,
            self.y,
            self.k,
            self.r_prev,
            w_m,
            self.rd_prev,
            w_dot_mps,
            self.dt,
            self.out,
        )
        self.r_prev, self.rd_prev = w_m, w_dot_mps
        o = self.out
        rd = read_one(
            self.sensors,
            self.fs,
            float(o[layout.O_AS]),
            float(o[layout.O_XS] - o[layout.O_XU]),
            float(o[layout.O_XU] - o[layout.O_XA]),
            self.noise.take(1)[0],
        )
        return BenchSample(o.copy(), rd)


def warm_up() -> None:
    """Compile every kernel entry point into numba's on-disk cache (a few seconds once cached,
    a minute or more the first time on a machine), so that processes started later, such as
    the bench node, load machine code instead of compiling it."""

    veh = load_vehicle()
    n = 8
    w = np.zeros(n)
    for name in ("linear", "hp_original", "air_spring"):
        cfg = load_suspension(name)
        for mode in ("servo", "ideal"):
            act = load_actuator(None, mode)
            simulate(veh, cfg, w, w, 1000.0, act)
            simulate_batch(veh, [cfg.bind(veh)], w, w, 1000.0, act, (0, n))
            kind, p, z = cfg.bind(veh)
            y, k, out = _y0(z), np.empty(layout.N_K), np.zeros(layout.N_OUT)
            stepping.start_derivative(kind, p, pack(veh, act), y, k)
            runs.step_once(kind, p, pack(veh, act), y, k, 0.0, 0.0, 0.0, 0.0, 1e-3, out)


if __name__ == "__main__":
    warm_up()
