"""Pure, vectorised kernels of DE/rand/1/bin (spec A16).

Arrays and random draws in, new arrays out; no per-individual Python loop.
"""

from __future__ import annotations

import numpy as np


def donor_scales(n: int) -> tuple[int, int, int]:
    """How many choices each of ``r1, r2, r3`` has: ``n−1, n−2, n−3``.

    Below ``n = 4`` there are not enough others: the indices are then drawn from all ``n``
    individuals, with repetition (the algorithm ``de`` requires ``Np >= 4``).
    """
    return (n - 1, n - 2, n - 3) if n >= 4 else (n, n, n)


def donor_indices(k: np.ndarray):
    """Indices ``r1, r2, r3`` per individual ``i``: distinct, and all different from ``i``.

    ``k`` (3, n) are uniform integer draws in ``[0, donor_scales(n))``: ``k[0] ∈ [0, n−2]``,
    ``k[1] ∈ [0, n−3]``, ``k[2] ∈ [0, n−4]``; each is mapped onto the indices left after
    removing ``i`` and the indices already chosen, by skipping the removed ones in ascending
    order. Uniform over the allowed triples. For ``n < 4``, ``k`` is returned as drawn.
    """
    n = k.shape[1]
    if n < 4:
        return k[0], k[1], k[2]
    i = np.arange(n)
    r1 = k[0] + (k[0] >= i)
    lo, hi = np.minimum(i, r1), np.maximum(i, r1)
    r2 = k[1] + (k[1] >= lo)
    r2 += r2 >= hi
    taken = np.sort(np.stack((i, r1, r2)), axis=0)
    r3 = k[2] + (k[2] >= taken[0])
    r3 += r3 >= taken[1]
    r3 += r3 >= taken[2]
    return r1, r2, r3


def de_trial(
    X: np.ndarray, r1: np.ndarray, r2: np.ndarray, r3: np.ndarray, F: float, CR: float,
    u: np.ndarray, j_rand: np.ndarray,
) -> np.ndarray:
    """Trial vectors of DE/rand/1/bin (A16).

    Mutation ``v_i = x_r1 + F·(x_r2 − x_r3)``; binomial crossover takes component ``j`` from
    ``v_i`` where ``u_ij < CR`` and always at ``j = j_rand[i]`` (the forced component), from
    ``x_i`` elsewhere. ``u`` (n, d) uniform draws, ``j_rand`` (n,) integers in ``[0, d)``.
    """
    donor = X[r1] + F * (X[r2] - X[r3])
    take = u < CR
    take[np.arange(X.shape[0]), j_rand] = True
    return np.where(take, donor, X)
