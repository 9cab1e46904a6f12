"""The exact ``L_inside`` of U10–U13, compiled: the segment × zone pairs' coefficients in vectorised loops, then roots.

:meth:`.CostModel._inside` calls :func:`inside_totals` (:func:`inside_lengths` summed per path). On segment ``j`` at arc length ``s``
(time ``t_j + s/speed``) the horizontal offset of the UCAV from zone ``i`` is ``p + u·s`` with
``p = A_j − C_i − V_i t_j`` and ``u = (B_j − A_j)_xy / L_j − V_i / speed``; it is inside while
``|u|² s² + 2(p·u) s + |p|² − r_i² < 0``, between the two roots clipped to ``[0, L_j]``. The
union over zones (U10) is taken per segment by sorting that segment's intervals. A pair whose
discriminant is not positive (the line of relative motion misses the circle) costs six
multiplications and no further work: that is the broad phase. So does a pair outside its circle
at the segment's start (``|p|² − r² > 0``) and moving away (``p·u > 0``): both roots are then
negative (``w < 0``), the clipped interval empty, as the roots would have found. A relative
velocity so small that ``|u|²`` underflows to 0 counts as none (the offset is then constant to
far below a unit over any segment), where the roots would divide by that 0. The coefficients
and these tests of every pair are computed zone by zone over a block of segments (one loop the
compiler vectorises); the roots and the union then run only for the segments some zone can
reach, the same operations in the same order as one pair at a time, so the same bits.

Compiled with numba on first use and cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .cost_kernel import pairwise_sum


#: Segments whose pair coefficients one pass of :func:`inside_lengths` computes at a time (its
#: arrays of a block, seven zones' worth, stay in the level-1 and level-2 caches).
_BLOCK = 1024


@njit(cache=True, nogil=True)
def _pair_coefficients(x, y, ux_s, uy_s, t0, zx, zy, zr2, zvx, zvy, zux, zuy, qa, qb, qc, candidates, count):
    """``qa = |u|²``, ``qb = p·u``, ``qc = |p|² − r²`` of every segment ``s < count`` (start ``x, y``,
    horizontal unit direction ``ux_s, uy_s``, start time ``t0``) and zone ``i``, into row ``i``, and
    per segment the number of zones whose roots can give it a length (``candidates``): for each
    zone one loop over the segments, which the compiler vectorises (the operations of a pair are
    those of the scalar form, in its order, so the same bits)."""
    for s in range(count):
        candidates[s] = 0
    for i in range(zx.shape[0]):
        for s in range(count):
            ux = ux_s[s] - zux[i]
            uy = uy_s[s] - zuy[i]
            px = x[s] - zx[i] - zvx[i] * t0[s]
            py = y[s] - zy[i] - zvy[i] * t0[s]
            a = ux * ux + uy * uy
            b = px * ux + py * uy
            c = px * px + py * py - zr2[i]
            qa[i, s], qb[i, s], qc[i, s] = a, b, c
            moving_away = c > 0 and b > 0
            meets = (b * b - a * c > 0 and a > 0) or (a == 0 and c < 0)
            candidates[s] += 1 if meets and not moving_away else 0


@njit(cache=True, nogil=True)
def inside_lengths(W, D, L, zx, zy, zr2, zvx, zvy, zux, zuy, speed):
    """Per segment of the polylines ``W (n, p, 3)`` (vectors ``D``, lengths ``L``, ``(n, p − 1)``),
    the length inside the union of the moving zones (centers ``zx, zy``, squared radii ``zr2``,
    velocities ``zvx, zvy`` and ``zux, zuy = V / speed``): an ``(n, p − 1)`` array. Block by block
    of whole paths (about :data:`_BLOCK` segments), the coefficients of every segment × zone pair
    first (:func:`_pair_coefficients`), then the roots and the union of the segments that some
    zone can reach (the others keep 0, as their pairs would all have been skipped)."""
    n, m = L.shape
    z = zx.shape[0]
    out = np.zeros((n, m))
    if n == 0 or m == 0 or z == 0:
        return out
    lo = np.empty(z)
    hi = np.empty(z)
    paths = max(1, _BLOCK // m)
    room = min(n, paths) * m
    x, y, ux_s, uy_s, t0 = np.empty(room), np.empty(room), np.empty(room), np.empty(room), np.empty(room)
    qa, qb, qc = np.empty((z, room)), np.empty((z, room)), np.empty((z, room))
    candidates = np.empty(room, dtype=np.int64)
    for k0 in range(0, n, paths):
        k1 = min(n, k0 + paths)
        count = (k1 - k0) * m
        s = 0
        for k in range(k0, k1):
            cum = 0.0
            for j in range(m):
                length = L[k, j]
                cum += length
                t0[s] = (cum - length) / speed           # time at the segment's start
                inv = 1.0 / length if length > 0 else 0.0
                x[s], y[s] = W[k, j, 0], W[k, j, 1]
                ux_s[s], uy_s[s] = D[k, j, 0] * inv, D[k, j, 1] * inv
                s += 1
        _pair_coefficients(x, y, ux_s, uy_s, t0, zx, zy, zr2, zvx, zvy, zux, zuy, qa, qb, qc, candidates, count)
        s = 0
        for k in range(k0, k1):
            for j in range(m):
                if candidates[s] == 0:                   # no zone's roots give this segment a length
                    s += 1
                    continue
                length = L[k, j]
                found = 0
                total = 0.0
                for i in range(z):
                    a_, b_, c_ = qa[i, s], qb[i, s], qc[i, s]
                    if c_ > 0 and b_ > 0:                # outside and moving away: both roots < 0
                        continue
                    disc = b_ * b_ - a_ * c_
                    if disc > 0 and a_ > 0:              # the line of relative motion meets the circle
                        w = -(math.copysign(math.sqrt(disc), b_) + b_)   # stable roots w/a and c/w
                        r1 = w / a_
                        r2 = c_ / w
                        a = max(min(r1, r2), 0.0)
                        b = min(max(r1, r2), length)
                    elif a_ == 0 and c_ < 0:             # constant offset (or |u|² below the smallest
                        # double while (p·u)² is not), inside all along
                        a, b = 0.0, length
                    else:
                        continue
                    if b - a > 0:
                        lo[found], hi[found] = a, a + (b - a)
                        found += 1
                        total += b - a
                if found > 1:                            # inside two or more zones: union
                    for p in range(1, found):            # (insertion sort by start)
                        xl, yh = lo[p], hi[p]
                        q = p - 1
                        while q >= 0 and lo[q] > xl:
                            lo[q + 1], hi[q + 1] = lo[q], hi[q]
                            q -= 1
                        lo[q + 1], hi[q + 1] = xl, yh
                    total = 0.0
                    reach = 0.0
                    for p in range(found):
                        total += max(0.0, hi[p] - max(lo[p], reach))
                        reach = max(reach, hi[p])
                out[k, j] = total
                s += 1
    return out


@njit(cache=True, nogil=True)
def inside_totals(W, D, L, zones, speed):
    """``L_inside`` of each path (U10–U13): the sum over its segments of :func:`inside_lengths`
    (zones as the rows ``zx, zy, zr2, zvx, zvy, zux, zuy`` of ``zones (7, z)``), in the order of
    numpy's ``sum(axis=1)`` (:func:`.cost_kernel.pairwise_sum`), so the same bits."""
    per_segment = inside_lengths(W, D, L, zones[0], zones[1], zones[2], zones[3], zones[4], zones[5], zones[6],
                                 speed)
    n, m = per_segment.shape
    flat = per_segment.reshape(n * m)
    out = np.empty(n)
    for k in range(n):
        out[k] = pairwise_sum(flat, k * m, m)
    return out
