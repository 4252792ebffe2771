"""Ramps, stop tapers and the envelope guard (pure logic)."""

from __future__ import annotations

import numpy as np
import pytest

from vbench_core.envelope import EnvelopeGuard, load_envelope
from vbench_core.playback import Player, played, raised_cosine
from vbench_core.road import generate, make_spec

FS = 1000


@pytest.fixture(params=["spectral", "filtered"])
def profile(request: pytest.FixtureRequest):
    spec = make_spec(
        road_class="D", speed_kmh=10, duration_s=20, method=request.param, highpass_hz=0.1
    )
    return generate(spec, FS, 2)


def test_raised_cosine_ends_flat() -> None:
    s, ds = raised_cosine(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(s, [0.0, 0.5, 1.0], atol=1e-15)
    np.testing.assert_allclose(ds, [0.0, np.pi / 2, 0.0], atol=1e-15)


def test_ramps_start_and_end_at_rest_and_are_continuous(profile) -> None:
    w, wd, _ = played(profile, 2.0, 3.0)
    m_in, m_out, n = 2000, 3000, profile.n_samples
    assert w.size == m_in + n + m_out
    assert w[0] == 0.0 and wd[0] == 0.0
    assert w[-1] == 0.0 and wd[-1] == 0.0
    # the stationary record is played unchanged
    assert np.array_equal(w[m_in : m_in + n], profile.w_m)
    assert np.array_equal(wd[m_in : m_in + n], profile.w_dot_mps)
    # continuity of position and velocity: steps stay of the size of one sample's motion,
    # and the velocity field is the derivative of the position everywhere (junctions included)
    fd = np.diff(w) * FS
    mid = 0.5 * (wd[1:] + wd[:-1])
    assert np.max(np.abs(fd - mid)) < 0.01 * np.max(np.abs(wd))
    assert np.max(np.abs(np.diff(wd))) < 0.05 * np.max(np.abs(wd))
    # first and last samples: tiny position and velocity (raised cosine: s ~ tau^2)
    assert abs(w[1]) < 1e-6 and abs(w[-2]) < 1e-6


def test_player_follows_the_nominal_schedule(profile) -> None:
    p = Player(profile, 1.0, 1.0, 2.0, 0.5)
    w_nom, _, _ = played(profile, 1.0, 1.0)
    states, got = [], []
    while (s := p.next()) is not None:
        got.append(s.w_m)
        states.append(s.state)
    assert np.array_equal(np.array(got), w_nom)
    assert states[0] == "ramp_in" and states[1000] == "run" and states[-1] == "ramp_out"
    assert p.state == "done" and p.stop_reason is None


@pytest.mark.parametrize(("k_stop", "emergency"), [(500, True), (7000, False), (21500, True)])
def test_stop_tapers_from_wherever_it_is(profile, k_stop: int, emergency: bool) -> None:
    p = Player(profile, 1.0, 1.0, 2.0, 0.5)
    out = []
    while (s := p.next()) is not None:
        out.append((s.w_m, s.w_dot_mps))
        if s.k == k_stop - 1:
            p.request_stop("test", emergency=emergency)
    w = np.array(out)[:, 0]
    wd = np.array(out)[:, 1]
    assert w.size == k_stop + (500 if emergency else 2000)
    assert w[-1] == 0.0
    fd = np.diff(w) * FS
    assert np.max(np.abs(fd - 0.5 * (wd[1:] + wd[:-1]))) < 0.02 * np.max(np.abs(wd)) + 1e-3


def test_a_later_longer_stop_does_not_extend_an_estop(profile) -> None:
    p = Player(profile, 1.0, 1.0, 2.0, 0.5)
    for _ in range(5000):
        p.next()
    p.request_stop("e-stop", emergency=True)
    p.next()
    p.request_stop("stop")
    n = 1
    while p.next() is not None:
        n += 1
    assert n == 500


def test_guard_never_lets_a_sample_leave_the_envelope() -> None:
    env = load_envelope()
    g = EnvelopeGuard(env, FS)
    rng = np.random.default_rng(0)
    prev = 0.0
    for x in np.concatenate([np.linspace(0, 0.3, 50), rng.normal(0, 0.2, 500)]):
        w, v, _ = g.apply(float(x), float(rng.normal(0, 3)))
        assert abs(w) <= env.stroke_m and abs(v) <= env.velocity_mps
        assert abs(w - prev) <= env.velocity_mps / FS + 1e-15
        prev = w
    g2 = EnvelopeGuard(env, FS)
    assert g2.apply(0.0005, 0.1) == (0.0005, 0.1, False)


def test_guard_says_when_it_acted_and_on_what() -> None:
    """Hand-worked, on the shipped envelope's stroke with a 1 m/s velocity limit (+/-0.1 m,
    1 m/s; at 1 kHz a 1 mm step limit)."""
    import dataclasses

    env = dataclasses.replace(load_envelope(), velocity_mps=1.0)
    assert (env.stroke_m, env.velocity_mps) == (0.1, 1.0)
    g = EnvelopeGuard(env, FS)
    assert g.apply(0.0009, 0.9) == (0.0009, 0.9, False)  # within everything
    assert g.apply(0.0009, 1.5) == (0.0009, 1.0, True)  # velocity field beyond 1 m/s
    assert g.apply(0.0009, -1.5) == (0.0009, -1.0, True)
    w, v, acted = g.apply(0.0030, 0.5)  # a 2.1 mm step: limited to 1 mm
    assert acted and w == pytest.approx(0.0019, abs=1e-15) and v == 0.5
    g = EnvelopeGuard(env, FS)
    g.prev_m = 0.0995
    w, v, acted = g.apply(0.1004, 0.2)  # beyond the stroke (step within 1 mm): clamped
    assert acted and (w, v) == (0.1, 0.2)
    w, v, acted = g.apply(-0.1, 0.0)  # a step of 0.2 m back: 1 mm of it
    assert acted and w == pytest.approx(0.099, abs=1e-15)
    assert g.apply(0.0985, -0.5) == (0.0985, -0.5, False)  # 0.5 mm down: within again


def test_settle_tapers_to_exactly_zero_from_where_the_guard_left_it() -> None:
    from vbench_core.playback import raised_cosine, settle

    out = settle(-0.0049, 9000, 500, FS)
    assert [s.k for s in out] == list(range(9000, 9500))
    w = np.array([s.w_m for s in out])
    wd = np.array([s.w_dot_mps for s in out])
    assert w[-1] == 0.0 and wd[-1] == 0.0  # at rest, exactly
    s, ds = raised_cosine(np.arange(1, 501) / 500)
    np.testing.assert_allclose(w, -0.0049 * (1 - s), rtol=0, atol=1e-18)
    np.testing.assert_allclose(wd, 0.0049 * ds * 2.0, rtol=0, atol=1e-15)  # fs / n = 2 /s
    # the guard never needs to act on it: peak step pi/2 * 4.9 mm / 500 = 15 um
    assert np.max(np.abs(np.diff(np.concatenate([[-0.0049], w])))) < 1.6e-5


def test_a_stopped_player_stays_done(profile) -> None:
    """Asked again after a stop taper ended, the player must not resume the road."""
    player = Player(profile, 1.0, 1.0, 0.001, 0.5)
    for _ in range(3000):
        player.next()
    player.request_stop("test")
    assert player.next() is not None and player.next() is None and player.state == "done"
    assert [player.next() for _ in range(5)] == [None] * 5
