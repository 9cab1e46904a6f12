"""The last, elementwise stage of Eq. (2), compiled: from each path's lengths and counts to its
objective, its constraint values and its penalised cost in one pass.

:meth:`.CostModel.constrained` and :meth:`.CostModel.total` call :func:`objective_and_constraints`
instead of some twenty numpy calls on arrays of one value per path, which on small batches (PIO's
landmark phase, a replan) cost more than the arithmetic. Every value is the one numpy gives: the
same IEEE operations in the same order, one path at a time (no sum runs over paths, so no
summation order is involved; numba emits no fused multiply-adds without ``fastmath``).

Compiled with numba on first use and cached on disk (``cache=True``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy")  # IEEE division, as numpy's
def objective_and_constraints(L_traj, A_traj, L_inside, L_under, n_impossible, L_ST, z_min, z_range,
                              diameter_sum, max_length, n_total, penalty, with_total):
    """``(objective (n,), G (n, 3), F (n,))`` of :meth:`.CostModel.constrained` and, when
    ``with_total``, of :meth:`.CostModel.penalised` (else ``F`` is empty).

    ``objective = max(0, 1 − L_ST/L_traj) + (A_traj − Z_min)/z_range [+ min(1, L_inside/Σ 2r)]``
    (Eqs. 3, 5, 7; the danger term only when some zone exists, ``diameter_sum > 0``);
    ``G = (max(0, L_traj − L_max)/L_traj, L_under/L_traj, N_impossible/n_total)`` (C4, U6, U11,
    U12); ``F = objective + Σ_j [G_j > 0](P + G_j)`` over the columns, left to right, that some
    path of the batch violates (those :meth:`.CostModel.penalised` adds, ``0.0`` included).
    """
    n = L_traj.shape[0]
    objective = np.empty(n)
    G = np.empty((n, 3))
    violated = np.zeros(3, dtype=np.bool_)
    for i in range(n):
        length = L_traj[i]
        o = 1.0 - L_ST / length
        if 0.0 >= o:                                   # np.maximum(0.0, o)
            o = 0.0
        o += (A_traj[i] - z_min) / z_range
        if diameter_sum > 0:
            danger = L_inside[i] / diameter_sum
            if 1.0 <= danger:                          # np.minimum(1.0, danger)
                danger = 1.0
            o += danger
        objective[i] = o
        over = length - max_length
        if 0.0 >= over:
            over = 0.0
        G[i, 0] = over / length
        G[i, 1] = L_under[i] / length
        G[i, 2] = float(n_impossible[i]) / float(n_total)
        for j in range(3):
            if G[i, j] > 0:
                violated[j] = True
    F = np.empty(n if with_total else 0)
    if with_total:
        for i in range(n):
            f = objective[i]
            for j in range(3):
                if violated[j]:
                    f += penalty + G[i, j] if G[i, j] > 0 else 0.0
            F[i] = f
    return objective, G, F
