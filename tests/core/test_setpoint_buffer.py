"""The driver's play-by-stamp buffer (pure logic): plays by stamp, survives a stall shorter
than the lead, tapers smoothly on an underrun or a trip, and never plays a late burst."""

from __future__ import annotations

import numpy as np
import pytest

from vbench_core.errors import ConfigError
from vbench_core.setpoint_buffer import SetpointBuffer

FS = 1000
P = 1_000_000  # ns per sample
T0 = 5_000_000_000  # the driver's clock at its sample 0 (ns)
LEAD = 250  # samples


def _road(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A 2 Hz sine of 10 mm under a raised-cosine ramp-in of 200 samples (starts at rest)."""
    t = np.arange(n) / FS
    s = np.clip(np.arange(n) / 200, 0, 1)
    m, dm = (
        0.5 * (1 - np.cos(np.pi * s)),
        np.where(np.arange(n) < 200, 0.5 * np.pi * np.sin(np.pi * s) * FS / 200, 0.0),
    )
    w, wd = 0.01 * np.sin(4 * np.pi * t), 0.01 * 4 * np.pi * np.cos(4 * np.pi * t)
    return m * w, m * wd + dm * w


def _run(
    arrival: np.ndarray, n_ticks: int, w: np.ndarray, wd: np.ndarray, buf: SetpointBuffer
) -> np.ndarray:
    """Setpoint k (stamped T0 + (k + LEAD) P) is pushed at driver tick ``arrival[k]``; returns
    the commands of ticks 0 .. n_ticks - 1 as an (n, 2) array."""
    out = np.zeros((n_ticks, 2))
    order = np.argsort(arrival, kind="stable")
    j = 0
    for i in range(n_ticks):
        now = T0 + i * P
        while j < order.size and arrival[order[j]] <= i:
            k = order[j]
            buf.push(T0 + (k + LEAD) * P, float(w[k]), float(wd[k]), now)
            j += 1
        out[i] = buf.tick(now)
    return out


def test_plays_each_setpoint_at_its_stamp() -> None:
    w, wd = _road(2000)
    buf = SetpointBuffer(FS)
    out = _run(np.arange(2000), 2000 + LEAD, w, wd, buf)
    np.testing.assert_array_equal(out[LEAD:, 0], w)  # sample k plays at tick k + LEAD, exactly
    np.testing.assert_array_equal(out[:LEAD], 0.0)
    assert buf.counts.played == 2000 and buf.counts.underruns == 0 and buf.counts.late == 0


def test_a_stall_shorter_than_the_lead_changes_nothing() -> None:
    w, wd = _road(3000)
    arrival = np.arange(3000)
    arrival[1000:1200] = 1200  # the publisher stalls 200 ms (< 250 ms lead), then bursts
    buf = SetpointBuffer(FS)
    out = _run(arrival, 3000 + LEAD, w, wd, buf)
    np.testing.assert_array_equal(out[LEAD:, 0], w)
    assert buf.counts.underruns == 0 and buf.counts.played == 3000


def test_a_stall_longer_than_the_lead_tapers_without_a_step_and_drops_the_burst() -> None:
    w, wd = _road(3000)
    arrival = np.arange(3000)
    arrival[1000:1600] = 1600  # a 600 ms stall: the buffer runs dry at tick 1000 + LEAD
    buf = SetpointBuffer(FS, taper_s=0.5)
    out = _run(arrival, 3000 + LEAD, w, wd, buf)
    k_dry = 1000 + LEAD
    np.testing.assert_array_equal(out[LEAD:k_dry, 0], w[:1000])
    assert buf.counts.underruns == 1 and buf.taper_start_ns == T0 + k_dry * P
    x, v = out[k_dry - 1 :, 0], out[k_dry - 1 :, 1]
    # no step: each taper step is what the velocity allows (a step would be millimetres)
    vmax = np.abs(v).max()
    assert np.all(np.abs(np.diff(x)) <= vmax / FS * 1.01)
    assert abs(v[1] - v[0]) < 0.05 * abs(v[0]) + 1e-3  # velocity continuous (C1)
    np.testing.assert_array_equal(out[k_dry + 499 :], 0.0)  # neutral after 0.5 s, for good
    # bounded overshoot: |w0| + |wd0| T 4/27 (the C1 term's maximum, playback.stop_taper)
    assert np.abs(x).max() <= abs(x[0]) + abs(v[0]) * 0.5 * 4 / 27 + 1e-12
    assert buf.state == "latched" and buf.counts.dropped > 1000


def test_latched_until_a_new_stream_starts_at_rest() -> None:
    buf = SetpointBuffer(FS, taper_s=0.01)
    buf.push(T0, 0.0, 0.0, T0)
    buf.push(T0 + P, 0.001, 0.0, T0)
    buf.tick(T0)
    buf.tick(T0 + P)
    for i in range(2, 20):
        buf.tick(T0 + i * P)  # underrun, 10-sample taper, latched
    assert buf.state == "latched"
    buf.push(T0 + 30 * P, 0.002, 0.0, T0 + 20 * P)  # the rest of the old stream: dropped
    assert buf.tick(T0 + 30 * P) == (0.0, 0.0)
    buf.push(T0 + 40 * P, 0.0, 0.0, T0 + 31 * P)  # a ramp-in's first sample re-arms
    buf.push(T0 + 41 * P, 1e-6, 2e-3, T0 + 31 * P)
    assert buf.tick(T0 + 40 * P) == (0.0, 0.0) and buf.tick(T0 + 41 * P) == (1e-6, 2e-3)


def test_a_stream_that_ends_at_rest_is_not_an_underrun() -> None:
    buf = SetpointBuffer(FS)
    for k, x in enumerate((0.0, 1e-4, 0.0)):
        buf.push(T0 + k * P, x, 0.0, T0)
    for k in range(10):
        buf.tick(T0 + k * P)
    assert buf.counts.underruns == 0 and buf.state == "idle"


def test_trip_tapers_from_where_it_is() -> None:
    w, wd = _road(1000)
    buf = SetpointBuffer(FS, taper_s=0.5)
    for k in range(1000):
        buf.push(T0 + k * P, float(w[k]), float(wd[k]), T0)
    out = [buf.tick(T0 + k * P) for k in range(600)]
    buf.trip(T0 + 600 * P, "e-stop")
    taper = [buf.tick(T0 + k * P) for k in range(600, 1200)]
    assert buf.taper_start_ns == T0 + 600 * P and buf.reason == "e-stop"
    assert abs(taper[0][0] - out[-1][0]) <= abs(out[-1][1]) / FS * 1.01
    assert taper[-1] == (0.0, 0.0) and buf.counts.dropped == 400


def test_late_and_far_future_and_disordered_setpoints_are_counted() -> None:
    buf = SetpointBuffer(FS, max_lead_s=1.0)
    buf.push(T0 + 2 * P, 0.0, 0.0, T0)
    buf.push(T0 + P, 0.0, 0.0, T0)  # before the previous one
    buf.push(T0 + 2_000 * P, 0.0, 0.0, T0)  # 2 s ahead
    assert buf.counts.disorder == 1 and buf.counts.early == 1
    buf.tick(T0 + 5 * P)  # sample 2 is 3 periods late
    assert buf.counts.late == 1 and buf.counts.played == 0


@pytest.mark.parametrize("kw", [{"fs_hz": 0}, {"fs_hz": 1000, "taper_s": 0.0}])
def test_bad_parameters(kw: dict) -> None:
    with pytest.raises(ConfigError):
        SetpointBuffer(**kw)


def test_a_stream_joined_halfway_is_not_played() -> None:
    buf = SetpointBuffer(FS)
    buf.push(T0, 0.004, 0.01, T0)  # not at neutral: the start of this stream was missed
    buf.push(T0 + P, 0.0041, 0.01, T0)
    assert buf.tick(T0) == (0.0, 0.0) and buf.tick(T0 + P) == (0.0, 0.0)
    assert buf.counts.dropped == 2 and buf.counts.played == 0 and buf.state == "idle"


def test_a_stream_whose_first_samples_came_late_starts_near_neutral() -> None:
    w, wd = _road(2000)
    arrival = np.maximum(np.arange(2000), LEAD + 5)  # a late start, then a burst: the first
    # five arrive after their play time, the rest in time
    buf = SetpointBuffer(FS)
    out = _run(arrival, 2000 + LEAD, w, wd, buf)
    assert buf.counts.late == 5 and buf.counts.dropped == 0
    np.testing.assert_array_equal(out[LEAD + 5 :, 0], w[5:])  # played from sample 5 on
    assert abs(w[5]) < 1e-4  # within START_TOLERANCE_M: no step to speak of


def test_a_neutral_setpoint_from_elsewhere_does_not_resume_a_tapered_road() -> None:
    """What a CI run caught: a road tapered out on an underrun (latched); another node's
    neutral setpoint, stamped now, re-armed the buffer; the road's next setpoints, stamped a
    lead ahead and far from neutral, then played from rest: a 2.7 mm step in one sample."""
    w, wd = _road(3000)
    arrival = np.arange(3000)
    arrival[1000:] = 10_000  # the road stalls for good at sample 1000: underrun, taper, latch
    buf = SetpointBuffer(FS, taper_s=0.1)
    out = _run(arrival, 1000 + LEAD + 200, w, wd, buf)
    assert buf.state == "latched" and out[-1, 0] == 0.0
    now = T0 + (1000 + LEAD + 200) * P
    buf.push(now, 0.0, 0.0, now)  # the other node's neutral: a new stream at rest re-arms
    k = 1125
    assert abs(w[k]) > 5e-3  # the road, mid-stream, far from neutral
    for j in range(k, k + 300):
        buf.push(now + (j - k + LEAD) * P, float(w[j]), float(wd[j]), now)
    cmds = np.array([buf.tick(now + i * P) for i in range(LEAD + 400)])
    np.testing.assert_array_equal(cmds, 0.0)  # never played: no step from rest
    assert buf.counts.dropped >= 300 and buf.state == "idle"
