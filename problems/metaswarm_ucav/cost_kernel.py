"""The UCAV cost's own stages, compiled: the first (decoding and segment geometry) and the last,
elementwise one of Eq. (2).

- :func:`decode_polylines`: the polylines of a batch of decision vectors (Section 2.3), for
  :meth:`.UcavProblem.polylines`;
- :func:`path_geometry`: segment vectors and lengths, ``L_traj``, ``A_traj`` and the turn checks
  of ``C_smoothing`` (Eqs. 3, 5, 32; U11) in one pass per path, for :meth:`.CostModel.geometry`,
  with numpy's summation orders reproduced (:func:`pairwise_sum`, :func:`einsum_dot`), so the
  bits of the numpy expressions they replace (:func:`.cost.geometry_numpy`);
- :func:`objective_and_constraints`: from each path's lengths and counts to its objective, its
  constraint values and its penalised cost in one pass.

:meth:`.CostModel.constrained` and :meth:`.CostModel.total` call :func:`objective_and_constraints`
instead of some twenty numpy calls on arrays of one value per path, which on small batches (PIO's
landmark phase, a replan) cost more than the arithmetic. Every value is the one numpy gives: the
same IEEE operations in the same order, one path at a time (no sum runs over paths, so no
summation order is involved; numba emits no fused multiply-adds without ``fastmath``).

Compiled with numba on first use and cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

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


# ---------------------------------------------------------------------------------------------
# The geometry of a batch of polylines, numpy's values in one pass.
#
# Each sum below is the one numpy computes, operation for operation, on the CPUs numpy's x86-64
# wheels build for (baseline SSE, two float64 lanes, no fused multiply-add):
#
# - ``np.add.reduce(a, axis=-1)`` over a contiguous row is numpy's pairwise summation
#   (``pairwise_sum`` of ``loops_utils.h``): below 8 values a running sum from 0; up to 128, eight
#   running sums over strided values, added as a balanced tree, then the rest one by one; above
#   128, the two halves (the first a multiple of 8 long) summed apart and added.
# - ``np.einsum("...c,...c->...", a, b)`` over a contiguous last axis is numpy's
#   ``sum_of_products_contig_contig_outstride0_two``: two lanes of running sums, blocks of four
#   lane pairs multiplied and added from the last to the first, the rest a lane pair at a time
#   (zero-filled), then lane 0 + lane 1, then added onto the output's 0. Over three components
#   this is ``(a0 b0 + a2 b2) + a1 b1``.
#
# tests/ucav/test_ucav_geometry_kernel.py holds both to numpy bit for bit on many shapes.
# ---------------------------------------------------------------------------------------------


@njit(cache=True, nogil=True)
def pairwise_sum(a, lo, n):
    """``np.add.reduce(a[lo:lo + n])`` of a contiguous float64 array, in numpy's order."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    if n <= 128:
        r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
        r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
        i = 8
        last = n - n % 8
        while i < last:
            k = lo + i
            r0 += a[k]
            r1 += a[k + 1]
            r2 += a[k + 2]
            r3 += a[k + 3]
            r4 += a[k + 4]
            r5 += a[k + 5]
            r6 += a[k + 6]
            r7 += a[k + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += a[lo + i]
            i += 1
        return res
    half = n // 2
    half -= half % 8
    return pairwise_sum(a, lo, half) + pairwise_sum(a, lo + half, n - half)


@njit(cache=True, nogil=True)
def einsum_dot(a, b, lo, n):
    """``np.einsum("i,i->", a[lo:lo + n], b[lo:lo + n])`` of contiguous float64 arrays, in numpy's
    order (two lanes, blocks of eight values, a zero-filled last lane pair)."""
    acc0 = 0.0
    acc1 = 0.0
    i = lo
    end = lo + n
    while end - i >= 8:
        acc0 = a[i] * b[i] + (a[i + 2] * b[i + 2] + (a[i + 4] * b[i + 4] + (a[i + 6] * b[i + 6] + acc0)))
        acc1 = a[i + 1] * b[i + 1] + (a[i + 3] * b[i + 3] + (a[i + 5] * b[i + 5] + (a[i + 7] * b[i + 7] + acc1)))
        i += 8
    while i < end:
        acc0 = a[i] * b[i] + acc0
        if i + 1 < end:
            acc1 = a[i + 1] * b[i + 1] + acc1
        else:
            acc1 = 0.0 * 0.0 + acc1
        i += 2
    return (acc0 + acc1) + 0.0


@njit(cache=True, nogil=True)
def decode_polylines(X, along, cos_heading, sin_heading, start, target):
    """The polylines ``(n, D + 2, 3)`` of the decision vectors ``X (n, 2D)`` (Section 2.3, the
    inverse of Eq. 15), each coordinate the value of :meth:`.UcavProblem.polylines`'s numpy
    expression: ``x = (x_S + x'_k cos θ) − y'_k sin θ``, ``y = (y_S + x'_k sin θ) + y'_k cos θ``."""
    n = X.shape[0]
    D = along.shape[0]
    W = np.empty((n, D + 2, 3))
    for k in range(n):
        W[k, 0, 0], W[k, 0, 1], W[k, 0, 2] = start[0], start[1], start[2]
        for j in range(D):
            lateral = X[k, j]
            W[k, j + 1, 0] = (start[0] + along[j] * cos_heading) - lateral * sin_heading
            W[k, j + 1, 1] = (start[1] + along[j] * sin_heading) + lateral * cos_heading
            W[k, j + 1, 2] = X[k, D + j]
        W[k, D + 1, 0], W[k, D + 1, 1], W[k, D + 1, 2] = target[0], target[1], target[2]
    return W


@njit(cache=True, nogil=True, error_model="numpy")  # IEEE division, as numpy's
def path_geometry(W, min_radius, with_connections):
    """The segment geometry of the polylines ``W (n, p, 3)`` (p >= 2) in one pass per path:
    ``(D (n, m, 3), L (n, m), L_traj (n,), A_traj (n,), N_impossible (n,), starts (n·m, 3),
    ends (n·m, 3))`` with ``m = p − 1``, each the bits of :func:`.cost.geometry_numpy`:

    - ``D = W[:, 1:] − W[:, :-1]``, ``L = sqrt(einsum(D, D))`` (Eq. 3's segment lengths);
    - ``L_traj = add.reduce(L, axis=1)`` and ``A_traj = einsum(L, z_mid)/L_traj`` with
      ``z_mid = 0.5 (z_{j+1} + z_j)`` (Eqs. 3, 5);
    - when ``with_connections`` (else zeros), ``N_impossible`` (U11): the interior waypoints where
      :func:`.smoothing.connections_possible` (Eq. 32, without division) fails;
    - ``starts = W[:, :-1].reshape(-1, 3)``, ``ends = W[:, 1:].reshape(-1, 3)``: the segments'
      end points as the terrain takes them.
    """
    n, p, _ = W.shape
    m = p - 1
    D = np.empty((n, m, 3))
    L = np.empty((n, m))
    L_traj = np.empty(n)
    A_traj = np.empty(n)
    n_impossible = np.zeros(n, dtype=np.int64)
    starts = np.empty((n * m, 3))
    ends = np.empty((n * m, 3))
    z_mid = np.empty(m)
    flat = L.reshape(n * m)
    for k in range(n):
        for j in range(m):
            ax, ay, az = W[k, j, 0], W[k, j, 1], W[k, j, 2]
            bx, by, bz = W[k, j + 1, 0], W[k, j + 1, 1], W[k, j + 1, 2]
            s = k * m + j
            starts[s, 0], starts[s, 1], starts[s, 2] = ax, ay, az
            ends[s, 0], ends[s, 1], ends[s, 2] = bx, by, bz
            dx = bx - ax
            dy = by - ay
            dz = bz - az
            D[k, j, 0], D[k, j, 1], D[k, j, 2] = dx, dy, dz
            L[k, j] = math.sqrt(((dx * dx + dz * dz) + dy * dy) + 0.0)
            z_mid[j] = 0.5 * (bz + az)
        length = pairwise_sum(flat, k * m, m)
        L_traj[k] = length
        A_traj[k] = einsum_dot(flat[k * m:(k + 1) * m], z_mid, 0, m) / length
        if with_connections:
            impossible = 0
            for j in range(m - 1):
                L_in, L_out = L[k, j], L[k, j + 1]
                dot = ((D[k, j, 0] * D[k, j + 1, 0] + D[k, j, 2] * D[k, j + 1, 2])
                       + D[k, j, 1] * D[k, j + 1, 1]) + 0.0
                LL = L_in * L_out
                shorter = L_in if L_in <= L_out else L_out
                sin_half = math.sqrt(max(LL + dot, 0.0))
                cos_half = math.sqrt(max(LL - dot, 0.0))
                if not (shorter > 0 and 0.5 * shorter * sin_half >= min_radius * cos_half):
                    impossible += 1
            n_impossible[k] = impossible
    return D, L, L_traj, A_traj, n_impossible, starts, ends
