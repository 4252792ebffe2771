"""NSGA-II and the paper's improved variant (Sect. 2.4) against hand-worked values, and the ZDT
metrics against closed forms."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from analysis.design import local_search, nsga2, operators, pruning, zdt
from analysis.design.hypervolume import hypervolume
from analysis.design.problem import ObjectiveFn, Problem, pool_evaluator
from analysis.design.result import OptimisationError, Result
from analysis.design.survival import (
    crowding_distance,
    dominance_matrix,
    non_dominated_sort,
    survive,
    violation,
)


def test_sbx_beta_eq9_at_known_u() -> None:
    # eta = 1: beta = (2u)^(1/2) below u = 0.5, (2(1-u))^(-1/2) above.
    assert operators.sbx_beta(0.25, 1.0) == pytest.approx(np.sqrt(0.5))
    assert operators.sbx_beta(0.75, 1.0) == pytest.approx(np.sqrt(2.0))
    assert operators.sbx_beta(0.5, 20.0) == pytest.approx(1.0)
    # eta = 2: P(beta <= 0.5) = P(2u <= 0.125) = 0.0625.
    u = (np.arange(100_000) + 0.5) / 100_000
    assert np.mean(operators.sbx_beta(u, 2.0) <= 0.5) == pytest.approx(0.0625, abs=1e-4)


def test_bounded_sbx_children() -> None:
    far = np.array([-1e12]), np.array([1e12])
    lo, hi = operators.sbx_children(np.array([0.4]), np.array([0.6]), *far, np.array([0.25]), 1.0)
    # Far bounds: children 0.5 -/+ beta * 0.1 with beta = sqrt(0.5).
    assert lo[0] == pytest.approx(0.5 - 0.1 * np.sqrt(0.5))
    assert hi[0] == pytest.approx(0.5 + 0.1 * np.sqrt(0.5))
    # Parents on the bounds of [0, 1]: beta = 1 on both sides, alpha = 1, betaq = sqrt(u).
    one = np.array([0.0]), np.array([1.0])
    lo, hi = operators.sbx_children(one[0], one[1], *one, np.array([0.5]), 1.0)
    assert lo[0] == pytest.approx(0.5 * (1.0 - np.sqrt(0.5)))
    assert hi[0] == pytest.approx(0.5 * (1.0 + np.sqrt(0.5)))
    u = np.linspace(0.001, 0.999, 999)
    lo, hi = operators.sbx_children(np.zeros(999), np.ones(999), np.zeros(999), np.ones(999), u, 20)
    assert np.all((lo >= 0.0) & (hi <= 1.0))


def test_ndx_spread() -> None:
    x1, x2 = operators.ndx_children(
        np.array([1.0]), np.array([3.0]), np.array([0.5]), np.array([0.3])
    )
    # mid 2, half-spread 1.481 * (1 - 3) * 0.5 / 2 = -0.7405; phi > 0.5 flips the sign.
    assert (x1[0], x2[0]) == pytest.approx((1.2595, 2.7405))
    x1, x2 = operators.ndx_children(
        np.array([1.0]), np.array([3.0]), np.array([0.5]), np.array([0.7])
    )
    assert (x1[0], x2[0]) == pytest.approx((2.7405, 1.2595))
    # Child distance from the midpoint in units of |p1 - p2|/2: 1.481 |N(0,1)|, RMS 1.481.
    rng = np.random.default_rng(3)
    n = 200_000
    c1, _ = operators.ndx_children(
        np.zeros(n), np.full(n, 2.0), np.abs(rng.standard_normal(n)), rng.random(n)
    )
    assert np.sqrt(np.mean((c1 - 1.0) ** 2)) == pytest.approx(1.481, rel=0.01)
    assert np.mean(c1 - 1.0) == pytest.approx(0.0, abs=0.01)


def test_hybrid_crossover_limits_and_midpoint() -> None:
    p1, p2 = np.array([1.0]), np.array([3.0])
    beta, n_abs, phi = np.array([0.8]), np.array([0.5]), np.array([0.3])
    sbx = operators.hybrid_children(p1, p2, 1.0, beta, n_abs, phi)
    assert (sbx[0][0], sbx[1][0]) == pytest.approx((2.0 - 0.8, 2.0 + 0.8))  # Eq. 8
    ndx = operators.hybrid_children(p1, p2, 0.0, beta, n_abs, phi)
    assert (ndx[0][0], ndx[1][0]) == pytest.approx((1.2595, 2.7405))  # Eqs. 10-11
    # eta = 0.5: spread 0.5 * 0.8 + 0.5 * 1.481 * 0.5 = 0.77025, times Y/2 = -1.
    mix = operators.hybrid_children(p1, p2, 0.5, beta, n_abs, phi)
    assert (mix[0][0], mix[1][0]) == pytest.approx((2.0 - 0.77025, 2.0 + 0.77025))


def test_eta_schedule_eq15() -> None:
    G = 3000
    assert operators.adaptive_eta(0, G) == pytest.approx(0.229966, abs=1e-6)  # lg 3001 = 3.4773
    assert operators.adaptive_eta(1, G) == pytest.approx(0.229970, abs=1e-6)  # lg 3000
    assert operators.adaptive_eta(1500, G) == pytest.approx(0.240064, abs=1e-6)  # lg 1501
    assert operators.adaptive_eta(G - 9, G) == pytest.approx(0.2 + 1 / (1 + np.e))  # lg 10 = 1
    assert operators.adaptive_eta(G, G) == pytest.approx(0.7)  # lg 1 = 0
    etas = [operators.adaptive_eta(g, G) for g in range(G + 1)]
    assert np.all(np.diff(etas) > 0.0)
    with pytest.raises(ValueError):
        operators.adaptive_eta(G + 1, G)


def test_de_threshold_eq17_and_pairs() -> None:
    F1 = np.array([[0.0, 1.0], [0.05, 0.95], [0.1, 0.9], [0.9, 0.1], [1.0, 0.0]])
    # D = (1, 1), |F1| = 5: delta = 2 * 1 / 4 = 0.5 in both objectives.
    assert local_search.de_threshold(F1) == pytest.approx([0.5, 0.5])
    # Only the gap 0.1 -> 0.9 exceeds it; found along f1 and f2, reported once.
    np.testing.assert_array_equal(local_search.de_pairs(F1), [[2, 3]])
    even = np.column_stack([np.linspace(0, 1, 6), np.linspace(1, 0, 6)])
    assert len(local_search.de_pairs(even)) == 0


def test_crowding_distance_hand_made_front() -> None:
    F = np.array([[3.0, 1.0], [0.0, 5.0], [4.0, 0.0], [1.0, 3.0]])
    d = crowding_distance(F)
    assert np.isinf(d[1]) and np.isinf(d[2])  # the extremes of both objectives
    # (1, 3): (3 - 0)/4 + (5 - 1)/5 = 1.55;  (3, 1): (4 - 1)/4 + (3 - 0)/5 = 1.35
    assert d[3] == pytest.approx(1.55)
    assert d[0] == pytest.approx(1.35)
    assert np.all(np.isinf(crowding_distance(F[:2])))


def test_non_dominated_sort_ranks() -> None:
    F = np.array([[1, 5], [2, 3], [4, 1], [3, 4], [5, 5], [2, 3], [4, 2]], dtype=float)
    np.testing.assert_array_equal(non_dominated_sort(F), [0, 0, 0, 1, 2, 0, 1])


def test_constraint_domination() -> None:
    F = np.array([[0.0, 0.0], [5.0, 5.0], [1.0, 1.0], [9.0, 9.0]])
    cv = violation(np.array([[0.3, -1.0], [0.0, -2.0], [0.1, 0.1], [-1.0, 0.0]]))
    np.testing.assert_allclose(cv, [0.3, 0.0, 0.2, 0.0])
    d = dominance_matrix(F, cv)
    assert d[1, 0] and not d[0, 1]  # feasible beats infeasible with better objectives
    assert d[2, 0] and not d[0, 2]  # smaller violation wins among infeasible points
    assert d[1, 3]  # Pareto dominance among feasible points
    np.testing.assert_array_equal(non_dominated_sort(F, cv), [3, 0, 2, 1])


def test_hypervolume_known_fronts() -> None:
    assert hypervolume(np.array([[0.5, 0.5]]), (1.0, 1.0)) == pytest.approx(0.25)
    # Two boxes 1.1 x 0.1 overlapping in 0.1 x 0.1; a dominated point and one beyond the
    # reference point add nothing.
    F = np.array([[0.0, 1.0], [1.0, 0.0], [1.0, 1.0], [1.2, -1.0]])
    assert hypervolume(F, (1.1, 1.1)) == pytest.approx(0.21)
    F3 = np.array([[0.0, 0.0, 0.5], [0.5, 0.5, 0.0]])
    assert hypervolume(F3, (1.0, 1.0, 1.0)) == pytest.approx(0.5 + 0.25 - 0.125)
    # Analytic ZDT fronts at (1.1, 1.1): 1.21 - int(1 - sqrt f) = 1.21 - 1/3, 1.21 - 2/3.
    assert zdt.hv(zdt.true_front("zdt1")) == pytest.approx(1.21 - 1 / 3, abs=1e-4)
    assert zdt.hv(zdt.true_front("zdt2")) == pytest.approx(1.21 - 2 / 3, abs=1e-4)


def test_true_fronts() -> None:
    for name in ("zdt1", "zdt2", "zdt3", "zdt6"):
        pf = zdt.true_front(name)
        assert pf.shape == (10_000, 2)
        assert np.all(non_dominated_sort(pf[::10]) == 0)
    pf3 = zdt.true_front("zdt3")
    assert pf3[:, 1].min() == pytest.approx(-0.7733, abs=1e-3)  # known ZDT3 front bottom
    assert np.sum(np.diff(pf3[:, 0]) > 0.05) == 4  # five disconnected pieces
    # A Pareto-optimal point (x2..n = 0) lands on the front.
    X = np.zeros((1, 30))
    X[0, 0] = 0.25
    F, _ = zdt.zdt1(X)
    assert F[0] == pytest.approx([0.25, 0.5])


def test_spacing_gd_igd() -> None:
    even = np.column_stack([np.linspace(0, 1, 11), np.linspace(1, 0, 11)])
    assert zdt.spacing(even) == pytest.approx(0.0, abs=1e-12)
    # L1 nearest distances 1, 1, 2 (points 0, 1, 3 on a line): std = sqrt(2/9).
    line = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    assert zdt.spacing(line) == pytest.approx(np.sqrt(2.0 / 9.0))
    ref = np.array([[0.0, 1.0], [1.0, 0.0]])
    P = np.array([[0.0, 1.1], [1.2, 0.0]])
    assert zdt.gd(P, ref) == pytest.approx(np.sqrt(0.1**2 + 0.2**2) / 2)  # Eq. 18
    assert zdt.igd(P, ref) == pytest.approx((0.1 + 0.2) / 2)


def test_spacing_matches_pymoo() -> None:
    from pymoo.indicators.spacing import SpacingIndicator  # pinned: a missing pymoo fails

    F = np.random.default_rng(5).random((40, 2))
    assert zdt.spacing(F) == pytest.approx(float(SpacingIndicator()(F)), rel=1e-12)


def test_short_zdt1_run_converges() -> None:
    p = zdt.problem("zdt1")
    r = nsga2.minimize(p, "nsga2", pop_size=40, generations=100, seed=0, ref_point=zdt.HV_REF)
    # Derived: no front beats the true front's HV at HV_REF (0.8767, zdt.hv of zdt.true_front).
    # Regression guard (a golden value, not a property): 0.797-0.818 over seeds 0-7 when
    # written; 0.74 leaves room for a changed survival that is no worse.
    hv_true = zdt.hv(zdt.true_front("zdt1"))
    assert hv_true == pytest.approx(0.8767, abs=1e-4)
    assert 0.74 < r.history.hypervolume[-1] <= hv_true
    assert r.history.evaluations[-1] == 40 * 101
    assert r.history.hypervolume[-1] == pytest.approx(zdt.hv(r.front()[1]))
    r = nsga2.minimize(p, "improved", pop_size=40, generations=100, seed=0, ref_point=zdt.HV_REF)
    # regression guard (golden, seeds 0-7 gave 0.597-0.734 when written), below the true front
    assert 0.52 < r.history.hypervolume[-1] <= hv_true
    assert r.evaluations == 40 * 101  # DE children are part of the N a generation


def test_constrained_run_stays_feasible() -> None:
    def fn(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return X.copy(), 1.0 - X.sum(axis=1, keepdims=True)  # feasible: x1 + x2 >= 1

    p = Problem("halfplane", fn, np.zeros(2), np.ones(2), n_obj=2, n_con=1)
    r = nsga2.minimize(p, "improved", pop_size=20, generations=40, seed=2)
    _, F = r.front()
    assert len(F) > 10
    assert np.all(F.sum(axis=1) >= 1.0 - 1e-12)
    assert np.all(F.sum(axis=1) < 1.05)  # on the front x1 + x2 = 1


def test_same_seed_same_result_and_evaluator_hook() -> None:
    p = zdt.problem("zdt3")
    a = nsga2.minimize(p, "improved", pop_size=20, generations=15, seed=7)
    b = nsga2.minimize(p, "improved", pop_size=20, generations=15, seed=7)
    np.testing.assert_array_equal(a.X, b.X)
    c = nsga2.minimize(p, "improved", pop_size=20, generations=15, seed=8)
    assert not np.array_equal(a.X, c.X)
    with ThreadPoolExecutor(2) as ex:
        d = nsga2.minimize(
            p,
            "improved",
            pop_size=20,
            generations=15,
            seed=7,
            evaluator=pool_evaluator(ex, 3),
        )
    np.testing.assert_array_equal(a.X, d.X)
    with ProcessPoolExecutor(2) as ex:  # the ZDT functions pickle
        e = nsga2.minimize(
            p,
            "improved",
            pop_size=20,
            generations=3,
            seed=7,
            evaluator=pool_evaluator(ex, 2),
        )
    f = nsga2.minimize(p, "improved", pop_size=20, generations=3, seed=7)
    np.testing.assert_array_equal(e.X, f.X)


@pytest.mark.parametrize("algorithm", ["nsga2", "improved"])
def test_resume_continues_identically(tmp_path: Path, algorithm: str) -> None:
    p = zdt.problem("zdt1")
    full = nsga2.minimize(p, algorithm, pop_size=20, generations=20, seed=3, ref_point=zdt.HV_REF)
    ckpt = tmp_path / "run.npz"

    def stop_at_8(res: Result) -> bool:
        if res.generation == 8:
            res.save(ckpt)
            return True
        return False

    part = nsga2.minimize(
        p, algorithm, pop_size=20, generations=20, seed=3, ref_point=zdt.HV_REF, callback=stop_at_8
    )
    assert part.generation == 8
    rest = nsga2.minimize(
        p, algorithm, pop_size=20, generations=20, ref_point=zdt.HV_REF, resume=ckpt
    )
    assert rest.generation == 20
    np.testing.assert_array_equal(rest.X, full.X)
    np.testing.assert_array_equal(rest.history.hypervolume, full.history.hypervolume)
    np.testing.assert_array_equal(rest.history.evaluations, full.history.evaluations)


def test_resume_refuses_another_problem(tmp_path: Path) -> None:
    ckpt = tmp_path / "zdt1.npz"
    nsga2.minimize(zdt.problem("zdt1"), pop_size=10, generations=2, seed=0).save(ckpt)
    with pytest.raises(ValueError, match="problem 'zdt1', not 'zdt2'"):
        nsga2.minimize(zdt.problem("zdt2"), pop_size=10, generations=4, resume=ckpt)
    with pytest.raises(ValueError, match="algorithm 'nsga2', not 'improved'"):
        nsga2.minimize(zdt.problem("zdt1"), "improved", pop_size=10, generations=4, resume=ckpt)
    with pytest.raises(OptimisationError, match="Could not read checkpoint"):
        nsga2.minimize(zdt.problem("zdt1"), pop_size=10, resume=tmp_path / "missing.npz")
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(OptimisationError, match=r"Could not read checkpoint .*junk\.npz"):
        nsga2.minimize(zdt.problem("zdt1"), pop_size=10, resume=tmp_path / "junk.npz")


def test_mutation_within_bounds() -> None:
    rng = np.random.default_rng(0)
    X = rng.random((200, 5))
    xl, xu = np.zeros(5), np.ones(5)
    Y = operators.polynomial_mutation(X, xl, xu, 1.0, 20.0, rng)
    assert np.all((Y >= 0.0) & (Y <= 1.0)) and not np.array_equal(X, Y)
    np.testing.assert_array_equal(operators.polynomial_mutation(X, xl, xu, 0.0, 20.0, rng), X)


def test_zdt_and_metrics_match_pymoo() -> None:
    from pymoo import problems  # pinned in requirements-test.lock: a missing pymoo fails
    from pymoo.indicators.hv import HV
    from pymoo.indicators.igd import IGD

    rng = np.random.default_rng(0)
    for name in ("zdt1", "zdt2", "zdt3", "zdt6"):
        theirs = problems.get_problem(name)
        X = rng.random((20, zdt.N_VAR[name])) ** 4  # near the front: x2..n small
        F = zdt.problem(name).fn(X)[0]
        np.testing.assert_allclose(F, theirs.evaluate(X), rtol=1e-12, atol=1e-14)
        pf = zdt.true_front(name)
        assert zdt.igd(F, pf) == pytest.approx(float(IGD(pf)(F)), rel=1e-9)
        assert zdt.hv(F) == pytest.approx(float(HV(ref_point=np.array(zdt.HV_REF))(F)), abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3", "zdt6"])
def test_pruning_survival_beats_one_pass_crowding_on_sp_and_hv(name: str) -> None:
    """The README's headline claim, at the paper's settings (Sect. 3.1: population 50, 3000
    generations, pc 0.9, pm 0.1, eta 20): over seeds 0-2 the improved variant with pruning
    survival has a smaller mean spacing (SP, Table 6) and a larger mean hypervolume than the
    same operators with the paper's one-pass crowding. (After issue 11's changes to both
    algorithms, improved vs classic under one-pass crowding no longer holds on ZDT3 and ZDT6:
    see the README's table.)"""
    sp: dict[str, list[float]] = {"pruning": [], "crowding": []}
    hv: dict[str, list[float]] = {"pruning": [], "crowding": []}
    for survival in sp:
        for seed in range(3):
            r = nsga2.minimize(
                zdt.problem(name),
                "improved",
                pop_size=50,
                generations=3000,
                seed=seed,
                pc=0.9,
                pm=0.1,
                eta_c=20.0,
                eta_m=20.0,
                survival=survival,
            )
            P = zdt.non_dominated(r.front()[1])
            sp[survival].append(zdt.spacing(P))
            hv[survival].append(zdt.hv(P))
    print(name, {k: (np.mean(sp[k]), np.mean(hv[k])) for k in sp})
    assert np.mean(sp["pruning"]) < np.mean(sp["crowding"])
    assert np.mean(hv["pruning"]) > np.mean(hv["crowding"])


