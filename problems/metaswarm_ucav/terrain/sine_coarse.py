"""The certified ``L_under`` of Eq. (11) on the terrain of Eq. (1), coarse to fine, compiled.

:meth:`.SineTerrain.under_length` (without the error bound, for a batch of at least
:data:`.sine.COARSE_MIN_SEGMENTS` segments) calls, block by block: :func:`coarse_points32` (the
float32 samples at every ``stride``-th index of each segment and at its last one, the values
:func:`.sine_kernel.sample_points32` forms there), numpy's float32 heights of them,
:func:`coarse_intervals` (the intervals between two coarse samples that U12's certificate settles
as clear or as surely below, and the float32 samples of the others), their heights, and
:func:`coarse_under_lengths`, the loop of :func:`.sine_kernel.under_lengths` over the undecided
intervals only. The lengths are those of :func:`.sine_kernel.under_lengths` bit for bit
(``docs/ucav.md``, Performance, *Coarse to fine*; ``tests/ucav/test_ucav_coarse_under.py``).

Compiled with numba on first use and cached on disk (``cache=True``), as :mod:`.sine_kernel`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .sine_kernel import _PARTS, _STACK, _pieces, _point_arrays, _put_point32, _segment32


@njit(cache=True, nogil=True)
def coarse_points32(starts, steps, counts, stride):
    """The samples of :func:`sample_points32` at the indices ``i = 0, stride, 2·stride, …`` of each
    segment and at its last one, ``i = counts[j]``, formed the same way (the same float32 values),
    segment after segment: ``x, y, z`` float32 arrays and the same ``reach`` as
    :func:`sample_points32` (the bound of :func:`.sine.fast_error_bound` covers the fine samples)."""
    total = 0
    for j in range(counts.shape[0]):
        total += (counts[j] + stride - 1) // stride + 1
    reach, x, y, z = _point_arrays(total)
    o = 0
    for j in range(starts.shape[0]):
        x0, y0, z0, sx, sy, sz = _segment32(starts, steps, counts, j, reach)
        n = counts[j]
        i = 0
        while True:
            _put_point32(x, y, z, o, i, x0, y0, z0, sx, sy, sz)
            o += 1
            if i == n:
                break
            i = min(i + stride, n)
    return x, y, z, reach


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
def coarse_intervals(starts, steps, counts, vectors, coarse, error, exclude_start, exclude_end, tolerance,
                     curvature, a, b, stride):
    """Decide the coarse intervals ``[q·stride, min((q + 1)·stride, n)]`` of each segment (``n``
    pieces) from the fast clearances ``coarse`` of :func:`coarse_points32` (within ``error``);
    return ``(below, runs, x, y, z)``: ``below[j]`` the pieces of segment ``j`` in intervals
    surely below the terrain, ``runs`` rows ``(j, lo, hi, offset)`` of the consecutive undecided
    intervals (pieces ``lo … hi − 1``), and the float32 fine samples ``i = lo … hi`` of every run
    (at ``offset``), formed as :func:`sample_points32` forms them.

    With the bounds ``lb = fast − m`` and ``ub = fast + m`` of an interval's end clearances
    (``m = 2·error + tolerance``: one ``error`` more than the fine pass takes, which covers the
    rounding of its double-precision clearances) and ``p`` pieces in the interval:

    - *clear*: ``lb0, lb1 >= 0`` and ``√lb0 + √lb1 >= p·√(H/2·|step_xy|²)``, U12's certificate over
      the interval: the clearance is at least ``tolerance + error`` along it, so every fine sample is
      surely or exactly not below and no refinement finds a part below: the fine pass adds nothing.
    - *below*: neither end excluded, ``ub0, ub1 < 0`` and ``√−ub0 + √−ub1 >= p·√(H+/2·|step_xy|²)``
      with the upper bound ``H+`` (:func:`_upper_curvature`; ``inf`` on the cone point: never):
      the clearance is at most ``−tolerance − error`` along it, so every fine sample is below and
      every piece has both ends below: the fine pass counts ``p`` such pieces.
    - otherwise *undecided*: the fine pass runs over it.
    """
    k = counts.shape[0]
    below = np.zeros(k, dtype=np.int64)
    undecided = np.zeros(coarse.shape[0], dtype=np.bool_)  # interval q of a segment: at its first coarse sample
    wide = 2.0 * error + tolerance
    n_runs = 0
    n_fine = 0
    c = 0
    for j in range(k):
        n = counts[j]
        span = steps[j, 0] * steps[j, 0] + steps[j, 1] * steps[j, 1]
        root_dip = math.sqrt((0.5 * curvature) * span)
        root_rise = -1.0                              # computed when an interval first needs it
        lo = 0
        f1 = np.float64(coarse[c])
        above1 = -1.0                                 # √lb of the interval's right end, if computed
        under1 = -1.0                                 # √−ub of it, if computed
        previous = False                              # the interval before was undecided
        while lo < n:
            hi = min(lo + stride, n)
            f0 = f1
            f1 = np.float64(coarse[c + 1])
            above0, under0 = above1, under1
            above1 = under1 = -1.0
            p = hi - lo
            decided = False
            lb0, lb1 = f0 - wide, f1 - wide
            if lb0 >= 0.0 and lb1 >= 0.0:
                above1 = math.sqrt(lb1)
                decided = (math.sqrt(lb0) if above0 < 0.0 else above0) + above1 >= root_dip * p
            else:
                ub0, ub1 = f0 + wide, f1 + wide
                if (ub0 < 0.0 and ub1 < 0.0 and not (lo == 0 and exclude_start[j])
                        and not (hi == n and exclude_end[j])):
                    if root_rise < 0.0:
                        rise = _upper_curvature(starts[j, 0], starts[j, 1], vectors[j, 0], vectors[j, 1], a, b)
                        root_rise = math.sqrt((0.5 * rise) * span)
                    under1 = math.sqrt(-ub1)
                    if (math.sqrt(-ub0) if under0 < 0.0 else under0) + under1 >= root_rise * p:
                        below[j] += p
                        decided = True
            if not decided:
                undecided[c] = True
                n_fine += p if previous else p + 1
                n_runs += 0 if previous else 1
            previous = not decided
            lo = hi
            c += 1
        c += 1                                        # the segment's last coarse sample
    runs = np.empty((n_runs, 4), dtype=np.int64)
    reach, x, y, z = _point_arrays(n_fine)           # (the reach of the fine samples is not needed)
    r = 0
    o = 0
    c = 0
    for j in range(k):
        n = counts[j]
        x0, y0, z0, sx, sy, sz = _segment32(starts, steps, counts, j, reach)
        lo = 0
        while lo < n:
            if undecided[c]:
                run_lo = lo
                while lo < n and undecided[c]:
                    lo = min(lo + stride, n)
                    c += 1
                runs[r, 0], runs[r, 1], runs[r, 2], runs[r, 3] = j, run_lo, lo, o
                r += 1
                for i in range(run_lo, lo + 1):
                    _put_point32(x, y, z, o, i, x0, y0, z0, sx, sy, sz)
                    o += 1
            else:
                lo = min(lo + stride, n)
                c += 1
        c += 1
    return below, runs, x, y, z


@njit(cache=True, nogil=True)
def coarse_under_lengths(starts, steps, counts, pieces, below, runs, fast, error, exclude_start, exclude_end,
                         tolerance, curvature, a, b):
    """:func:`under_lengths` after :func:`coarse_intervals`: the same result bit for bit.

    Segment ``j`` counts ``below[j]`` pieces with both ends below, then runs the fine pass
    (:func:`.sine_kernel._pieces`) over its undecided runs left to right (``fast`` the clearances of their
    samples); the intervals decided clear add nothing there, so ``crossing`` and each refinement
    level are the same sums of the same terms in the same order, and the final sum is the same.
    """
    k = starts.shape[0]
    out = np.zeros(k)
    stack = np.empty((_STACK, 5))
    children = np.empty((_PARTS, 3))
    levels = np.zeros(64)
    margin = error + tolerance
    r = 0
    n_runs = runs.shape[0]
    for j in range(k):
        n = counts[j]
        n_both = below[j]
        crossing = 0.0
        n_levels = 1
        if r < n_runs and runs[r, 0] == j:
            root_dip = math.sqrt((0.5 * curvature) * (steps[j, 0] * steps[j, 0] + steps[j, 1] * steps[j, 1]))
            levels[:] = 0.0
            while r < n_runs and runs[r, 0] == j:
                both, crossing, n_levels, levels, stack = _pieces(
                    starts[j, 0], starts[j, 1], starts[j, 2], steps[j, 0], steps[j, 1], steps[j, 2], n, pieces[j],
                    root_dip, runs[r, 1], runs[r, 2], fast, runs[r, 3], exclude_start[j], exclude_end[j], margin,
                    tolerance, a, b, crossing, n_levels, levels, stack, children)
                n_both += both
                r += 1
        refined = 0.0
        for d in range(1, n_levels):
            refined += levels[d]
        out[j] = (n_both * pieces[j] + crossing) + refined
    return out
