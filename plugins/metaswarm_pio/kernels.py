"""Pure, vectorised kernels of pigeon-inspired optimisation (PIO and PPPIO).

Every function takes arrays and the random draws it needs and returns new arrays: no state,
no generator, no per-individual Python loop. The operators in :mod:`metaswarm_pio.operators`
draw the random numbers from the run's generator and call these. Notation: ``n`` pigeons in
``d`` dimensions; ``X`` (n, d) positions, ``V`` (n, d) velocities, ``costs`` (n,).
Spec items (A1, A2, ...) are the readings of ``docs/readings.md``.
"""

from __future__ import annotations

import math

import numpy as np

#: ``ε`` of the fitness ``1 / (f + ε)`` (spec A4).
EPS = 1e-12


def fitness(costs: np.ndarray, eps: float = EPS) -> np.ndarray:
    """Fitness weights of minimisation costs: ``1 / (f + ε)`` (paper Section 3.2; spec A4).

    Where some cost is negative (benchmark functions), the costs are shifted first,
    ``f − min(f)``, so every weight is positive and the best pigeon weighs most (A4).
    ``inf`` costs (rows the engine did not evaluate, or whose cost was NaN/inf) get weight 0;
    if every cost is ``inf``, all weights are 1. Costs are never NaN (the engine maps NaN to
    ``inf``).
    """
    fmin = costs[costs.argmin()]
    if fmin == math.inf:
        return np.ones_like(costs)
    f = costs - fmin if fmin < 0 else costs
    return 1.0 / (f + eps)


def weighted_center(X: np.ndarray, costs: np.ndarray) -> np.ndarray:
    """Landmark centre ``X_c = Σ X_i·fitness_i / Σ fitness_i`` (Eqs. 19 and 24).

    Spec A6: no extra ``N_p`` factor in the denominator. Returns shape ``(d,)``.
    """
    w = fitness(costs)
    return (w @ X) / w.sum()


def map_compass(X: np.ndarray, V: np.ndarray, x_g: np.ndarray, decay: float, r: np.ndarray):
    """Map and compass operator (Eqs. 16–17). Returns ``(X_new, V_new)``.

    ``V ← V·decay + r·(X_g − X)`` (Eq. 16), ``X ← X + V`` (Eq. 17).

    Arguments: ``x_g`` is ``X_g``, the best position found so far (A1); ``decay`` the velocity
    factor of this iteration, ``e^(−R·t)`` as printed (see :func:`velocity_decay` for the other
    readings, A19d); ``r`` the random numbers ``r_1``, shape ``(n, d)`` (one per component, A3)
    or ``(n, 1)`` (one per pigeon, the first reading).
    """
    V_new = V * decay + r * (x_g - X)
    return X + V_new, V_new


def velocity_decay(R: float, t: int, progress: float, reading: str) -> float:
    """The velocity factor of Eq. 16 at iteration ``t`` under one of its readings (A19d).

    ``"iteration"``: ``e^(−R·t)`` as printed, ``t`` the iteration (A17); ``"step"``:
    ``e^(−R)`` at every step, so that ``V`` compounds to ``e^(−R·t)``; ``"progress"``:
    ``e^(−R·t/Nc)``, ``progress = t/Nc``.
    """
    if reading == "iteration":
        return math.exp(-R * t)
    if reading == "step":
        return math.exp(-R)
    if reading == "progress":
        return math.exp(-R * progress)
    raise ValueError(f"unknown velocity decay reading {reading!r}")


def landmark_move(X: np.ndarray, x_c: np.ndarray, r: np.ndarray, omega: float = 1.0) -> np.ndarray:
    """Landmark move ``X ← X + r·ω·(X_c − X)``: Eq. 20 with ``ω = 1``, Eq. 26 of PPPIO.

    ``r`` is ``r_2``, shape ``(n, d)`` (per component, A3) or ``(n, 1)`` (per pigeon); ``x_c``
    the centre ``X_c`` (d,).
    For ``r·ω ∈ [0, 1]`` no pigeon ends farther from ``X_c`` than it started.
    """
    return X + (r * omega) * (x_c - X)


def halved(n: int) -> int:
    """Pigeons kept by one landmark iteration of basic PIO: ``ceil(n/2)``, at least 1 (Eq. 18)."""
    return max(1, (n + 1) // 2)


def landmark_count(c: float, n_max: int) -> int:
    """Pigeons that give ``X_c`` in PPPIO: ``Np(t) = c·Np_max`` (Eq. 23), rounded up, at least 1.

    The paper does not say how ``c·Np_max`` is rounded; rounding up keeps at least one pigeon
    and matches basic PIO's ``ceil`` (``1e-9`` absorbs float error, e.g. ``0.3·10``).
    """
    return max(1, min(n_max, math.ceil(c * n_max - 1e-9)))


def landmark_weight(s: float, progress: float) -> float:
    """``ω = s + (1 − s)·t/Nc`` (Eq. 25 read as in spec A9), ``progress = t/Nc``."""
    return s + (1.0 - s) * progress


def printed_landmark_weight(s: float, t: int, planned: int) -> float:
    """``ω = (s + (1 − s)·t)/Nc``: Eq. 25 as printed (A9, A19e), which starts ω near 0."""
    return (s + (1.0 - s) * t) / planned