# --- survival and variation (issue 11) ---------------------------------------------------------

# Six points of the front f2 = 1 - f1 (both objectives span 1, so a point's crowding is twice
# the f1 gap between its neighbours): 0.2, 0.45 and 0.47 crowd each other.
LINE = np.array([0.0, 0.2, 0.45, 0.47, 0.79, 1.0])
LINE_F = np.column_stack([LINE, 1.0 - LINE])


def test_pruning_recomputes_the_neighbours_one_pass_crowding_does_not() -> None:
    # One pass: f1 gaps between neighbours 0.45, 0.27, 0.34, 0.53 -> the two lowest, 0.45 and
    # 0.47, both go: f1 gaps of the rest 0.2, 0.59, 0.21.
    keep, _, _ = survive(LINE_F, np.zeros(6), 4, "crowding")
    np.testing.assert_array_equal(LINE[keep], [0.0, 0.2, 0.79, 1.0])
    # Pruning: 0.45 goes (0.27); then 0.2's gap is 0.47 - 0 = 0.47, 0.47's is 0.79 - 0.2 = 0.59,
    # 0.79's 1 - 0.47 = 0.53: 0.2 goes. Gaps of the rest 0.47, 0.32, 0.21.
    keep, rank, crowd = survive(LINE_F, np.zeros(6), 4, "pruning")
    np.testing.assert_array_equal(LINE[keep], [0.0, 0.47, 0.79, 1.0])
    np.testing.assert_array_equal(rank, 0)
    # Crowding among the survivors: 2 * (0.79 - 0) and 2 * (1 - 0.47), extremes infinite.
    np.testing.assert_allclose(crowd, [np.inf, 1.58, 1.06, np.inf])
    k, c = pruning.prune_pcd(LINE_F, 2)
    np.testing.assert_array_equal(LINE[k], [0.0, 0.47, 0.79, 1.0])
    np.testing.assert_allclose(c, [np.inf, 0.0, 0.0, 1.58, 1.06, np.inf])


