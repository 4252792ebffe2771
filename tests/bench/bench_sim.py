"""Benchmark: the simulated bench's batch kernel against scipy's solve_ivp, in one process.

Times one 200 s, 1 kHz hydro-pneumatic run (Table 1 strut, class D at 15 km/h, servo actuator)
and a batch of 200 different configurations (Table 3 ranges), each as a ratio against
``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-9) on the same single run, measured
in the same process. The solve_ivp right-hand side is the same compiled model
(``quarter_car.derivs``) with the setpoint interpolated linearly, so the ratio measures the
integration scheme and loop, not the model code. Also prints how far the fixed-step RMS values
are from solve_ivp's.

Usage: python tests/bench/bench_sim.py [--configs 200] [--duration-s 200]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from vbench_core.playback import played
from vbench_core.road import generate, make_spec
from vbench_physics.kernel import layout, quarter_car
from vbench_physics.model import simulate, simulate_batch
from vbench_physics.suspension import SuspensionConfig, load_suspension
from vbench_physics.vehicle import load_actuator, load_vehicle, pack


def random_designs(base: SuspensionConfig, n: int, seed: int = 0) -> list[SuspensionConfig]:
    """n hydro-pneumatic designs across the Table 3 ranges (rod narrower than its bore)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        v = dict(base.values)
        v["precharge_volume_m3"] = rng.uniform(2.5e-3, 7e-3)
        v["bore_diameter_m"] = rng.uniform(0.055, 0.09)
        v["piston_rod_diameter_m"] = rng.uniform(0.02, min(0.05, 0.8 * v["bore_diameter_m"]))
        v["orifice_4_diameter_m"] = rng.uniform(3e-3, 9e-3)
        v["orifice_6_7_diameter_m"] = rng.uniform(3e-3, 9e-3)
        out.append(SuspensionConfig(f"d{i}", "hydropneumatic", v, "<bench>", ""))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=200)
    ap.add_argument("--duration-s", type=float, default=200.0)
    a = ap.parse_args()
    fs = 1000
    veh, act = load_vehicle(), load_actuator()
    spec = make_spec(road_class="D", speed_kmh=15, duration_s=a.duration_s, highpass_hz=0.1)
    w, wd, _ = played(generate(spec, fs, 1), 2.0, 2.0)
    win = (7 * fs, w.size - 2 * fs)
    base = load_suspension("hp_original")
    bound = base.bind(veh)
    designs = [d.bind(veh) for d in random_designs(base, a.configs)]
    # warm up (compile or load the numba cache) outside the timings
    simulate_batch(veh, designs[:2], w[:2000], wd[:2000], fs, act, (0, 2000))
    simulate(veh, base, w[:2000], wd[:2000], fs, act)

    kind, p, z = bound
    v = pack(veh, act)
    t = np.arange(w.size) / fs

    def rhs(ti: float, y: np.ndarray) -> tuple[float, ...]:
        r, rd = np.interp(ti, t, w), np.interp(ti, t, wd)
        return quarter_car.derivs(kind, p, v, *y, r, rd)

    y0 = np.zeros(layout.N_STATE)
    y0[6:] = z
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, t[-1]), y0, method="RK45", t_eval=t, rtol=1e-6, atol=1e-9)
    t_ivp = time.perf_counter() - t0
    xs, vs, xu, vu = sol.y[0], sol.y[1], sol.y[2], sol.y[3]
    fsus = np.array(
        [
            quarter_car.suspension(kind, p, *row)
            for row in np.column_stack([xs, vs, xu, vu, sol.y[6], sol.y[7]])[win[0] : win[1]]
        ]
    )[:, 0]
    a_ivp = np.std(fsus / veh.sprung_mass_kg)

    t0 = time.perf_counter()
    r = simulate(veh, base, w, wd, fs, act)
    t_trace = time.perf_counter() - t0
    t0 = time.perf_counter()
    m1 = simulate_batch(veh, [bound], w, wd, fs, act, win)
    t_one = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate_batch(veh, designs, w, wd, fs, act, win)
    t_batch = time.perf_counter() - t0
    a_rk4 = float(m1.rms_accel_mps2[0])
    n = w.size
    print(f"HP (Table 1), class D 15 km/h, {a.duration_s:g} s + ramps = {n} samples at {fs} Hz")
    print(f"{'case':<44}{'time (s)':>10}{'vs solve_ivp':>14}")
    print(f"{'solve_ivp RK45 rtol 1e-6 (one run)':<44}{t_ivp:>10.3f}{1.0:>13.1f}x")
    print(f"{'simulate(): one run, full trace':<44}{t_trace:>10.3f}{t_ivp / t_trace:>13.1f}x")
    print(f"{'simulate_batch(): one run, metrics':<44}{t_one:>10.3f}{t_ivp / t_one:>13.1f}x")
    print(
        f"{f'simulate_batch(): {a.configs} configurations':<44}{t_batch:>10.3f}"
        f"{t_ivp * a.configs / t_batch:>13.1f}x (per run)"
    )
    print(
        f"RMS sprung acceleration: fixed-step BS3 {a_rk4:.5f}, solve_ivp {a_ivp:.5f} m/s^2 "
        f"({(a_rk4 / a_ivp - 1) * 100:+.3f} %); trace {np.std(r.a_s[win[0] : win[1]]):.5f}"
    )


if __name__ == "__main__":
    main()
