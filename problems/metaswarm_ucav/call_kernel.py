"""One compiled entry for a whole evaluation of a batch on the terrain of Eq. (1).

:meth:`.CostModel.constrained` and :meth:`.CostModel.total` on a :class:`.SineTerrain` whose
compiled ``under_length`` runs coarse to fine call :func:`sine_constrained` once per batch: the
segment geometry (:func:`.cost_kernel.path_geometry`), ``L_under`` (U12, Eq. 11;
:func:`.sine_coarse.under_lengths`, its sum per path in numpy's order), ``L_inside`` (U10;
:func:`.inside_kernel.inside_totals`) and the objective, the constraint values and ``F`` (Eq. 2;
:func:`.cost_kernel.objective_and_constraints`), the passes the Python path calls one by one
with the same arguments, so the same bits. What that path does in Python between the passes
(shapes, sums, masks, checks) was a tenth of a call of 150 paths.

A batch the Python path treats otherwise is handed back to it (``ok`` false, before any length
is computed): a path with a non-finite length (its costs are NaN), a step that is not a positive
number, a path that could need more than :data:`.cost.MAX_SAMPLES_PER_PATH` samples or a segment
more than :data:`.certified.MAX_SEGMENT_SAMPLES` (the Python path refuses them with a message).
``L_under`` and ``L_inside`` run over chunks of at most ``chunk_paths`` paths and about
``chunk_points`` samples, as the Python path's (:meth:`.CostModel._chunks`), so that their arrays
stay in the caches and their memory bounded; a segment's lengths do not depend on the rest of its
batch.

Compiled with numba on first use and cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .cost_kernel import objective_and_constraints, pairwise_sum, path_geometry
from .inside_kernel import inside_totals
from .terrain.sine_coarse import under_lengths
from .terrain.sine_kernel import first_unsampled

#: Fields of the ``constants`` array of :func:`sine_constrained`, in order.
CONSTANTS = ("min_radius", "tolerance", "speed", "L_ST", "z_min", "z_range", "diameter_sum", "max_length",
             "penalty", "path_samples", "segment_samples")


@njit(cache=True, nogil=True, error_model="numpy")
def _sampled(L_traj, L, step, path_samples, segment_samples):
    """Whether every path has a finite length, at most ``path_samples`` samples at ``step`` by the
    bound ``L_traj/step + m + 2`` (:meth:`.CostModel._one_chunk`'s), and every segment at most
    ``segment_samples``."""
    if not (step > 0.0 and step < math.inf):
        return False
    n, m = L.shape
    for k in range(n):
        length = L_traj[k]
        if not (math.isfinite(length) and length / step * (1 + 1e-9) + (m + 2) <= path_samples):
            return False
    return first_unsampled(L.reshape(n * m), step, segment_samples) < 0


@njit(cache=True, nogil=True, error_model="numpy")
def sine_constrained(W, step, exclude_start, exclude_end, zones, constants, curvature, a, b, stride, block,
                     chunk_paths, chunk_points, with_total):
    """``(ok, objective (n,), G (n, 3), F)`` of the batch of polylines ``W (n, p, 3)`` (float64,
    ``n >= 1``, ``p >= 2``) at ``step``: :meth:`.CostModel.constrained` and, when ``with_total``,
    ``F`` of :meth:`.CostModel.penalised` (else empty), bit for bit. ``exclude_start`` and
    ``exclude_end`` mark the first and the last segment of each path (:meth:`.CostModel._excluded`),
    ``zones`` is :attr:`.CostModel._zone_table`, ``constants`` the values :data:`CONSTANTS` names,
    ``curvature, a, b, stride, block`` the terrain's (:meth:`.SineTerrain.coarse_settings`),
    ``chunk_paths`` and ``chunk_points`` those of :class:`.CostModel`. ``ok`` false: nothing computed (module
    docstring)."""
    n, p, _ = W.shape
    m = p - 1
    (min_radius, tolerance, speed, L_ST, z_min, z_range, diameter_sum, max_length, penalty, path_samples,
     segment_samples) = (constants[0], constants[1], constants[2], constants[3], constants[4], constants[5],
                         constants[6], constants[7], constants[8], constants[9], constants[10])
    D, L, L_traj, A_traj, n_impossible, starts, ends = path_geometry(W, min_radius, p > 2)
    if not _sampled(L_traj, L, step, path_samples, segment_samples):
        empty = np.empty(0)
        return False, empty, np.empty((0, 3)), empty
    D_flat = D.reshape(n * m, 3)
    L_flat = L.reshape(n * m)
    per_segment = np.empty(n * m)
    L_inside = np.zeros(n)
    lo = 0
    while lo < n:                 # chunks of at most chunk_paths paths and about chunk_points samples
        hi = lo + 1
        samples = L_traj[lo] / step + (m + 1)
        while hi < n and hi - lo < chunk_paths:
            samples += L_traj[hi] / step + (m + 1)
            if samples > chunk_points:
                break
            hi += 1
        a0, a1 = lo * m, hi * m
        per_segment[a0:a1] = under_lengths(starts[a0:a1], D_flat[a0:a1], L_flat[a0:a1], step, exclude_start[a0:a1],
                                           exclude_end[a0:a1], tolerance, curvature, a, b, stride, block)
        if zones.shape[1]:
            L_inside[lo:hi] = inside_totals(W[lo:hi], D[lo:hi], L[lo:hi], zones, speed)
        lo = hi
    L_under = np.empty(n)
    for k in range(n):
        L_under[k] = pairwise_sum(per_segment, k * m, m)      # numpy's sum(axis=1)
    objective, G, F = objective_and_constraints(L_traj, A_traj, L_inside, L_under, n_impossible, L_ST, z_min,
                                                z_range, diameter_sum, max_length, max(p - 2, 1), penalty, with_total)
    return True, objective, G, F
