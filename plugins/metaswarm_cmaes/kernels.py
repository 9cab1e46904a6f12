"""Pure, vectorised kernels of CMA-ES, after Hansen (2016), "The CMA Evolution Strategy: A
Tutorial", arXiv:1604.00772 (equation numbers below are the tutorial's).

Arrays in, new arrays out; no per-individual Python loop. The strategy parameters are a pure
function of ``λ`` and ``d`` (:func:`strategy`), memoised.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


#: The readings of the default strategy parameters :func:`strategy` offers.
READINGS = ("pycma", "tutorial")


@dataclass(frozen=True)
class Strategy:
    """The default strategy parameters for ``λ`` offspring in ``d`` dimensions (:func:`strategy`)."""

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
    h_sigma_limit: float  # h_sigma = 1 while ||p_sigma|| / sqrt(1 - (1 - c_sigma)^(2g)) is below this


def default_population_size(d: int) -> int:
    """``λ = 4 + ⌊3 ln d⌋`` (Table 1)."""
    return 4 + int(3 * math.log(d))


def strategy(lam: int, d: int, reading: str = "pycma") -> Strategy:
    """Table 1 and Eqs. (49)–(53), including the negative weights of active CMA, in one of two
    readings (:data:`READINGS`):

    - ``"tutorial"``: Table 1 as printed, ``c_σ = (μ_eff + 2)/(d + μ_eff + 5)``,
      ``c_μ = min(1 − c_1, α_cov (μ_eff − 2 + 1/μ_eff)/((d + 2)² + α_cov μ_eff/2))`` and the
      ``h_σ`` test of Eq. (45), ``||p_σ||/√(1 − (1 − c_σ)^{2g}) < (1.4 + 2/(d + 1)) E||N(0, I)||``;
    - ``"pycma"`` (pycma 4's defaults): ``c_σ = min(1/2, (μ_eff + 2)/(d + μ_eff + 3))``, the
      offset ``1/4`` in ``c_μ``'s numerator (``1/4 + μ_eff − 2 + 1/μ_eff``), the factor
      ``a = max(1, 3 (1 − 2^{−d/9}))`` on the root in ``d_σ`` and the test
      ``||p_σ||²/(1 − (1 − c_σ)^{2g}) < d (2 + 4/(d + 1))``.

    ``d_σ = 1 + 2 max(0, a √((μ_eff − 1)/(d + 1)) − 1) + c_σ`` (``a = 1`` in the tutorial),
    ``c_c``, ``c_1`` and the weights' formula are the same in both (the negative weights follow from ``c_1`` and ``c_μ``). For
    ``λ < 4`` (too few offspring for the formulas) the negative weights are left at 0.
    """
    if reading not in READINGS:
        raise ValueError(f"reading = {reading!r} is invalid: choose one of {', '.join(READINGS)}")
    return _strategy(int(lam), int(d), reading)


@lru_cache(maxsize=256)
def _strategy(lam: int, d: int, reading: str) -> Strategy:
    pycma = reading == "pycma"
    mu = max(1, lam // 2)
    raw = math.log((lam + 1) / 2) - np.log(np.arange(1, lam + 1))  # w'_i, Eq. (49)
    pos, neg = raw[:mu], raw[mu:]
    if pos.sum() <= 0:  # λ = 1: the one offspring is the new mean
        pos = np.ones(mu)
    mu_eff = pos.sum() ** 2 / (pos**2).sum()
    c_sigma = min(0.5, (mu_eff + 2) / (d + mu_eff + 3)) if pycma else (mu_eff + 2) / (d + mu_eff + 5)
    attenuation = max(1.0, 3 * (1 - 0.5 ** (d / 9))) if pycma else 1.0
    d_sigma = 1 + 2 * max(0.0, attenuation * math.sqrt((mu_eff - 1) / (d + 1)) - 1) + c_sigma
    c_c = (4 + mu_eff / d) / (d + 4 + 2 * mu_eff / d)
    alpha_cov = 2.0
    c_1 = alpha_cov / ((d + 1.3) ** 2 + mu_eff)
    offset = 0.25 if pycma else 0.0
    c_mu = min(1 - c_1, alpha_cov * (offset + mu_eff - 2 + 1 / mu_eff) / ((d + 2) ** 2 + alpha_cov * mu_eff / 2))
    weights = np.zeros(lam)
    weights[:mu] = pos / pos.sum()
    neg = neg[neg < 0]
    if neg.size and c_mu > 0 and lam >= 4:
        mu_eff_neg = neg.sum() ** 2 / (neg**2).sum()
        alpha = min(1 + c_1 / c_mu, 1 + 2 * mu_eff_neg / (mu_eff + 2), (1 - c_1 - c_mu) / (d * c_mu))
        weights[lam - neg.size:] = alpha * neg / np.abs(neg).sum()
    weights.flags.writeable = False
    chi_n = math.sqrt(d) * (1 - 1 / (4 * d) + 1 / (21 * d * d))
    h_sigma_limit = math.sqrt(d * (2 + 4 / (d + 1))) if pycma else (1.4 + 2 / (d + 1)) * chi_n
    return Strategy(lam, mu, weights, float(mu_eff), c_sigma, d_sigma, c_c, c_1, float(c_mu), chi_n, h_sigma_limit)


def sample(mean: np.ndarray, sigma: float, B: np.ndarray, D: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Offspring ``x_k = m + σ B D z_k`` for standard normal ``z`` (λ, d), Eqs. (38)–(40)."""
    return mean + sigma * (z * D) @ B.T


def injection_limit(d: int) -> float:
    """The longest Mahalanobis step an injected solution may contribute: ``√d + 2d/(d+2)``
    (Hansen 2011, "Injecting external solutions into CMA-ES", arXiv:1110.4181)."""
    return math.sqrt(d) + 2 * d / (d + 2)


def rank_offspring(costs: np.ndarray, penalties: np.ndarray | None = None, rule=None,
                   violation: np.ndarray | None = None) -> np.ndarray:
    """The offspring indices from best to worst: by cost, plus the bound penalty where given
    (Eq. 41's ``f(x_1:λ) ≤ … ≤ f(x_λ:λ)``; ties keep the sampling order). The one place where
    CMA-ES orders its offspring: through the run's comparison ``rule`` (spec C9) where one is
    given, which on an unconstrained run is the same stable sort by cost."""
    ranked = costs if penalties is None else costs + penalties
    if rule is None or violation is None:
        return np.argsort(ranked, kind="stable")
    return rule.order(ranked, violation, stable=True)


def recombine(offspring: np.ndarray, X: np.ndarray | None, order: np.ndarray, mean: np.ndarray, sigma: float,
              B: np.ndarray, D: np.ndarray, s: Strategy):
    """Selection and recombination, Eqs. (41)–(42), of the offspring in ``order`` (best first,
    :func:`rank_offspring`).

    Returns the new mean ``m + σ y_w`` (``c_m = 1``), the steps ``y_k:λ`` sorted from best to
    worst, and ``y_w = Σ_{i≤μ} w_i y_i:λ``. A step is that of the sampled offspring,
    ``(x − m)/σ``; where ``X`` (the evaluated positions) is given and an offspring was moved
    into the box, the step is that of the evaluated position instead, as an injected solution:
    shortened to the Mahalanobis length :func:`injection_limit`.
    """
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


def path_length(p: np.ndarray) -> float:
    """``||p||`` of a finite vector, scaled so that no square overflows (``inf`` only beyond ``float`` range)."""
    largest = float(np.abs(p).max(initial=0.0))
    if largest == 0 or not math.isfinite(largest):
        return largest
    with np.errstate(over="ignore"):
        return largest * float(np.linalg.norm(p / largest))


#: The smallest step size :func:`step_size` returns: steps ``(x − m)/σ`` stay finite.
SIGMA_FLOOR = 1e-300


def step_size(p_sigma: np.ndarray, sigma: float, B, D, y_w: np.ndarray, s: Strategy, *,
              max_log_change: float = math.inf, max_sigma: float = math.inf):
    """Cumulative step-size adaptation (CSA), Eqs. (43)–(44): new ``p_σ`` and ``σ``.

    Done in log space: ``ln σ' = ln σ + clamp(c_σ/d_σ (||p_σ||/E||N(0, I)|| − 1), ±max_log_change)``
    (pycma clamps the change to ``±1``, its ``max_delta_log_sigma``), then ``σ'`` clamped to
    ``[SIGMA_FLOOR, max_sigma]``. A path that is not finite is restarted at zero and counts as
    no change. So ``σ'`` is finite and positive for every input.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        p_sigma = (1 - s.c_sigma) * p_sigma + math.sqrt(s.c_sigma * (2 - s.c_sigma) * s.mu_eff) * inverse_sqrt_times(B, D, y_w)
    if np.all(np.isfinite(p_sigma)):
        change = s.c_sigma / s.d_sigma * (path_length(p_sigma) / s.chi_n - 1)
    else:
        p_sigma, change = np.zeros_like(p_sigma), 0.0
    change = min(max(change, -max_log_change), max_log_change)
    log_sigma = math.log(sigma) if sigma > 0 and math.isfinite(sigma) else math.log(SIGMA_FLOOR)
    ceiling = min(math.log(max_sigma) if max_sigma > 0 else -math.inf, math.log(sys.float_info.max))
    sigma = math.exp(min(log_sigma + change, ceiling))  # at most float's largest; underflow gives 0
    return p_sigma, min(max(sigma, SIGMA_FLOOR), max(max_sigma, SIGMA_FLOOR))


def largest_sigma(C: np.ndarray, width: np.ndarray, max_std: float) -> float:
    """The largest ``σ`` for which no coordinate's standard deviation ``σ √C_ii`` exceeds
    ``max_std × width_i`` (pycma bounds each coordinate's at a third of the box width, its
    ``maxstd_boundrange``)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        limits = max_std * width / np.sqrt(np.maximum(np.diag(C), 0.0))
    limits = limits[~np.isnan(limits)]
    return float(limits.min()) if limits.size else math.inf


def covariance(C, B, D, p_c, p_sigma, y, y_w, generation: int, s: Strategy):
    """Covariance matrix adaptation, Eqs. (45)–(47), with active (negative) weights.

    ``h_σ`` stalls ``p_c`` while ``||p_σ||`` is large (``Strategy.h_sigma_limit``); ``generation`` counts the updates since
    the (re)start, this one included. Negative weights are rescaled by ``d / ||C^{-1/2} y||²``
    (Eq. 46). Returns the new ``C``, its eigendecomposition ``B``, ``D`` (``C = B D² Bᵀ``) and
    ``p_c``; an update that is not finite (or whose eigendecomposition fails) is skipped: the
    old ``C``, ``B``, ``D``, ``p_c`` are returned.
    """
    C_old, B_old, D_old, p_c_old = C, B, D, p_c
    d = C.shape[0]
    norm = path_length(p_sigma) / math.sqrt(1 - (1 - s.c_sigma) ** (2 * generation))
    h_sigma = 1.0 if norm < s.h_sigma_limit else 0.0
    p_c = (1 - s.c_c) * p_c + h_sigma * math.sqrt(s.c_c * (2 - s.c_c) * s.mu_eff) * y_w
    w = np.array(s.weights[: y.shape[0]])
    with np.errstate(over="ignore", invalid="ignore"):  # an update that is not finite is dropped below
        negative = w < 0
        if negative.any():
            z = inverse_sqrt_times(B, D, y[negative])
            w[negative] *= d / np.maximum(np.einsum("ij,ij->i", z, z), 1e-300)
        delta = (1 - h_sigma) * s.c_c * (2 - s.c_c)
        C = ((1 + s.c_1 * delta - s.c_1 - s.c_mu * s.weights.sum()) * C
             + s.c_1 * np.outer(p_c, p_c) + s.c_mu * (y.T * w) @ y)
        C = (C + C.T) / 2
    if not np.all(np.isfinite(C)):
        return C_old, B_old, D_old, p_c_old
    try:
        eigenvalues, B = np.linalg.eigh(C)
    except np.linalg.LinAlgError:
        return C_old, B_old, D_old, p_c_old
    D = np.sqrt(np.maximum(eigenvalues, 1e-300))
    return C, B, D, p_c


def linquad_margins(lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The widths ``a_l``, ``a_u`` of the quadratic zones of :func:`box_transform`:
    ``min(width/2, max(1, |bound|)/20)`` (pycma's ``BoxConstraintsLinQuadTransformation``)."""
    half = (upper - lower) / 2
    return np.minimum(half, np.maximum(1.0, np.abs(lower)) / 20), np.minimum(half, np.maximum(1.0, np.abs(upper)) / 20)


def box_transform(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The periodic, continuously differentiable map of ``R^d`` onto the box that pycma's
    ``BoundTransform`` evaluates a genotype at (Hansen, pycma ``cma.transformations``).

    Per coordinate, with the margins ``a_l``, ``a_u`` of :func:`linquad_margins`: the identity
    on ``[lb + a_l, ub − a_u]``; ``lb + (x − (lb − a_l))² / (4 a_l)`` below it, down to
    ``lb − a_l``, where it reaches ``lb``; mirrored beyond (``ub`` alike); periodic with period
    ``2 (ub − lb + a_l + a_u)``. Every output lies in the box; inside its inner part the map is
    the identity, so a distribution there evaluates where it samples.
    """
    al, au = linquad_margins(lower, upper)
    y = np.array(X, dtype=float, copy=True)
    period = 2 * (upper - lower + al + au)
    start = lower - 2 * al - (upper - lower) / 2  # one period: [start, start + period)
    far = (y < start) | (y >= start + period)
    if far.any():
        y = np.where(far, y - period * np.floor((y - start) / period), y)
    y = np.where(y > upper + au, y - 2 * (y - upper - au), y)  # mirror at ub + a_u
    y = np.where(y < lower - al, y + 2 * (lower - al - y), y)  # mirror at lb - a_l
    y = np.where(y < lower + al, lower + (y - (lower - al)) ** 2 / 4 / al, y)
    y = np.where(y > upper - au, upper - (y - (upper + au)) ** 2 / 4 / au, y)
    return np.minimum(np.maximum(y, lower), upper)


def bound_penalty(evaluated: np.ndarray, sampled: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """pycma's ``BoundPenalty``: ``Σ_i γ_i (x_i − x_feas,i)² / d`` per offspring, ``x`` the sample
    and ``x_feas`` the point in the box it was evaluated at; ``γ = 1`` before the weights are set
    (empty ``weights``)."""
    gamma = weights if weights.size else 1.0
    return ((evaluated - sampled) ** 2 * gamma).sum(axis=1) / sampled.shape[1]


#: The largest bound-penalty weight: a mean that stays out of the box for ever grows its weights
#: towards this, never to ``inf`` (a penalty ``inf × 0`` would be NaN for offspring inside).
PENALTY_WEIGHT_CEILING = 1e150


def bound_penalty_weights(weights: np.ndarray, history: tuple[float, ...], costs: np.ndarray, mean: np.ndarray,
                          sigma: float, C: np.ndarray, lower: np.ndarray, upper: np.ndarray, first_generations: bool,
                          s: Strategy) -> tuple[np.ndarray, tuple[float, ...]]:
    """The update of the penalty weights ``γ`` (Hansen et al. 2009, "A method for handling
    uncertainty in evolutionary optimization…", IEEE TEC 13(1), Sec. IV-B with its addendum;
    as pycma's ``BoundPenalty.update``), before the offspring are ranked.

    The interquartile range of this generation's costs over the mean variance ``σ² C̄_ii``
    joins a history of ``⌊20 + 3d/λ⌋`` values (an infinite one counts as the largest so far).
    With ``Δf`` its median, the weights are set to ``2 Δf`` the first time the mean is out of
    the box (and again in the second generation, ``first_generations``); then a weight grows
    by ``exp(tanh(e_i/3)/2)^damp`` where the mean lies ``e_i > 0`` standard deviations beyond
    ``3 max(1, √d/μ_eff)`` out of the box, and every weight above ``5 Δf`` shrinks by
    ``exp(−1/3)^damp``, ``damp = min(1, μ_eff/(10 d))``, and none exceeds
    :data:`PENALTY_WEIGHT_CEILING`. Without a finite history the weights stay as they are.
    """
    d = mean.shape[0]
    variances = sigma**2 * np.maximum(np.diag(C), 1e-300)
    off_box = (mean - np.minimum(np.maximum(mean, lower), upper)) / np.sqrt(variances)
    ranked = np.sort(costs)
    n = ranked.size
    with np.errstate(invalid="ignore", over="ignore"):  # inf - inf: a spread that is not finite, dropped below
        span = ranked[min(n - 1, 3 * (n + 1) // 4)] - ranked[min(n - 1, (n + 1) // 4)]
        spread = float(span / variances.mean())
    if math.isfinite(spread) and spread > 0:
        history = (spread,) + history
    elif spread == math.inf and len(history) > 1:
        history = (max(history),) + history
    history = history[: int(20 + 3 * d / n)]
    if not history:
        return weights, history
    delta_f = float(np.median(history))
    damp = min(1.0, s.mu_eff / 10 / d)
    if off_box.any() and (weights.size == 0 or first_generations):
        weights = np.full(d, 2 * delta_f)
    if weights.size:
        excess = np.abs(off_box) - 3 * max(1.0, math.sqrt(d) / s.mu_eff)
        weights = weights * np.exp((excess > 0) * np.tanh(excess / 3) / 2) ** damp
        weights = np.where(weights > 5 * delta_f, weights * math.exp(-1 / 3) ** damp, weights)
    return np.minimum(weights, PENALTY_WEIGHT_CEILING), history