def test_pruning_drops_duplicates_first() -> None:
    # 0.45 is the most crowded point, but the copy of 0.79 goes first; the first copy stays.
    F = np.vstack([LINE_F, LINE_F[4]])
    k, c = pruning.prune_pcd(F, 1)
    np.testing.assert_array_equal(k, [True] * 6 + [False])
    k, c = pruning.prune_pcd(F, 2)
    np.testing.assert_array_equal(np.flatnonzero(~k), [2, 6])
    # Kept duplicates score 0 (a tournament prefers the distinct point).
    k, c = pruning.prune_pcd(np.vstack([F, LINE_F[4]]), 1)
    assert k.sum() == 7 and c[6] == 0.0 and c[4] > 0.0
    mask = pruning.first_occurrence(np.array([[1.0, 2.0], [0.0, 1.0], [1.0, 2.0]]))
    np.testing.assert_array_equal(mask, [True, True, False])


# Five points near the line f1 + f2 = 1, both objectives spanning 0..1 (normalisation leaves
# them as they are); B = (0.4, 0.63) lies 0.03 behind the line, C = (0.45, 0.55) on it.
BEHIND_F = np.array([[0.0, 1.0], [0.4, 0.63], [0.45, 0.55], [0.7, 0.3], [1.0, 0.0]])


