"""One compiled entry for a whole evaluation of a batch: one per kind of terrain pass.

:meth:`.CostModel.constrained` and :meth:`.CostModel.total` call one entry once per batch when
the terrain names the compiled pass of its totals-only ``under_length``
(:meth:`.Terrain.compiled_under_length`; :data:`ENTRIES`): :func:`sine_constrained` for the
coarse-to-fine pass of Eq. (1) (:class:`.SineTerrain`, :func:`.sine_coarse.under_lengths`),
:func:`grid_constrained` for the exact walk of a gridded terrain (:class:`.GridTerrain`,
:func:`.grid_walk.under_lengths`). Each runs the segment geometry
(:func:`.cost_kernel.path_geometry`), ``L_under`` (U12, Eq. 11) and its sum per path in numpy's
order, ``L_inside`` (U10; :func:`.inside_kernel.inside_totals`) and the objective, the
constraint values and ``F`` (Eq. 2; :func:`.cost_kernel.objective_and_constraints`): the passes
the Python path calls one by one, with the same arguments, so the same bits. What that path does
in Python between the passes (shapes, sums, masks, checks) was a tenth of a call of 150 paths on
Eq. (1) and an eighth on the SPSO grid.

A batch the Python path treats otherwise is handed back to it (``ok`` false, before any length
is computed): a path with a non-finite length (its costs are NaN), a step that is not a positive
number, and on Eq. (1) a path that could need more than :data:`.cost.MAX_SAMPLES_PER_PATH`
samples or a segment more than :data:`.certified.MAX_SEGMENT_SAMPLES` (the Python path refuses
them with a message). ``L_under`` and ``L_inside`` run over the Python path's chunks
(:meth:`.CostModel._chunks`: at most ``chunk_paths`` paths and, on a terrain that samples its
segments, about ``chunk_points`` samples), so that their arrays stay in the caches and their
memory bounded, and so that the walk, whose order of crossings at a tie depends on a
segment's rank in its call (:mod:`.grid_walk`), sees the same calls.

Compiled with numba on first use and cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .cost_kernel import objective_and_constraints, pairwise_sum, path_geometry
from .inside_kernel import inside_totals
from .terrain.grid_walk import under_lengths as grid_under_lengths
from .terrain.sine_coarse import under_lengths
from .terrain.sine_kernel import first_unsampled

#: Fields of the ``constants`` array of the entries, in order.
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
def _handed_back():
    """What an entry returns for a batch it hands back (``ok`` false, nothing computed)."""
    empty = np.empty(0)
    return False, empty, np.empty((0, 3)), empty


@njit(cache=True, nogil=True, error_model="numpy")
def _summed_and_costed(per_segment, L_traj, A_traj, L_inside, n_impossible, constants, p, with_total):
    """``(True, objective, G, F)`` from the lengths under the terrain of every segment
    (``per_segment``, path after path): ``L_under`` per path in numpy's order of ``sum(axis=1)``,
    then the objective, the constraint values and ``F`` (:func:`.cost_kernel.objective_and_constraints`)."""
    n = L_traj.shape[0]
    m = p - 1
    L_under = np.empty(n)
    for k in range(n):
        L_under[k] = pairwise_sum(per_segment, k * m, m)
    L_ST, z_min, z_range, diameter_sum, max_length, penalty = (constants[3], constants[4], constants[5],
                                                               constants[6], constants[7], constants[8])
    objective, G, F = objective_and_constraints(L_traj, A_traj, L_inside, L_under, n_impossible, L_ST, z_min,
                                                z_range, diameter_sum, max_length, max(p - 2, 1), penalty, with_total)
    return True, objective, G, F


@njit(cache=True, nogil=True, error_model="numpy")
def sine_constrained(W, step, exclude_start, exclude_end, zones, constants, chunk_paths, chunk_points, with_total,
                     curvature, a, b, stride, block):
    """``(ok, objective (n,), G (n, 3), F)`` of the batch of polylines ``W (n, p, 3)`` (float64,
    ``n >= 1``, ``p >= 2``) at ``step`` on the terrain of Eq. (1): :meth:`.CostModel.constrained`
    and, when ``with_total``, ``F`` of :meth:`.CostModel.penalised` (else empty), bit for bit.
    ``exclude_start`` and ``exclude_end`` mark the first and the last segment of each path
    (:meth:`.CostModel._excluded`), ``zones`` is :attr:`.CostModel._zone_table`, ``constants`` the
    values :data:`CONSTANTS` names, ``chunk_paths`` and ``chunk_points`` those of
    :class:`.CostModel`, ``curvature, a, b, stride, block`` the terrain's
    (:meth:`.SineTerrain.compiled_under_length`). ``ok`` false: nothing computed (module docstring)."""
    n, p, _ = W.shape
    m = p - 1
    D, L, L_traj, A_traj, n_impossible, starts, ends = path_geometry(W, constants[0], p > 2)
    if not _sampled(L_traj, L, step, constants[9], constants[10]):
        return _handed_back()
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
                                           exclude_end[a0:a1], constants[1], curvature, a, b, stride, block)
        if zones.shape[1]:
            L_inside[lo:hi] = inside_totals(W[lo:hi], D[lo:hi], L[lo:hi], zones, constants[2])
        lo = hi
    return _summed_and_costed(per_segment, L_traj, A_traj, L_inside, n_impossible, constants, p, with_total)


@njit(cache=True, nogil=True, error_model="numpy")
def grid_constrained(W, step, exclude_start, exclude_end, zones, constants, chunk_paths, chunk_points, with_total,
                     H, nearest, top_height, origin_x, origin_y, cell_x, cell_y, block_sizes, bounds, shapes):
    """:func:`sine_constrained` on a gridded terrain, its exact ``L_under`` by the compiled walk
    (:func:`.grid_walk.under_lengths`, altitudes raised by the clearance tolerance, as
    :meth:`.GridTerrain.under_length` calls it), the arguments after ``with_total`` those of
    :meth:`.GridTerrain.compiled_under_length`. The walk does not sample: the step is only checked
    (a positive number), the chunks are of :attr:`.CostModel.chunk_paths` paths (``exclude_start``,
    ``exclude_end`` and ``chunk_points`` are not used), and no path is refused for its samples.
    Handed back besides: a batch with a path length of ``10³⁰⁰/n`` or more, whose total length
    could overflow (the Python path then takes its own way)."""
    n, p, _ = W.shape
    m = p - 1
    D, L, L_traj, A_traj, n_impossible, starts, ends = path_geometry(W, constants[0], p > 2)
    if not (step > 0.0 and step < math.inf):
        return _handed_back()
    for k in range(n):
        if not L_traj[k] < 1e300 / n:                      # NaN fails too
            return _handed_back()
    per_segment = np.empty(n * m)
    L_inside = np.zeros(n)
    for lo in range(0, n, chunk_paths):
        hi = min(lo + chunk_paths, n)
        a0, a1 = lo * m, hi * m
        per_segment[a0:a1] = grid_under_lengths(starts[a0:a1], ends[a0:a1], constants[1], H, nearest, top_height,
                                                origin_x, origin_y, cell_x, cell_y, block_sizes, bounds, shapes)
        if zones.shape[1]:
            L_inside[lo:hi] = inside_totals(W[lo:hi], D[lo:hi], L[lo:hi], zones, constants[2])
    return _summed_and_costed(per_segment, L_traj, A_traj, L_inside, n_impossible, constants, p, with_total)


#: The entry of each kind of :meth:`.Terrain.compiled_under_length`.
ENTRIES = {"coarse": sine_constrained, "walk": grid_constrained}
