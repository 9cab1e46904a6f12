"""Pure, vectorised kernels of CMA-ES, after Hansen (2016), "The CMA Evolution Strategy: A
Tutorial", arXiv:1604.00772 (equation numbers below are the tutorial's).

Arrays in, new arrays out; no per-individual Python loop. The strategy parameters are a pure
function of ``λ`` and ``d`` (:func:`strategy`), memoised.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class Strategy:
    """The default strategy parameters of the tutorial's Table 1 for ``λ`` offspring in ``d`` dimensions."""

    lam: int
    mu: int
    weights: np.ndarray  # (λ,): the first μ positive and summing to 1, the rest negative (active CMA)
    mu_eff: float
    c_sigma: float
    d_sigma: float
    c_c: float
    c_1: float
    c_mu: float
    chi_n: float  # E||N(0, I)||


def default_population_size(d: int) -> int:
    """``λ = 4 + ⌊3 ln d⌋`` (Table 1)."""
    return 4 + int(3 * math.log(d))


@lru_cache(maxsize=256)
def strategy(lam: int, d: int) -> Strategy:
    """Table 1 and Eqs. (49)–(53), including the negative weights of active CMA.

    For ``λ < 4`` (too few offspring for the formulas) the negative weights are left at 0.
    """
    mu = max(1, lam // 2)
    raw = math.log((lam + 1) / 2) - np.log(np.arange(1, lam + 1))  # w'_i, Eq. (49)
    pos, neg = raw[:mu], raw[mu:]
    if pos.sum() <= 0:  # λ = 1: the one offspring is the new mean
        pos = np.ones(mu)
    mu_eff = pos.sum() ** 2 / (pos**2).sum()
    c_sigma = (mu_eff + 2) / (d + mu_eff + 5)
    d_sigma = 1 + 2 * max(0.0, math.sqrt((mu_eff - 1) / (d + 1)) - 1) + c_sigma
    c_c = (4 + mu_eff / d) / (d + 4 + 2 * mu_eff / d)
    alpha_cov = 2.0
    c_1 = alpha_cov / ((d + 1.3) ** 2 + mu_eff)
    c_mu = min(1 - c_1, alpha_cov * (mu_eff - 2 + 1 / mu_eff) / ((d + 2) ** 2 + alpha_cov * mu_eff / 2))
    weights = np.zeros(lam)
    weights[:mu] = pos / pos.sum()
    neg = neg[neg < 0]
    if neg.size and c_mu > 0 and lam >= 4:
        mu_eff_neg = neg.sum() ** 2 / (neg**2).sum()
        alpha = min(1 + c_1 / c_mu, 1 + 2 * mu_eff_neg / (mu_eff + 2), (1 - c_1 - c_mu) / (d * c_mu))
        weights[lam - neg.size:] = alpha * neg / np.abs(neg).sum()
    weights.flags.writeable = False
    chi_n = math.sqrt(d) * (1 - 1 / (4 * d) + 1 / (21 * d * d))
    return Strategy(lam, mu, weights, float(mu_eff), c_sigma, d_sigma, c_c, c_1, float(c_mu), chi_n)


def sample(mean: np.ndarray, sigma: float, B: np.ndarray, D: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Offspring ``x_k = m + σ B D z_k`` for standard normal ``z`` (λ, d), Eqs. (38)–(40)."""
    return mean + sigma * (z * D) @ B.T


def injection_limit(d: int) -> float:
    """The longest Mahalanobis step an injected solution may contribute: ``√d + 2d/(d+2)``
    (Hansen 2011, "Injecting external solutions into CMA-ES", arXiv:1110.4181)."""
    return math.sqrt(d) + 2 * d / (d + 2)


def recombine(offspring: np.ndarray, X: np.ndarray | None, costs: np.ndarray, mean: np.ndarray, sigma: float,
              B: np.ndarray, D: np.ndarray, s: Strategy):
    """Selection and recombination, Eqs. (41)–(42).

    Returns the new mean ``m + σ y_w`` (``c_m = 1``), the steps ``y_k:λ`` sorted from best to
    worst by ``costs``, and ``y_w = Σ_{i≤μ} w_i y_i:λ``. A step is that of the sampled
    offspring, ``(x − m)/σ``; where ``X`` (the evaluated positions) is given and an offspring
    was moved into the box, the step is that of the evaluated position instead, as an injected
    solution: shortened to the Mahalanobis length :func:`injection_limit`.
    """
    order = np.argsort(costs, kind="stable")
    sampled = offspring[order]
    y = (sampled - mean) / sigma
    if X is not None:
        evaluated = X[order]
        moved = np.any(evaluated != sampled, axis=1)
        if moved.any():
            ym = (evaluated[moved] - mean) / sigma
            z = inverse_sqrt_times(B, D, ym)
            norm = np.sqrt(np.einsum("ij,ij->i", z, z))
            y[moved] = ym * np.minimum(1.0, injection_limit(mean.shape[0]) / np.maximum(norm, 1e-300))[:, None]
    y_w = s.weights[: s.mu] @ y[: s.mu]
    return mean + sigma * y_w, y, y_w


def inverse_sqrt_times(B: np.ndarray, D: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``C^{-1/2} v = B D^{-1} Bᵀ v`` (rows of ``v`` for a 2-D ``v``)."""
    return (v @ B / D) @ B.T


def step_size(p_sigma: np.ndarray, sigma: float, B, D, y_w: np.ndarray, s: Strategy):
    """Cumulative step-size adaptation (CSA), Eqs. (43)–(44): new ``p_σ`` and ``σ``."""
    p_sigma = (1 - s.c_sigma) * p_sigma + math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff) * inverse_sqrt_times(B, D, y_w)
    sigma = sigma * math.exp(s.c_sigma / s.d_sigma * (float(np.linalg.norm(p_sigma)) / s.chi_n - 1))
    return p_sigma, sigma


def covariance(C, B, D, p_c, p_sigma, y, y_w, generation: int, s: Strategy):
    """Covariance matrix adaptation, Eqs. (45)–(47), with active (negative) weights.

    ``h_σ`` stalls ``p_c`` while ``||p_σ||`` is large; ``generation`` counts the updates since
    the (re)start, this one included. Negative weights are rescaled by ``d / ||C^{-1/2} y||²``
    (Eq. 46). Returns the new ``C``, its eigendecomposition ``B``, ``D`` (``C = B D² Bᵀ``) and ``p_c``.
    """
    d = C.shape[0]
    norm = float(np.linalg.norm(p_sigma)) / math.sqrt(1 - (1 - s.c_sigma) ** (2 * generation))
    h_sigma = 1.0 if norm < (1.4 + 2 / (d + 1)) * s.chi_n else 0.0
    p_c = (1 - s.c_c) * p_c + h_sigma * math.sqrt(s.c_c * (2 - s.c_c) * s.mu_eff) * y_w
    w = np.array(s.weights[: y.shape[0]])
    negative = w < 0
    if negative.any():
        z = inverse_sqrt_times(B, D, y[negative])
        w[negative] *= d / np.maximum(np.einsum("ij,ij->i", z, z), 1e-300)
    delta = (1 - h_sigma) * s.c_c * (2 - s.c_c)
    C = ((1 + s.c_1 * delta - s.c_1 - s.c_mu * s.weights.sum()) * C
         + s.c_1 * np.outer(p_c, p_c) + s.c_mu * (y.T * w) @ y)
    C = (C + C.T) / 2
    eigenvalues, B = np.linalg.eigh(C)
    D = np.sqrt(np.maximum(eigenvalues, 1e-300))
    return C, B, D, p_c


def is_flat(costs: np.ndarray) -> bool:
    """The best cost equals the 75th-percentile one (pycma's flat-fitness test)."""
    ranked = np.sort(costs)
    return bool(ranked.size > 1 and ranked[0] >= ranked[int(0.75 * ranked.size)])


def should_restart(
    costs: np.ndarray, recent_best: tuple[float, ...], mean, sigma: float, sigma0: float, C, B, D, p_c,
    generation: int, flat_generations: int, *, tol_fun: float, tol_fun_hist: float, tol_x: float,
    max_condition: float, tol_flat: int,
) -> str | None:
    """The stopping criteria of a CMA-ES run that IPOP restarts on (Hansen 2009, "Benchmarking a
    BI-population CMA-ES on the BBOB-2009 function testbed"; pycma's defaults): the name of the
    first one met, or ``None``.

    ``tolfun``: the current and recent best costs within ``tol_fun``; ``tolfunhist``: the
    recent best costs within ``tol_fun_hist``; ``tolflatfitness``: more than ``tol_flat``
    generations in a row with a flat ranking (:func:`is_flat`);
    ``tolx``: every step ``σ·max(√C_ii, |p_c,i|)`` below ``tol_x · σ₀``; ``conditioncov``:
    condition number of ``C`` above ``max_condition``; ``noeffectaxis``/``noeffectcoord``: a
    step of ``0.1 σ`` along a principal axis / ``0.2 σ`` along a coordinate leaves the mean
    unchanged.
    """
    finite = costs[np.isfinite(costs)]
    if finite.size == 0:
        return None
    d = mean.shape[0]
    full = len(recent_best) >= 10 + math.ceil(30 * d / costs.shape[0])
    if full:
        spread = max(max(recent_best), finite.max()) - min(min(recent_best), finite.min())
        if spread < tol_fun:
            return "tolfun"
        if max(recent_best) - min(recent_best) < tol_fun_hist:
            return "tolfunhist"
    if flat_generations > tol_flat:
        return "tolflatfitness"
    if np.all(sigma * np.maximum(np.sqrt(np.diag(C)), np.abs(p_c)) < tol_x * sigma0):
        return "tolx"
    if (D.max() / D.min()) ** 2 > max_condition:
        return "conditioncov"
    axis = generation % d
    if np.all(mean == mean + 0.1 * sigma * D[axis] * B[:, axis]):
        return "noeffectaxis"
    if np.any(mean == mean + 0.2 * sigma * np.sqrt(np.diag(C))):
        return "noeffectcoord"
    return None