def test_hv_tiebreak_removes_the_neighbour_behind_the_front() -> None:
    # Crowding (sum of the neighbours' gaps): B 0.45 + (1 - 0.55) = 0.90, C (0.7 - 0.4) +
    # (0.63 - 0.3) = 0.63, D (1 - 0.45) + 0.55 = 1.10: pruning removes C, the least crowded.
    k, _ = pruning.prune_pcd(BEHIND_F, 1)
    np.testing.assert_array_equal(np.flatnonzero(~k), [2])
    # C's nearer neighbour is B (L1 0.05 + 0.08 = 0.13 against D's 0.25 + 0.25); exclusive
    # hypervolume B (0.45 - 0.4) (1 - 0.63) = 0.0185 < C (0.7 - 0.45) (0.63 - 0.55) = 0.02:
    # with the tie-break B, the point behind the front, goes instead.
    k, c = pruning.prune_pcd_hv(BEHIND_F, 1)
    np.testing.assert_array_equal(np.flatnonzero(~k), [1])
    # Crowding of the survivors as pruning's: A, E infinite; C (0.7 - 0) + (1 - 0.3) = 1.4,
    # D (1 - 0.45) + (0.55 - 0) = 1.1.
    np.testing.assert_allclose(c, [np.inf, 0.0, 1.4, 1.1, np.inf])
    keep, _, crowd = survive(BEHIND_F, np.zeros(5), 4, "pruning-hv")
    np.testing.assert_array_equal(keep, [0, 2, 3, 4])
    np.testing.assert_allclose(crowd, [np.inf, 1.4, 1.1, np.inf])
    # Larger hypervolume left than pruning leaves (reference (1.1, 1.1)).
    k_pcd, _ = pruning.prune_pcd(BEHIND_F, 1)
    ref = (1.1, 1.1)
    assert hypervolume(BEHIND_F[keep], ref) > hypervolume(BEHIND_F[k_pcd], ref)


