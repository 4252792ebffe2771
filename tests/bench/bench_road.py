"""Benchmark: road generation speed and sigma accuracy against the `roadprofile` package.

Generates 200 s at 1 kHz (class D, Gd(n0) = 1024e-6 m^3, band 0.011-2.83 cycles/m) with each
vbench method and with roadprofile's ``RoadProfile.generate`` (Gd(n0), band and output length
matched), in the same process, and prints each time as a ratio against roadprofile's, and each
in-band sigma against the ISO standard. roadprofile's cost grows with N^2 (a Python loop over
samples of a sum over N/2 cosines), so it is timed once; vbench is timed as the best of 5.

Usage: python tests/bench/bench_road.py [--speed-kmh 10] [--duration-s 200] [--json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from vbench_core.iso8608 import band_sigma
from vbench_core.road import generate, iso_sigma, make_spec


def _best_of(fn, n: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed-kmh", type=float, default=10.0)
    ap.add_argument("--duration-s", type=float, default=200.0)
    ap.add_argument("--fs", type=int, default=1000)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()

    from roadprofile import RoadProfile

    fs, n = a.fs, round(a.duration_s * a.fs)
    results: dict[str, dict[str, float]] = {}
    for method in ("spectral", "filtered"):
        spec = make_spec(
            road_class="D", speed_kmh=a.speed_kmh, duration_s=a.duration_s, method=method
        )
        t, prof = _best_of(lambda s=spec: generate(s, fs, 1), 5)
        u = spec.speed_mps
        results[method] = {
            "time_s": t,
            "sigma_ratio": band_sigma(prof.w_m, fs, u) / iso_sigma(spec),  # type: ignore[attr-defined]
        }
    spec = make_spec(road_class="D", speed_kmh=a.speed_kmh, duration_s=a.duration_s)
    u = spec.speed_mps
    rp = RoadProfile(Gdn0=spec.gd_n0_m3)
    rp.n_min, rp.n_max = spec.n_lo, spec.n_hi
    dx = u / fs
    length = dx * (n - 1)  # roadprofile returns arange(0, L + dx/2, dx): n samples
    np.random.seed(1)
    t0 = time.perf_counter()
    out = rp.generate(L=length, dx=dx)
    t_rp = time.perf_counter() - t0
    assert out.profile.size == n, out.profile.size
    results["roadprofile"] = {
        "time_s": t_rp,
        "sigma_ratio": band_sigma(out.profile, fs, u) / iso_sigma(spec),
    }
    if a.json:
        print(json.dumps(results, indent=2))
        return
    print(
        f"class D, {a.speed_kmh:g} km/h, {a.duration_s:g} s at {fs} Hz = {n} samples; "
        f"ISO sigma {iso_sigma(spec) * 1e3:.2f} mm"
    )
    print(f"{'generator':<14}{'time (s)':>12}{'speed-up':>12}{'sigma/ISO':>12}")
    for name, r in results.items():
        print(
            f"{name:<14}{r['time_s']:>12.4f}{t_rp / r['time_s']:>11.0f}x{r['sigma_ratio']:>12.4f}"
        )


if __name__ == "__main__":
    main()
