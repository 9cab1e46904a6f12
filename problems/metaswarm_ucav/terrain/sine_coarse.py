"""The certified ``L_under`` of Eq. (11) on the terrain of Eq. (1), coarse to fine, in one compiled call.

:meth:`.SineTerrain.under_length` without the error bound (the search's totals) calls
:func:`under_lengths` once per batch of segments. Block by block of segments, it evaluates the
clearance at every ``stride``-th sample of each segment and at its last one (:mod:`.sine_fast`:
float64, within a bound ``ε`` of the exact clearance, in one vectorised loop), decides the
intervals between two of them that U12's certificate settles as clear or as surely below, then
evaluates the samples of the other intervals the same way and runs the loop of
:func:`.sine_kernel.under_lengths` (:func:`.sine_kernel._pieces`) over them, left to right, with
the exact clearances where it needs them. The lengths are those of
:func:`.sine_kernel.under_lengths` bit for bit (``docs/ucav.md``, Performance, *Coarse to fine*;
``tests/ucav/test_ucav_coarse_under.py``).

Compiled with numba on first use and cached on disk (``cache=True``), as :mod:`.sine_kernel`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .sine_fast import UNIT, fast_clearances, float64_error_bound
from .sine_kernel import _PARTS, _STACK, _clearance, _pieces, segment_pieces


@njit(cache=True, nogil=True)
def _upper_curvature(x0, y0, dx, dy, a, b):
    """The upper curvature bound ``H+`` of the terrain along the horizontal line of a segment from
    ``(x0, y0)`` along ``(dx, dy)``: :meth:`.SineTerrain.segment_curvature_bounds`, the same formula."""
    h = math.hypot(dx, dy)
    rho = abs(x0 * dy - y0 * dx) / h if h > 0 else math.hypot(x0, y0)
    if b:
        cone = b / rho if rho > 0 else math.inf
    else:
        cone = 0.0
    return 1 / 25 + a * a + max(b * b, cone)


@njit(cache=True, nogil=True)
def coarse_count(n, stride):
    """Coarse samples of a segment of ``n`` pieces: indices ``0, stride, 2·stride, …`` and ``n``:
    ``ceil(n / stride) + 1``, by a float division (faster than the integer one; exact for the
    ``n < 2²⁴`` a segment may have: a quotient that is not whole is at least ``1/stride`` from
    the next whole number, far beyond its rounding)."""
    return int(math.ceil(n / stride)) + 1


@njit(cache=True, nogil=True)
def _reach(starts, steps, counts, lo, hi):
    """The largest ``|start| + |step|·n`` per coordinate over segments ``lo … hi − 1``, raised by
    ``4u`` for the rounding of the samples ``start + i·step`` (a bound of their coordinates)."""
    reach_x = reach_y = reach_z = 0.0
    for j in range(lo, hi):
        n = float(counts[j])
        reach_x = max(reach_x, abs(starts[j, 0]) + abs(steps[j, 0]) * n)
        reach_y = max(reach_y, abs(starts[j, 1]) + abs(steps[j, 1]) * n)
        reach_z = max(reach_z, abs(starts[j, 2]) + abs(steps[j, 2]) * n)
    grow = 1.0 + 4.0 * UNIT
    return reach_x * grow, reach_y * grow, reach_z * grow


@njit(cache=True, nogil=True)
def _exact_coarse(x, y, z, out, lo, hi, n_coarse, fast_ok, a, b, tolerance):
    """The exact clearance (:func:`.sine_kernel._clearance`) in ``out`` at the coarse samples ``x, y, z``
    (``n_coarse[j]`` of segment ``j``) of the segments ``lo … hi − 1`` where the fast one does not
    apply (``fast_ok``)."""
    o = 0
    for j in range(lo, hi):
        m = n_coarse[j]
        if not fast_ok[j]:
            for q in range(o, o + m):
                out[q] = _clearance(x[q], y[q], z[q], a, b, tolerance)
        o += m


@njit(cache=True, nogil=True)
def _exact_runs(x, y, z, out, runs, fast_ok, a, b, tolerance):
    """The same at the samples of the runs (rows ``segment, first piece, end piece, offset``)."""
    for r in range(runs.shape[0]):
        if not fast_ok[runs[r, 0]]:
            o = runs[r, 3]
            for q in range(o, o + runs[r, 2] - runs[r, 1] + 1):
                out[q] = _clearance(x[q], y[q], z[q], a, b, tolerance)


@njit(cache=True, nogil=True, inline="always")
def segment_errors(starts, steps, counts, a, b):
    """``(errors, fast_ok, all_fast)``: per segment the bound ``ε`` of :func:`.sine_fast.float64_error_bound`
    and whether the fast clearance applies. The bound of the batch's largest sample coordinates
    holds for every segment; a segment's own is computed only where some argument is too large for
    the fast sine (there the exact clearance stands in for it; NaN coordinates too)."""
    k = counts.shape[0]
    errors = np.empty(k)
    fast_ok = np.empty(k, dtype=np.bool_)
    error, ok = float64_error_bound(*_reach(starts, steps, counts, 0, k), a, b)
    for j in range(k):
        if ok:
            errors[j], fast_ok[j] = error, True
        else:
            errors[j], fast_ok[j] = float64_error_bound(*_reach(starts, steps, counts, j, j + 1), a, b)
    return errors, fast_ok, ok


@njit(cache=True, nogil=True, inline="always")
def coarse_points(starts, steps, counts, n_coarse, stride, lo, hi, total):
    """``x, y, z`` of the ``total`` coarse samples of segments ``lo … hi − 1``: indices ``i = 0,
    stride, 2·stride, …`` and ``counts[j]``, each ``start + i·step`` as :func:`.sine_kernel._pieces`
    forms its samples (the same doubles)."""
    x, y, z = np.empty(total), np.empty(total), np.empty(total)
    o = 0
    for j in range(lo, hi):
        x0, y0, z0, n = starts[j, 0], starts[j, 1], starts[j, 2], counts[j]
        sx, sy, sz = steps[j, 0], steps[j, 1], steps[j, 2]
        m = n_coarse[j] - 1
        for q in range(m):
            i = q * stride
            x[o + q], y[o + q], z[o + q] = x0 + i * sx, y0 + i * sy, z0 + i * sz
        x[o + m], y[o + m], z[o + m] = x0 + n * sx, y0 + n * sy, z0 + n * sz
        o += m + 1
    return x, y, z


@njit(cache=True, nogil=True, inline="always")
def decide_intervals(starts, steps, counts, D, coarse, errors, exclude_start, exclude_end, tolerance, curvature, a, b,
                     stride, lo, hi, below):
    """Decide the intervals of segments ``lo … hi − 1`` from the clearances ``coarse`` of their
    coarse samples (:func:`under_lengths` says how); add the pieces decided below to ``below[j]``
    and return ``(runs, n_points)``: the runs of consecutive undecided intervals, in order, as rows
    ``(j, first piece, end piece, offset)``, the offset of the run's samples (from its first
    piece's start to its end piece's end) among the ``n_points`` samples of all the runs
    (:func:`run_points`). A segment of ``q``
    intervals has at most ``(q + 1) // 2`` runs, so ``coarse.size // 2 + hi − lo`` rows hold them."""
    runs = np.empty((coarse.shape[0] // 2 + hi - lo + 1, 4), dtype=np.int64)
    n_runs = 0
    o = 0
    c = 0
    for j in range(lo, hi):
        sx, sy, n = steps[j, 0], steps[j, 1], counts[j]
        wide = 2.0 * errors[j] + tolerance
        span = sx * sx + sy * sy
        root_dip = math.sqrt((0.5 * curvature) * span)
        root_rise = -1.0                              # computed when an interval first needs it
        f1 = coarse[c]
        above1 = -1.0                                 # √lb of the interval's right end, if computed
        under1 = -1.0                                 # √−ub of it, if computed
        previous = False                              # the interval before was undecided
        i = 0
        while i < n:
            i_hi = min(i + stride, n)
            f0 = f1
            f1 = coarse[c + 1]
            above0, under0 = above1, under1
            above1 = under1 = -1.0
            p = i_hi - i
            decided = False
            lb0, lb1 = f0 - wide, f1 - wide
            if lb0 >= 0.0 and lb1 >= 0.0:
                above1 = math.sqrt(lb1)
                decided = (math.sqrt(lb0) if above0 < 0.0 else above0) + above1 >= root_dip * p
            else:
                ub0, ub1 = f0 + wide, f1 + wide
                if (ub0 < 0.0 and ub1 < 0.0 and not (i == 0 and exclude_start[j])
                        and not (i_hi == n and exclude_end[j])):
                    if root_rise < 0.0:
                        rise = _upper_curvature(starts[j, 0], starts[j, 1], D[j, 0], D[j, 1], a, b)
                        root_rise = math.sqrt((0.5 * rise) * span)
                    under1 = math.sqrt(-ub1)
                    if (math.sqrt(-ub0) if under0 < 0.0 else under0) + under1 >= root_rise * p:
                        below[j] += p
                        decided = True
            if not decided:
                if previous:                          # the run goes on, one interval longer
                    runs[n_runs - 1, 2] = i_hi
                    o += p
                else:
                    runs[n_runs, 0], runs[n_runs, 1], runs[n_runs, 2], runs[n_runs, 3] = j, i, i_hi, o
                    n_runs += 1
                    o += p + 1
            previous = not decided
            i = i_hi
            c += 1
        c += 1                                        # the segment's last coarse sample
    return runs[:n_runs], o


@njit(cache=True, nogil=True)
def run_points(starts, steps, runs, n_points):
    """``x, y, z`` of the ``n_points`` samples of the runs of :func:`decide_intervals`, run after run,
    each ``start + i·step`` as :func:`.sine_kernel._pieces` forms its samples (the same doubles)."""
    x, y, z = np.empty(n_points), np.empty(n_points), np.empty(n_points)
    for r in range(runs.shape[0]):
        j, o = runs[r, 0], runs[r, 3]
        x0, y0, z0, sx, sy, sz = starts[j, 0], starts[j, 1], starts[j, 2], steps[j, 0], steps[j, 1], steps[j, 2]
        for t in range(runs[r, 1], runs[r, 2] + 1):
            x[o], y[o], z[o] = x0 + t * sx, y0 + t * sy, z0 + t * sz
            o += 1
    return x, y, z


@njit(cache=True, nogil=True)
def under_lengths(starts, D, L, step, exclude_start, exclude_end, tolerance, curvature, a, b, stride, block):
    """Certified length below the terrain of each segment ``starts[j] → starts[j] + D[j]`` (length
    ``L[j]``) of a batch, U12 at ``step``: :func:`.sine_kernel.under_lengths` bit for bit, coarse
    to fine at ``stride >= 2``, in blocks of segments of at most ``block`` coarse samples (at least
    one segment each).

    ``ε`` is :func:`.sine_fast.float64_error_bound` of the batch's largest sample coordinates (of a
    segment's own where an argument is too large for the fast sine; NaN coordinates too).
    An interval ``[q·stride, min((q + 1)·stride, n)]`` of ``p`` pieces between two coarse samples
    with fast clearances ``f0, f1`` is decided with the margin ``m = 2ε + tolerance`` (one ``ε``
    more than the fine pass takes, for the exact clearances' own rounding):

    - *clear*: ``lb = f − m >= 0`` at both ends and ``√lb0 + √lb1 >= p·√(H/2·|step_xy|²)``, U12's
      certificate over the interval: the clearance is at least ``tolerance + ε`` along it, so
      every sample is surely not below and no refinement finds a part below: the fine pass adds
      nothing there.
    - *below*: neither end excluded, ``ub = f + m < 0`` at both ends and ``√−ub0 + √−ub1 >=
      p·√(H+/2·|step_xy|²)`` with the upper bound ``H+`` (:func:`_upper_curvature`; ``inf`` on the
      cone point: never): the clearance is at most ``−tolerance − ε`` along it, so every piece
      has both ends below: the fine pass counts ``p`` such pieces.
    - otherwise *undecided*: the fine pass runs over it, its samples evaluated as the coarse ones.

    Segment ``j`` counts its pieces decided below, then runs :func:`.sine_kernel._pieces` over
    its undecided runs left to right (with the margin ``ε + tolerance``); the intervals decided
    clear add nothing there, so the shares of the crossing pieces and each refinement level are
    the same sums of the same terms in the same order, and the result is the same.
    """
    steps, counts, pieces = segment_pieces(D, L, step)
    k = counts.shape[0]
    out = np.zeros(k)
    below = np.zeros(k, dtype=np.int64)
    stack = np.empty((_STACK, 5))
    children = np.empty((_PARTS, 3))
    levels = np.zeros(64)
    errors, fast_ok, all_fast = segment_errors(starts, steps, counts, a, b)
    n_coarse = np.empty(k, dtype=np.int64)            # coarse samples per segment
    for j in range(k):
        n_coarse[j] = coarse_count(counts[j], stride)
    lo = 0
    while lo < k:
        hi = lo
        total = 0
        while hi < k:
            c = n_coarse[hi]
            if hi > lo and total + c > block:
                break
            total += c
            hi += 1
        x, y, z = coarse_points(starts, steps, counts, n_coarse, stride, lo, hi, total)
        coarse = np.empty(total)
        fast_clearances(x, y, z, a, b, coarse)
        if not all_fast:
            _exact_coarse(x, y, z, coarse, lo, hi, n_coarse, fast_ok, a, b, tolerance)
        runs, n_points = decide_intervals(starts, steps, counts, D, coarse, errors, exclude_start, exclude_end,
                                          tolerance, curvature, a, b, stride, lo, hi, below)
        fx, fy, fz = run_points(starts, steps, runs, n_points)
        fine = np.empty(fx.shape[0])
        fast_clearances(fx, fy, fz, a, b, fine)
        if not all_fast:
            _exact_runs(fx, fy, fz, fine, runs, fast_ok, a, b, tolerance)
        # the fine pass over the runs, segment by segment
        r = 0
        n_runs = runs.shape[0]
        for j in range(lo, hi):
            n = counts[j]
            n_both = below[j]
            crossing = 0.0
            n_levels = 1
            if r < n_runs and runs[r, 0] == j:
                root_dip = math.sqrt((0.5 * curvature) * (steps[j, 0] * steps[j, 0] + steps[j, 1] * steps[j, 1]))
                margin = errors[j] + tolerance
                levels[:] = 0.0
                while r < n_runs and runs[r, 0] == j:
                    both, crossing, n_levels, levels, stack = _pieces(
                        starts[j, 0], starts[j, 1], starts[j, 2], steps[j, 0], steps[j, 1], steps[j, 2], n,
                        pieces[j], root_dip, runs[r, 1], runs[r, 2], fine, fast_ok[j], runs[r, 3], exclude_start[j],
                        exclude_end[j], margin, tolerance, a, b, crossing, n_levels, levels, stack, children)
                    n_both += both
                    r += 1
            refined = 0.0
            for d in range(1, n_levels):
                refined += levels[d]
            out[j] = (n_both * pieces[j] + crossing) + refined
        lo = hi
    return out