def test_hv_tiebreak_keeps_pruning_where_the_neighbour_contributes_more() -> None:
    # On the evenly-ish spaced line front of the pruning test the least crowded point (0.45)
    # has the smaller hypervolume contribution of it and its neighbour 0.47 ((0.47 - 0.45)
    # (1 - 0.2 - (1 - 0.45)) = 0.005 against (0.79 - 0.47)(0.55 - 0.53) = 0.0064), and at the
    # next two steps the nearer neighbour of the least crowded point (0.2, then 0.79) is an
    # extreme, which always stays: the same survivors as pruning.
    for n_remove in range(4):
        np.testing.assert_array_equal(
            pruning.prune_pcd_hv(LINE_F, n_remove)[0], pruning.prune_pcd(LINE_F, n_remove)[0]
        )


@pytest.mark.parametrize("survival", ["pruning-hv", "even"])
def test_two_objective_cuts_are_for_two_objectives(survival: str) -> None:
    rng = np.random.default_rng(4)
    F = rng.random((30, 3))
    F = F[non_dominated_sort(F) == 0]
    prune = {"pruning-hv": pruning.prune_pcd_hv, "even": pruning.prune_even}[survival]
    with pytest.raises(ValueError, match="two objectives"):
        prune(F, 2)
    # In survival, three objectives fall back to the M-nearest-neighbour pruning of "pruning".
    a = survive(F, np.zeros(len(F)), len(F) - 3, "pruning")
    b = survive(F, np.zeros(len(F)), len(F) - 3, survival)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)


