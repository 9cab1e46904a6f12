"""The exact length of straight segments under a gridded terrain, compiled: one pass over all segments.

:func:`under_lengths` computes what :func:`.grid_kernel.segment_under_length` computes (the
module docstring of :mod:`.grid_kernel` describes the method: split at the block lines of each
coarse level, decide a piece from its block's highest and lowest node, split what is left at
the cell lines, solve the quadratic clearance on each cell piece), with the same floating-point
operations in the same order, so its lengths are the same bit for bit. The vectorised
formulation builds every list of crossings and pieces of every level in flat arrays; this one
walks each segment in turn through the levels, deciding each piece as the merge of its crossings
yields it and keeping only the sub-segments one level hands to the next, so that one call does
the whole batch with no temporaries of the batch's size. A cell piece's share below is that of
its clearance quadratic (:mod:`.grid_quadratic`), whose roots are not solved where it is
certified non-negative with a margin: its share below is 0.0 either way. A segment at or above
the highest node of every coarsest block of its bounding box is not walked at all
(:func:`_clear_of_blocks`): every piece of it would be clear.

Two details of the vectorised formulation are reproduced on purpose, since they decide the last
bits: the crossings of the ``u`` lines and of the ``v`` lines of a (sub-)segment are merged on
the key ``index + s/2``, where ``index`` is the (sub-)segment's rank in its level's list (ties:
the ``u`` crossing first; :mod:`.grid_crossings`), and each level's lengths are added up
separately and then in the order coarsest, …, cells.

Kept out of the loops, as measured on ``benchmarks/bench_grid.py``: arrays handed to helpers
(numba counts each reference, an atomic operation: the levels run in :func:`under_lengths` on
one flat table of block bounds), wrap-around tests of indices that cannot be negative (they are
unsigned), the coordinates of a piece's start where they are its predecessor's end, and the
division by a power-of-two block size (a product by its reciprocal, the same number).

Compiled with numba on first use and cached on disk (``cache=True``), with numpy's error model
(no test for a zero divisor: every division here has one that is not zero, as in the vectorised
formulation, where a zero divisor's result is never used).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .grid_crossings import crossing_lists, merge_start, next_piece
from .grid_quadratic import share_below

#: Fields of a sub-segment handed from one level to the next: grid coordinates of both ends and
#: the length it stands for.
_U0, _V0, _Z0, _U1, _V1, _Z1, _LENGTH = range(7)

#: The largest bounding box, in blocks of the coarsest level, that :func:`_clear_of_blocks` tests.
CLEAR_BOX_BLOCKS = 64

#: 1 as an unsigned index (an offset that keeps an index unsigned).
_ONE = np.uintp(1)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _same(a, b):
    """Whether the parameters ``a`` and ``b`` are the same number, down to the sign of a zero."""
    return a == b and (a != 0.0 or math.copysign(1.0, a) == math.copysign(1.0, b))


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _cell_share(H, nearest, u0, v0, z0, u1, v1, z1, index):
    """Share of the parameter range of the (sub-)segment of rank ``index`` below the terrain, cell
    piece by cell piece (:func:`.grid_kernel._fine` and :func:`.grid_kernel._under_on_pieces`; the
    cell's form and its lowest and highest corner from its four heights, as
    :func:`.grid_kernel.cell_coefficients` computes them). A piece of no width is skipped: its share
    is 0.0, and a sub-segment handed on by a block level has one at each end (it starts and ends
    on cell lines)."""
    ny, nx = H.shape
    off = 0.5 if nearest else 0.0
    list_u, list_v, n = crossing_lists(u0, v0, u1, v1, off, nx - 1.0 - off, off, ny - 1.0 - off, 1.0)
    state = merge_start(list_u, list_v, index)
    du = u1 - u0
    dv = v1 - v0
    dz = z1 - z0
    share = 0.0
    prev = 0.0
    last = 0.0                                                # the parameter of (ub, vb, zb)
    ub = min(max(u0 + 0.0 * du, 0.0), nx - 1.0)
    vb = min(max(v0 + 0.0 * dv, 0.0), ny - 1.0)
    zb = z0 + 0.0 * dz
    for p in range(n):
        sa, sb, prev, state = next_piece(list_u, list_v, index, state, prev)
        if not sb > sa:                                       # adds 0.0 (as at each end of a block's piece)
            continue
        if _same(sa, last):                                   # the previous piece's end
            ua, va, za = ub, vb, zb
        else:
            ua = min(max(u0 + sa * du, 0.0), nx - 1.0)
            va = min(max(v0 + sa * dv, 0.0), ny - 1.0)
            za = z0 + sa * dz
        ub = min(max(u0 + sb * du, 0.0), nx - 1.0)
        vb = min(max(v0 + sb * dv, 0.0), ny - 1.0)
        zb = z0 + sb * dz
        last = sb
        width = sb - sa
        if nearest:
            h = H[int(np.floor(0.5 * (va + vb) + 0.5)), int(np.floor(0.5 * (ua + ub) + 0.5))]
            share += share_below(0.0, zb - za, za - h) * width
            continue
        i = min(int(0.5 * (ua + ub)), nx - 2)
        j = min(int(0.5 * (va + vb)), ny - 2)
        row = np.uintp(j)
        col = np.uintp(i)
        h00 = H[row, col]
        h10 = H[row, col + _ONE]
        h01 = H[row + _ONE, col]
        h11 = H[row + _ONE, col + _ONE]
        low = min(min(h00, h10), min(h01, h11))
        high = max(max(h00, h10), max(h01, h11))
        z_lo = min(za, zb)
        z_hi = max(za, zb)
        if z_hi < low:                                       # under all along
            share += width
        elif z_lo < high:
            ex = h10 - h00
            ey = h01 - h00
            kk = h00 - h10 - h01 + h11
            px = ua - i
            qx = ub - ua
            py = va - j
            qy = vb - va
            c2 = -kk * qx * qy
            c1 = (zb - za) - (ex * qx + ey * qy + kk * (px * qy + py * qx))
            c0 = za - (h00 + ex * px + ey * py + kk * px * py)
            share += share_below(c2, c1, c0) * width
    return share


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _clear_of_blocks(bounds, first, rows, cols, u0, v0, u1, v1, z0, z1):
    """Whether the segment ``(u0, v0, z0) → (u1, v1, z1)`` (``u, v`` in blocks of a level whose
    ``rows × cols`` bounds start at pair ``first`` of ``bounds``, :func:`under_lengths`) is at or
    above the highest node of every block of its bounding box, widened by
    ``10⁻⁹ + 10⁻¹⁴ (|u0| + |u1|)`` blocks (and so in ``v``), with a margin of ``10⁻¹⁴ (|z0| + |z1|)``
    below its lower end: then every piece the level cuts it into is clear (its block indices, from
    midpoints ``u0 + s (u1 − u0)`` rounded within ``3·2⁻⁵³ (2|u0| + |u1|)``, stay in the box, and
    its altitudes, rounded, above that margin) and it adds nothing to any level. False as
    well for a box of more than :data:`CLEAR_BOX_BLOCKS` blocks (the test would cost more than it
    saves)."""
    wide_u = 1e-9 + 1e-14 * (abs(u0) + abs(u1))
    wide_v = 1e-9 + 1e-14 * (abs(v0) + abs(v1))
    i0 = int(min(max(min(u0, u1) - wide_u, 0.0), cols - 1e-9))
    i1 = int(min(max(max(u0, u1) + wide_u, 0.0), cols - 1e-9))
    j0 = int(min(max(min(v0, v1) - wide_v, 0.0), rows - 1e-9))
    j1 = int(min(max(max(v0, v1) + wide_v, 0.0), rows - 1e-9))
    if (i1 - i0 + 1) * (j1 - j0 + 1) > CLEAR_BOX_BLOCKS:
        return False
    z = min(z0, z1) - 1e-14 * (abs(z0) + abs(z1))
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            if not z >= bounds[np.uintp(2 * (first + j * cols + i) + 1)]:
                return False
    return True


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _in_blocks(x, b, reciprocal):
    """``x / b``: for a power of two ``b``, ``x · (1/b)``, both ``x·2⁻ᵏ`` correctly rounded."""
    return x * reciprocal if b & (b - 1) == 0 else x / b


@njit(cache=True, nogil=True, error_model="numpy")
def _with_room(buffers):
    """``buffers`` (two lists of sub-segments, ``(2, capacity, 7)``) with twice the capacity."""
    grown = np.empty((2, 2 * buffers.shape[1], buffers.shape[2]))
    grown[:, :buffers.shape[1]] = buffers
    return grown


@njit(cache=True, nogil=True, error_model="numpy")
def under_lengths(A, B, z_shift, H, nearest, top_height, origin_x, origin_y, cell_x, cell_y, block_sizes, bounds,
                  shapes):
    """Exact length of each segment ``A[k] → B[k]`` (``(k, 3)``, map coordinates, altitudes raised
    by ``z_shift`` when it is not 0) strictly below the grid terrain ``H``: NaN for a segment with a
    non-finite coordinate. ``top_height``: the highest node; the block levels, coarsest first, as
    :func:`.grid_kernel.walk_bounds` lays them out: ``block_sizes[L]`` cells a side, the
    ``(lowest, highest)`` node of block ``(J, I)`` at ``bounds[2 p]``, ``bounds[2 p + 1]`` with
    ``p = first + J·cols + I`` and ``(first, rows, cols) = shapes[L]`` (``block_sizes`` may be
    empty).

    The same lengths, bit for bit, as :func:`.grid_kernel.segment_under_length` with the same
    blocks (module docstring). Each level (:func:`.grid_kernel._coarse`) cuts its inputs at its
    block lines; a piece's length under all along goes to ``sums[level]``, and the pieces it cannot
    decide are the next level's inputs. A piece's verdict takes no branch: its length is added as
    0.0 unless it is under all along, and it is written to the next list in any case, which keeps
    it only if it is handed on. When a list would outgrow ``buffers``, they grow and the segment is
    walked again from the same ``ranks``."""
    k = A.shape[0]
    ny, nx = H.shape
    levels = block_sizes.shape[0]
    out = np.zeros(k)
    ranks = np.zeros(levels + 1, dtype=np.int64)            # rank of the next input of each level
    first_ranks = np.empty(levels + 1, dtype=np.int64)      # their values before the current segment
    buffers = np.empty((2, 16, 7))                          # a level's inputs and the sub-segments it hands on
    sums = np.zeros(levels + 1)
    for seg in range(k):
        ax, ay, az = A[seg, 0], A[seg, 1], A[seg, 2]
        bx, by, bz = B[seg, 0], B[seg, 1], B[seg, 2]
        if z_shift != 0.0:
            az = az + z_shift
            bz = bz + z_shift
        if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(az)
                and math.isfinite(bx) and math.isfinite(by) and math.isfinite(bz)):
            out[seg] = np.nan
            continue
        if not min(az, bz) < top_height:
            continue
        dx = bx - ax
        dy = by - ay
        dz = bz - az
        scale = max(max(abs(dx), abs(dy)), abs(dz))
        length = 0.0
        if scale > 0:
            qx = dx / scale
            qy = dy / scale
            qz = dz / scale
            length = scale * math.sqrt(qx * qx + qy * qy + qz * qz)
        u0, v0 = (ax - origin_x) / cell_x, (ay - origin_y) / cell_y
        u1, v1 = (bx - origin_x) / cell_x, (by - origin_y) / cell_y
        if levels:
            b = block_sizes[0]
            reciprocal = 1.0 / b
            if _clear_of_blocks(bounds, shapes[0, 0], shapes[0, 1], shapes[0, 2], _in_blocks(u0, b, reciprocal),
                                _in_blocks(v0, b, reciprocal), _in_blocks(u1, b, reciprocal),
                                _in_blocks(v1, b, reciprocal), az, bz):
                ranks[0] += 1                                # an input of the coarsest level, all clear
                continue
        for level in range(levels + 1):
            first_ranks[level] = ranks[level]
        while True:
            buffers[0, 0, _U0] = u0
            buffers[0, 0, _V0] = v0
            buffers[0, 0, _Z0] = az
            buffers[0, 0, _U1] = u1
            buffers[0, 0, _V1] = v1
            buffers[0, 0, _Z1] = bz
            buffers[0, 0, _LENGTH] = length
            inputs = 0                                      # the list holding this level's inputs
            count = 1
            outgrown = False
            for level in range(levels):
                b = block_sizes[level]
                reciprocal = 1.0 / b
                first, rows, cols = shapes[level, 0], shapes[level, 1], shapes[level, 2]
                source = np.uintp(inputs)
                handed_on = np.uintp(1 - inputs)
                under = 0.0
                handed = 0
                for r in range(count):
                    row = np.uintp(r)
                    su0, sv0, sz0 = buffers[source, row, _U0], buffers[source, row, _V0], buffers[source, row, _Z0]
                    su1, sv1, sz1 = buffers[source, row, _U1], buffers[source, row, _V1], buffers[source, row, _Z1]
                    sub_length = buffers[source, row, _LENGTH]
                    cu0, cv0 = _in_blocks(su0, b, reciprocal), _in_blocks(sv0, b, reciprocal)
                    cu1, cv1 = _in_blocks(su1, b, reciprocal), _in_blocks(sv1, b, reciprocal)
                    index = float(ranks[level])
                    list_u, list_v, n = crossing_lists(cu0, cv0, cu1, cv1, 1.0, cols - 1.0, 1.0, rows - 1.0, 1.0)
                    state = merge_start(list_u, list_v, index)
                    ranks[level] += 1
                    if handed + n > buffers.shape[1]:
                        outgrown = True
                        break
                    du = su1 - su0
                    dv = sv1 - sv0
                    dz = sz1 - sz0
                    prev = 0.0
                    last = 0.0                              # the parameter of (ub, vb, zb)
                    ub = su0 + 0.0 * du
                    vb = sv0 + 0.0 * dv
                    zb = sz0 + 0.0 * dz
                    for p in range(n):
                        sa, sb, prev, state = next_piece(list_u, list_v, index, state, prev)
                        width = sb - sa
                        if not width > 0:
                            continue
                        mid = 0.5 * (sa + sb)
                        mu = int(min(max(cu0 + mid * (cu1 - cu0), 0.0), cols - 1e-9))
                        mv = int(min(max(cv0 + mid * (cv1 - cv0), 0.0), rows - 1e-9))
                        pair = np.uintp(2 * (first + mv * cols + mu))
                        if _same(sa, last):                 # the previous piece's end
                            ua, va, za = ub, vb, zb
                        else:
                            ua = su0 + sa * du
                            va = sv0 + sa * dv
                            za = sz0 + sa * dz
                        ub = su0 + sb * du
                        vb = sv0 + sb * dv
                        zb = sz0 + sb * dz
                        last = sb
                        below = max(za, zb) < bounds[pair]
                        under += width * sub_length if below else 0.0        # + 0.0 leaves a sum >= 0 as it is
                        slot = np.uintp(handed)
                        buffers[handed_on, slot, _U0] = ua                   # kept only if the piece is handed on
                        buffers[handed_on, slot, _V0] = va
                        buffers[handed_on, slot, _Z0] = za
                        buffers[handed_on, slot, _U1] = ub
                        buffers[handed_on, slot, _V1] = vb
                        buffers[handed_on, slot, _Z1] = zb
                        buffers[handed_on, slot, _LENGTH] = sub_length * (sb - sa)
                        handed += 1 if (min(za, zb) < bounds[pair + _ONE] and not below) else 0
                if outgrown:
                    break
                sums[level] = under
                inputs = 1 - inputs
                count = handed
            if not outgrown:
                break
            buffers = _with_room(buffers)
            for level in range(levels + 1):
                ranks[level] = first_ranks[level]
        fine = 0.0
        for r in range(count):
            share = _cell_share(H, nearest, buffers[inputs, r, _U0], buffers[inputs, r, _V0], buffers[inputs, r, _Z0],
                                buffers[inputs, r, _U1], buffers[inputs, r, _V1], buffers[inputs, r, _Z1],
                                float(ranks[levels]))
            ranks[levels] += 1
            fine += share * buffers[inputs, r, _LENGTH]
        total = 0.0
        for level in range(levels):
            total += sums[level]
        out[seg] = total + fine
    return out
