"""Pure, vectorised kernels of global-best particle swarm optimisation (spec A15).

Arrays and random draws in, new arrays out; no per-particle Python loop.
"""

from __future__ import annotations

import numpy as np


def pso_velocity(
    X: np.ndarray,
    V: np.ndarray,
    P: np.ndarray,
    g: np.ndarray,
    w: float,
    c1: float,
    c2: float,
    r1: np.ndarray,
    r2: np.ndarray,
    vmax: np.ndarray,
) -> np.ndarray:
    """``V ← clamp(w·V + c1·r1∘(P − X) + c2·r2∘(X_g − X), ±vmax)`` (A15).

    Arguments: ``P`` (n, d) the personal bests ``P_i``; ``g`` (d,) the global best ``X_g``
    (the best-so-far position, A1); ``w`` the inertia; ``c1``, ``c2`` the cognitive and
    social coefficients; ``r1``, ``r2`` (n, d) uniform draws, one per component (A15);
    ``vmax`` (d,) the absolute clamp, ``0.2·(ub − lb)`` by default.
    """
    V_new = w * V + c1 * r1 * (P - X) + c2 * r2 * (g - X)
    return np.clip(V_new, -vmax, vmax)


def improved_bests(X: np.ndarray, costs: np.ndarray, P: np.ndarray, P_cost: np.ndarray,
                   better: np.ndarray | None = None):
    """Greedy personal-best update: ``P_i ← X_i`` where ``X_i`` is better than ``P_i``. Returns ``(P, P_cost)``.

    ``better`` (n,) says where, as the run's comparison rule decides (C9); default ``f(X_i) < f(P_i)``.
    ``inf`` costs (unevaluated rows) never replace a personal best.
    """
    if better is None:
        better = costs < P_cost
    return np.where(better[:, None], X, P), np.where(better, costs, P_cost)
