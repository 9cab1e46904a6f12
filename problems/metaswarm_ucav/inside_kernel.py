"""The exact ``L_inside`` of U10–U13, compiled: one pass over the segment × zone pairs.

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
far below a unit over any segment), where the roots would divide by that 0.

Compiled with numba on first use and cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .cost_kernel import pairwise_sum


@njit(cache=True, nogil=True)
def inside_lengths(W, D, L, zx, zy, zr2, zvx, zvy, zux, zuy, speed):
    """Per segment of the polylines ``W (n, p, 3)`` (vectors ``D``, lengths ``L``, ``(n, p − 1)``),
    the length inside the union of the moving zones (centers ``zx, zy``, squared radii ``zr2``,
    velocities ``zvx, zvy`` and ``zux, zuy = V / speed``): an ``(n, p − 1)`` array."""
    n, m = L.shape
    z = zx.shape[0]
    out = np.zeros((n, m))
    lo = np.empty(z)
    hi = np.empty(z)
    for k in range(n):
        cum = 0.0
        for j in range(m):
            length = L[k, j]
            cum += length
            t0 = (cum - length) / speed                  # time at the segment's start
            inv = 1.0 / length if length > 0 else 0.0
            ax, ay = W[k, j, 0], W[k, j, 1]
            dxs, dys = D[k, j, 0] * inv, D[k, j, 1] * inv
            found = 0
            total = 0.0
            for i in range(z):
                ux = dxs - zux[i]
                uy = dys - zuy[i]
                px = ax - zx[i] - zvx[i] * t0
                py = ay - zy[i] - zvy[i] * t0
                qa = ux * ux + uy * uy
                qb = px * ux + py * uy
                qc = px * px + py * py - zr2[i]
                if qc > 0 and qb > 0:                    # outside and moving away: both roots < 0
                    continue
                disc = qb * qb - qa * qc
                if disc > 0 and qa > 0:                  # the line of relative motion meets the circle
                    w = -(math.copysign(math.sqrt(disc), qb) + qb)   # stable roots w/a and c/w
                    r1 = w / qa
                    r2 = qc / w
                    a = max(min(r1, r2), 0.0)
                    b = min(max(r1, r2), length)
                elif qa == 0 and qc < 0:                 # constant offset (or |u|² below the smallest
                    # double while (p·u)² is not), inside all along
                    a, b = 0.0, length
                else:
                    continue
                if b - a > 0:
                    lo[found], hi[found] = a, a + (b - a)
                    found += 1
                    total += b - a
            if found > 1:                                # inside two or more zones: union
                for p in range(1, found):                # (insertion sort by start)
                    x, y = lo[p], hi[p]
                    q = p - 1
                    while q >= 0 and lo[q] > x:
                        lo[q + 1], hi[q + 1] = lo[q], hi[q]
                        q -= 1
                    lo[q + 1], hi[q + 1] = x, y
                total = 0.0
                reach = 0.0
                for p in range(found):
                    total += max(0.0, hi[p] - max(lo[p], reach))
                    reach = max(reach, hi[p])
            out[k, j] = total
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
