"""Mating operators of NSGA-II and the paper's improved variant (Sect. 2.4), in decision space:
binary tournament, bounded SBX (Eqs. 8-9), NDX (Eqs. 10-11), the adaptive hybrid crossover
(Eqs. 12-15) and polynomial mutation. :mod:`analysis.design.nsga2`'s docstring gives the readings
of the paper's equations used here."""

from __future__ import annotations

import numpy as np

NDX_SCALE = 1.481  # Eqs. 10-13
SBX_VAR_PROB = 0.5  # Deb's SBX: chance that a variable of a crossing pair is recombined
SBX_EPS = 1e-14  # parents closer than this in a variable are copied, not recombined


def tournament(rank: np.ndarray, crowd: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` winners of binary tournaments: lower rank wins, then larger crowding, then a coin.

    The competitors are consecutive entries of shuffled permutations of the population, as many
    as ``2 n`` draws need (Deb's code, pymoo's ``TournamentSelection``): with ``n`` equal to the
    population size every individual plays exactly twice, so the best one is picked twice and
    the worst never.
    """
    size = len(rank)
    perms = np.concatenate([rng.permutation(size) for _ in range(-(-2 * n // size))])
    a, b = perms[: 2 * n].reshape(n, 2).T
    a_wins = (rank[a] < rank[b]) | ((rank[a] == rank[b]) & (crowd[a] > crowd[b]))
    b_wins = (rank[b] < rank[a]) | ((rank[a] == rank[b]) & (crowd[b] > crowd[a]))
    coin = rng.random(n) < 0.5
    return np.where(a_wins | (~b_wins & coin), a, b)


def sbx_beta(u: np.ndarray | float, eta_c: float) -> np.ndarray:
    """Spread factor of unbounded SBX (Eq. 9): ``(2u)^(1/(eta+1))`` for ``u <= 0.5``, else
    ``(2(1-u))^(-1/(eta+1))``; ``u`` uniform on (0, 1)."""
    u = np.asarray(u, dtype=float)
    e = 1.0 / (eta_c + 1.0)
    with np.errstate(divide="ignore"):
        return np.where(u <= 0.5, (2.0 * u) ** e, (2.0 * (1.0 - u)) ** -e)


def sbx_betaq(
    y1: np.ndarray,
    y2: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    u: np.ndarray,
    eta_c: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Spread factors of bounded SBX (Deb's NSGA-II code) for ``y1 < y2``, given the uniform draw
    ``u``: the Eq. 9 distribution truncated so that ``(y1 + y2)/2 - beta_lo (y2 - y1)/2 >= xl``
    and ``(y1 + y2)/2 + beta_hi (y2 - y1)/2 <= xu``. Returns ``(beta_lo, beta_hi)``; with far
    bounds both equal :func:`sbx_beta` of ``u``."""
    delta = y2 - y1
    e = 1.0 / (eta_c + 1.0)

    def betaq(beta: np.ndarray) -> np.ndarray:
        alpha = 2.0 - beta ** -(eta_c + 1.0)
        lo = u <= 1.0 / alpha
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(lo, (u * alpha) ** e, (1.0 / (2.0 - u * alpha)) ** e)

    with np.errstate(invalid="ignore", divide="ignore"):
        return betaq(1.0 + 2.0 * (y1 - xl) / delta), betaq(1.0 + 2.0 * (xu - y2) / delta)


def sbx_children(
    y1: np.ndarray,
    y2: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    u: np.ndarray,
    eta_c: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Bounded SBX (Deb's NSGA-II code) for ``y1 < y2``, given the uniform draw ``u``.

    The spread distribution is truncated so that children fall within ``[xl, xu]``; with far
    bounds the children are ``(y1 + y2)/2 -/+ beta (y2 - y1)/2`` with ``beta`` from Eq. 9.
    Returns the lower and the upper child, clipped to the bounds.
    """
    b_lo, b_hi = sbx_betaq(y1, y2, xl, xu, u, eta_c)
    delta = y2 - y1
    c1 = 0.5 * ((y1 + y2) - b_lo * delta)
    c2 = 0.5 * ((y1 + y2) + b_hi * delta)
    return np.clip(c1, xl, xu), np.clip(c2, xl, xu)


def ndx_children(
    p1: np.ndarray, p2: np.ndarray, n_abs: np.ndarray, phi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Normal distribution crossover (Eqs. 10-11), given ``|N(0,1)|`` draws and uniform ``phi``:
    ``(p1 + p2)/2 +/- 1.481 (p1 - p2) |N| / 2``, the sign of child 1 positive for ``phi <= 0.5``."""
    s = np.where(phi <= 0.5, 1.0, -1.0)
    half = 0.5 * NDX_SCALE * (p1 - p2) * n_abs * s
    mid = 0.5 * (p1 + p2)
    return mid + half, mid - half


def hybrid_children(
    p1: np.ndarray,
    p2: np.ndarray,
    eta: float,
    beta: np.ndarray,
    n_abs: np.ndarray,
    phi: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Adaptive hybrid crossover (Eqs. 12-14, read as in :mod:`.nsga2`'s docstring), unclipped.

    ``x1,2 = X/2 +/- Y/2 (eta beta + (1 - eta) s 1.481 |N|)``, ``X = p1 + p2``, ``Y = p1 - p2``,
    ``s = +1`` for ``phi <= 0.5`` else -1; ``eta`` is the Eq. 15 weight of SBX.
    """
    s = np.where(phi <= 0.5, 1.0, -1.0)
    spread = eta * beta + (1.0 - eta) * s * NDX_SCALE * n_abs
    X, Y = p1 + p2, p1 - p2
    return 0.5 * (X + spread * Y), 0.5 * (X - spread * Y)


def adaptive_eta(g: int, G: int) -> float:
    """SBX weight of the hybrid crossover at iteration ``g`` of ``G`` (Eq. 15, lg = log10):
    ``0.2 + 1/(1 + exp(|log10(G - g + 1)|))``; g = 1 is the first generation, g = G the last (0.7).
    """
    if G < 1 or not 0 <= g <= G:
        raise ValueError(f"need 0 <= g <= G and G >= 1, got g={g}, G={G}")
    return 0.2 + 1.0 / (1.0 + np.exp(abs(np.log10(G - g + 1))))


def crossover(
    P1: np.ndarray,
    P2: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    pc: float,
    eta_c: float,
    rng: np.random.Generator,
    hybrid_eta: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Children of parent rows ``P1``, ``P2`` (pairs, n_var): bounded SBX, or the Eq. 12-13 hybrid
    with SBX weight ``hybrid_eta``. A pair crosses with probability ``pc``, each of its variables
    with probability 0.5, and the two children swap each variable with probability 0.5."""
    n, m = P1.shape
    cross = (rng.random(n) < pc)[:, None] & (rng.random((n, m)) < SBX_VAR_PROB)
    cross &= np.abs(P1 - P2) > SBX_EPS
    u = rng.random((n, m))
    swap = rng.random((n, m)) < 0.5
    y1, y2 = np.minimum(P1, P2), np.maximum(P1, P2)
    with np.errstate(invalid="ignore", divide="ignore"):
        b_lo, b_hi = sbx_betaq(y1, y2, xl, xu, u, eta_c)
    if hybrid_eta is None:
        mid, half = 0.5 * (y1 + y2), 0.5 * (y2 - y1)
        lo, hi = mid - b_lo * half, mid + b_hi * half
    else:
        # Eqs. 12-13 with the bounded SBX spread on each side: the SBX part never leaves the
        # box; only the NDX part can, and is clipped.
        n_abs = np.abs(rng.standard_normal((n, m)))
        phi = rng.random((n, m))
        lo, _ = hybrid_children(y1, y2, hybrid_eta, b_lo, n_abs, phi)
        _, hi = hybrid_children(y1, y2, hybrid_eta, b_hi, n_abs, phi)
    lo, hi = np.clip(lo, xl, xu), np.clip(hi, xl, xu)
    first_low = P1 <= P2  # child 1 is the one on parent 1's side before the swap
    c1, c2 = np.where(first_low, lo, hi), np.where(first_low, hi, lo)
    c1, c2 = np.where(swap, c2, c1), np.where(swap, c1, c2)
    return np.where(cross, c1, P1), np.where(cross, c2, P2)


def polynomial_mutation(
    X: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    pm: float,
    eta_m: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Bounded polynomial mutation (Deb's code) of each variable with probability ``pm``."""
    mutate = rng.random(X.shape) < pm
    u = rng.random(X.shape)
    span = xu - xl
    d1, d2 = (X - xl) / span, (xu - X) / span
    e = 1.0 / (eta_m + 1.0)
    lo = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1) ** (eta_m + 1.0)
    hi = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2) ** (eta_m + 1.0)
    with np.errstate(invalid="ignore"):
        dq = np.where(u <= 0.5, lo**e - 1.0, 1.0 - hi**e)
    return np.where(mutate, np.clip(X + dq * span, xl, xu), X)