def test_hv_tiebreak_survival_converges_closer_on_zdt1() -> None:
    """The reason for "pruning-hv" (design/nsga2.py): crowding alone leaves the first front a
    little behind ZDT1's true front. Population 50, 500 generations, seed 0: pruning's GD is
    about 5e-4, the tie-break's about 5e-5 (profiled 2-5e-4 against 1-2e-5 at 1000 generations,
    seeds 0-5); the assertion asks for a factor 3 and a larger hypervolume, at the same
    evaluations."""
    pf = zdt.true_front("zdt1")
    out = {}
    for survival in ("pruning", "pruning-hv"):
        r = nsga2.minimize(
            zdt.problem("zdt1"), "improved", pop_size=50, generations=500, seed=0, survival=survival
        )
        P = zdt.non_dominated(r.front()[1])
        out[survival] = (zdt.gd(P, pf), zdt.hv(P), r.evaluations)
    print(out)
    assert out["pruning-hv"][0] < out["pruning"][0] / 3.0
    assert out["pruning-hv"][1] > out["pruning"][1]
    assert out["pruning-hv"][2] == out["pruning"][2] == 50 * 501


@pytest.mark.parametrize("n_obj", [2, 3])
def test_pruning_matches_pymoo(n_obj: int) -> None:
    """Same survivors as pymoo's calc_pcd / calc_mnn (RankAndCrowding "pcd" / "mnn") on random
    non-dominated fronts, cutting at most down to the extremes (where both break ties anyhow)."""
    pcd = pytest.importorskip("pymoo.functions.standard.pruning_cd").calc_pcd
    mnn = pytest.importorskip("pymoo.functions.standard.mnn").calc_mnn
    rng = np.random.default_rng(11)
    for _ in range(40):
        n = int(rng.integers(10, 80))
        if n_obj == 2:
            f1 = rng.random(n)
            F = np.column_stack([f1, 1.0 - np.sqrt(f1)])
        else:
            F = rng.random((n, 3))
            F /= np.linalg.norm(F, axis=1, keepdims=True)  # points of the unit sphere
        n_remove = int(rng.integers(0, n - 2 * n_obj))
        ours, theirs = (pruning.prune_pcd, pcd) if n_obj == 2 else (pruning.prune_mnn, mnn)
        keep, _ = ours(F, n_remove)
        d = theirs(F.copy(), n_remove=n_remove)
        expected = np.zeros(n, dtype=bool)
        expected[np.argsort(-d, kind="stable")[: n - n_remove]] = True
        np.testing.assert_array_equal(keep, expected)


