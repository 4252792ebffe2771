"""The bench node's per-sample sensor read equals the batch read, bit for bit: the lockstep
run's accelerometer and displacement samples must be the ones `simulate` computes."""

from __future__ import annotations

import numpy as np

from vbench_physics.sensors import load_sensors, read, read_one


def test_read_one_is_read_bit_for_bit_including_saturation_and_ties() -> None:
    s = load_sensors()
    rng = np.random.default_rng(7)
    n = 4000
    r = s.accel_range_mps2
    lsb = s.wire_range_m / 2.0**s.wire_adc_bits
    a = rng.uniform(-1.3 * r, 1.3 * r, n)  # a quarter beyond the range: saturated
    defl = rng.uniform(-0.4, 0.4, n)
    tyre = rng.uniform(-0.1, 0.15, n)
    noise = rng.standard_normal((n, 5))
    # exact half-LSB ties on the wire channel (noise off there): rounding must be half to even
    k = np.arange(200)
    defl[:200] = (k + 0.5) * lsb - s.wire_offset_m
    noise[:200, 3] = 0.0
    batch = read(s, 1000.0, a, defl, tyre, noise)
    assert batch.accel_saturated.any() and not batch.accel_saturated.all()
    assert batch.wire_saturated.any() and batch.rod_saturated.any()
    for i in range(n):
        one = read_one(s, 1000.0, float(a[i]), float(defl[i]), float(tyre[i]), noise[i])
        assert one.accel_mps2 == tuple(batch.accel_mps2[i].tolist()), i
        assert one.accel_saturated == bool(batch.accel_saturated[i])
        assert (one.wire_m, one.wire_saturated) == (
            float(batch.wire_m[i]),
            bool(batch.wire_saturated[i]),
        ), i
        assert (one.rod_m, one.rod_saturated) == (
            float(batch.rod_m[i]),
            bool(batch.rod_saturated[i]),
        ), i