def test_mnn_crowding_hand_worked() -> None:
    # Seven points in 3-D: the six extremes of the unit cube's axes (+/- 1 on each axis,
    # normalised to 0 and 1) and the centre. The centre's three nearest: squared distance
    # 0.25 each (0.5 per axis after normalising) -> product 0.25^3.
    F = np.vstack([np.eye(3), -np.eye(3), np.zeros((1, 3))])
    keep, c = pruning.prune_mnn(F, 0)
    assert keep.all() and np.all(np.isinf(c[:6]))
    assert c[6] == pytest.approx(0.25**3)


def test_tournament_plays_everyone_twice() -> None:
    rank = np.array([0, 1, 1, 2, 3, 3])
    crowd = np.array([1.0, 5.0, 2.0, 1.0, 1.0, 1.0])
    rng = np.random.default_rng(4)
    for _ in range(50):
        w = operators.tournament(rank, crowd, 6, rng)
        counts = np.bincount(w, minlength=6)
        assert counts[0] == 2  # the best plays twice and always wins
        assert counts[4] + counts[5] <= 2  # the worst two win only against each other
        # With a strict order the worst plays twice and never wins (draws with replacement
        # would let it win whenever it met itself).
        strict = operators.tournament(np.arange(6), crowd, 6, rng)
        assert np.bincount(strict, minlength=6)[0] == 2 and 5 not in strict
    assert len(operators.tournament(rank, crowd, 20, rng)) == 20


def test_hybrid_uses_the_bounded_sbx_spread() -> None:
    """With eta = 1 the hybrid is bounded SBX, draw for draw; parents near the bound get
    children inside the box without clipping (unbounded Eq. 9 put 5 % of them on the bound)."""
    rng = np.random.default_rng(0)
    P1, P2 = rng.random((500, 10)) * 0.02, rng.random((500, 10))
    xl, xu = np.zeros(10), np.ones(10)
    a = operators.crossover(P1, P2, xl, xu, 1.0, 20.0, np.random.default_rng(1))
    b = operators.crossover(P1, P2, xl, xu, 1.0, 20.0, np.random.default_rng(1), hybrid_eta=1.0)
    np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(a[1], b[1], rtol=0, atol=1e-15)
    assert np.mean(np.vstack(a) == 0.0) < 1e-3
    # Unclipped, the old reading (beta of Eq. 9 whatever the bounds) leaves the box.
    u = rng.random((500, 10))
    y1, y2 = np.minimum(P1, P2), np.maximum(P1, P2)
    lo_old, _ = operators.hybrid_children(y1, y2, 1.0, operators.sbx_beta(u, 20.0), u, u)
    lo_new, _ = operators.hybrid_children(
        y1, y2, 1.0, operators.sbx_betaq(y1, y2, xl, xu, u, 20.0)[0], u, u
    )
    assert np.mean(lo_old < 0.0) > 0.01 and np.all(lo_new >= -1e-15)


def test_offspring_are_distinct_from_each_other_and_the_parents() -> None:
    rng = np.random.default_rng(2)
    X = rng.random((8, 3))
    rank, crowd = np.zeros(8, dtype=int), np.ones(8)
    calls = []

    def copies_then_new(P1: np.ndarray, P2: np.ndarray) -> np.ndarray:
        calls.append(len(P1))
        kids = np.vstack([P1, P2])  # exact copies of parents
        if len(calls) > 1:
            kids[: len(kids) // 2] = rng.random((len(kids) // 2, 3))
            kids[1] = kids[0]  # and a copy of a sibling
        return kids

    Q = nsga2._offspring(X, np.zeros((0, 3)), 7, rank, crowd, rng, copies_then_new)
    assert Q.shape == (7, 3)
    assert pruning.first_occurrence(np.vstack([X, Q]))[8:].all()
    assert calls[0] == 4 and len(calls) > 2
    # A mating that only copies: MATING_TRIES tries, then the copies fill the budget.
    calls.clear()

    def copies(P1: np.ndarray, P2: np.ndarray) -> np.ndarray:
        calls.append(len(P1))
        return np.vstack([P1, P2])

    Q = nsga2._offspring(X, np.zeros((0, 3)), 7, rank, crowd, rng, copies)
    assert Q.shape == (7, 3) and len(calls) == nsga2.MATING_TRIES
    assert not pruning.first_occurrence(np.vstack([X, Q]))[8:].any()


def test_every_generation_spends_n_evaluations_in_one_batch() -> None:
    sizes: list[int] = []

    def counting(fn: ObjectiveFn, X: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        sizes.append(len(X))
        return fn(X)

    for algorithm in ("nsga2", "improved"):
        sizes.clear()
        r = nsga2.minimize(
            zdt.problem("zdt3"),
            algorithm,
            pop_size=30,
            generations=25,
            seed=1,
            evaluator=counting,
        )
        assert sizes == [30] * 26
        assert r.evaluations == 30 * 26
        np.testing.assert_array_equal(r.history.evaluations, 30 * np.arange(1, 27))
        assert 1 <= r.n_front <= 30


def test_survival_options_and_resume_refuses_the_other(tmp_path: Path) -> None:
    p = zdt.problem("zdt1")
    a = nsga2.minimize(p, "improved", pop_size=20, generations=10, seed=3, survival="crowding")
    b = nsga2.minimize(p, "improved", pop_size=20, generations=10, seed=3)
    assert a.survival == "crowding" and b.survival == "pruning"
    assert not np.array_equal(a.X, b.X)
    b.save(tmp_path / "b.npz")
    assert Result.load(tmp_path / "b.npz").survival == "pruning"
    with pytest.raises(OptimisationError, match="survival 'pruning', not 'crowding'"):
        nsga2.minimize(
            p,
            "improved",
            pop_size=20,
            generations=12,
            survival="crowding",
            resume=tmp_path / "b.npz",
        )
    with pytest.raises(ValueError, match="survival must be one of"):
        nsga2.minimize(p, survival="spea2")
    c = nsga2.minimize(p, "improved", pop_size=20, generations=10, seed=3, survival="pruning-hv")
    c.save(tmp_path / "c.npz")
    assert Result.load(tmp_path / "c.npz").survival == "pruning-hv"
    with pytest.raises(OptimisationError, match="'pruning-hv', not 'pruning'"):
        nsga2.minimize(p, "improved", pop_size=20, generations=12, resume=tmp_path / "c.npz")


@pytest.mark.parametrize(
    ("algo", "survival"),
    [
        ("ours-improved", "even"),
        ("ours-improved-hv", "pruning-hv"),
        ("ours-improved-pcd", "pruning"),
        ("ours-nsga2-crowding", "crowding"),
    ],
)
def test_bench_zdt_runs_each_label_with_its_survival(algo: str, survival: str) -> None:
    """The benchmark's labels run the survival they name (at this seed and size the four
    survivals give four different fronts: SP 0.094, 0.059, 0.092, 0.077 for the improved
    variant)."""
    from analysis.bench import bench_zdt

    cfg = {"pop_size": 12, "generations": 15, "pc": 0.9, "pm": 0.1, "eta_c": 20.0, "eta_m": 20.0}
    row = bench_zdt.run_one("zdt1", algo, 2, cfg)
    r = nsga2.minimize(
        zdt.problem("zdt1"),
        algo.split("-")[1],
        pop_size=12,
        generations=15,
        seed=2,
        survival=survival,
    )
    P = zdt.non_dominated(r.front()[1])
    assert row["SP"] == zdt.spacing(P) and row["HV"] == zdt.hv(P)
    assert row["evaluations"] == r.evaluations == 12 * 16
