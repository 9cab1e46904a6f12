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
the ``u`` crossing first), and each level's lengths are added up separately and then in the
order coarsest, …, cells.

Compiled with numba on first use and cached on disk (``cache=True``), with numpy's error model
(no test for a zero divisor: every division here has one that is not zero, as in the vectorised
formulation, where a zero divisor's result is never used).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .grid_quadratic import share_below

#: Fields of a sub-segment handed from one level to the next: grid coordinates of both ends and
#: the length it stands for.
_U0, _V0, _Z0, _U1, _V1, _Z1, _LENGTH = range(7)

#: The largest bounding box, in blocks of the coarsest level, that :func:`_clear_of_blocks` tests.
CLEAR_BOX_BLOCKS = 64


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _crossing_range(u0, u1, first_line, last_line, step):
    """``(a, b, count)`` of the lines ``first_line + k·step``, ``k = a … b``, crossed by ``u0 → u1``
    (as :func:`.grid_kernel._crossings` computes them)."""
    du = u1 - u0
    lo = min(u0, u1)
    hi = max(u0, u1)
    a = max(np.ceil((lo - first_line) / step), 0.0)
    b = min(np.floor((hi - first_line) / step), np.floor((last_line - first_line) / step + 1e-9))
    count = 0
    if du != 0:
        c = b - a + 1
        if c > 0:
            count = int(c)
    return a, b, count


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _crossing(u0, du, a, b, m, first_line, step):
    """Parameter ``s`` of the ``m``-th crossing in the direction of travel."""
    k = a + m if du > 0 else b - m
    return (first_line + k * step - u0) / du


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _crossing_lists(u0, v0, u1, v1, first_u, last_u, first_v, last_v, step):
    """The two lists whose merge cuts the (sub-)segment ``(u0, v0) → (u1, v1)`` into pieces (as
    :func:`.grid_kernel._pieces` builds them): the ``u`` list (``s = 0``, the crossings of the
    ``u`` lines, ``s = 1``) and the ``v`` list (the crossings of the ``v`` lines), each as
    ``(start, step along s, first k, last k, length, first line, line step)``, and the number of
    pieces."""
    du = u1 - u0
    dv = v1 - v0
    au, bu, cu = _crossing_range(u0, u1, first_u, last_u, step)
    av, bv, cv = _crossing_range(v0, v1, first_v, last_v, step)
    return (u0, du, au, bu, cu + 2, first_u, step), (v0, dv, av, bv, cv, first_v, step), cu + cv + 1


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _merge_start(list_u, list_v, index):
    """State of the merge of :func:`_crossing_lists` before its first piece, for the (sub-)segment
    of rank ``index``: the next ``u`` element, its parameter and key, the same for ``v``. The
    ``u`` list's ``s = 0`` is the start of the first piece."""
    u0, du, au, bu, nu, first_u, step = list_u
    v0, dv, av, bv, cv, first_v, _ = list_v
    su = 1.0 if nu == 2 else _crossing(u0, du, au, bu, 0, first_u, step)
    sv = _crossing(v0, dv, av, bv, 0, first_v, step) if cv > 0 else 0.0
    return 1, su, index + 0.5 * su, 0, sv, index + 0.5 * sv


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _next_crossing(list_u, list_v, index, state):
    """The next parameter of the merge (on the key ``index + s/2``, ties: the ``u`` element first,
    the order of :func:`.grid_kernel._pieces`) and the state after it. A piece runs from the
    previous parameter ``prev`` to ``max(s, prev)``."""
    u0, du, au, bu, nu, first_u, step = list_u
    v0, dv, av, bv, cv, first_v, _ = list_v
    iu, su, key_u, iv, sv, key_v = state
    if iv >= cv or (iu < nu and key_u <= key_v):
        s = su
        iu += 1
        if iu < nu:
            su = 1.0 if iu == nu - 1 else _crossing(u0, du, au, bu, iu - 1, first_u, step)
            key_u = index + 0.5 * su
    else:
        s = sv
        iv += 1
        if iv < cv:
            sv = _crossing(v0, dv, av, bv, iv, first_v, step)
            key_v = index + 0.5 * sv
    return s, (iu, su, key_u, iv, sv, key_v)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _next_piece(list_u, list_v, index, state, prev):
    """The next piece of the merge of :func:`_crossing_lists`: ``(start, end, prev, state)``, from
    the previous parameter ``prev`` to ``max(s, prev)`` with ``s`` the next one
    (:func:`_next_crossing`), which becomes ``prev``."""
    s, state = _next_crossing(list_u, list_v, index, state)
    return prev, max(s, prev), s, state


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _cell_share(H, nearest, u0, v0, z0, u1, v1, z1, index):
    """Share of the parameter range of the (sub-)segment of rank ``index`` below the terrain, cell
    piece by cell piece (:func:`.grid_kernel._fine` and :func:`.grid_kernel._under_on_pieces`; the
    cell's form and its lowest and highest corner from its four heights, as
    :func:`.grid_kernel.cell_coefficients` computes them)."""
    ny, nx = H.shape
    off = 0.5 if nearest else 0.0
    list_u, list_v, n = _crossing_lists(u0, v0, u1, v1, off, nx - 1.0 - off, off, ny - 1.0 - off, 1.0)
    state = _merge_start(list_u, list_v, index)
    du = u1 - u0
    dv = v1 - v0
    dz = z1 - z0
    share = 0.0
    prev = 0.0
    for p in range(n):
        sa, sb, prev, state = _next_piece(list_u, list_v, index, state, prev)
        ua = min(max(u0 + sa * du, 0.0), nx - 1.0)
        ub = min(max(u0 + sb * du, 0.0), nx - 1.0)
        va = min(max(v0 + sa * dv, 0.0), ny - 1.0)
        vb = min(max(v0 + sb * dv, 0.0), ny - 1.0)
        za = z0 + sa * dz
        zb = z0 + sb * dz
        width = sb - sa
        if nearest:
            h = H[int(np.floor(0.5 * (va + vb) + 0.5)), int(np.floor(0.5 * (ua + ub) + 0.5))]
            share += share_below(0.0, zb - za, za - h) * width
            continue
        i = min(int(0.5 * (ua + ub)), nx - 2)
        j = min(int(0.5 * (va + vb)), ny - 2)
        h00 = H[j, i]
        h10 = H[j, i + 1]
        h01 = H[j + 1, i]
        h11 = H[j + 1, i + 1]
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
def _coarse_levels(buffers, block_sizes, bounds, ranks, sums):
    """The block levels (:func:`.grid_kernel._coarse`, coarsest first) on the segment in
    ``buffers[0, 0]``: each level's length under all along goes to ``sums[level]``, the pieces it
    cannot decide become the next level's inputs. A piece's verdict takes no branch: its length is
    added as 0.0 unless it is under all along, and it is written to the next list in any case,
    which keeps it only if it is handed on. Returns ``(count, list)``: the sub-segments left
    for the cells are ``buffers[list, :count]``; ``count`` is -1 when a list would outgrow
    ``buffers`` (nothing is then complete: the caller grows ``buffers`` and walks the segment again
    from the same ``ranks``)."""
    inputs = 0
    count = 1
    for level in range(block_sizes.shape[0]):
        b = block_sizes[level]
        bound = bounds[level]
        rows, cols, _ = bound.shape
        handed_on = 1 - inputs
        under = 0.0
        handed = 0
        for r in range(count):
            u0, v0, z0 = buffers[inputs, r, _U0], buffers[inputs, r, _V0], buffers[inputs, r, _Z0]
            u1, v1, z1 = buffers[inputs, r, _U1], buffers[inputs, r, _V1], buffers[inputs, r, _Z1]
            sub_length = buffers[inputs, r, _LENGTH]
            cu0, cv0, cu1, cv1 = u0 / b, v0 / b, u1 / b, v1 / b
            index = float(ranks[level])
            list_u, list_v, n = _crossing_lists(cu0, cv0, cu1, cv1, 1.0, cols - 1.0, 1.0, rows - 1.0, 1.0)
            state = _merge_start(list_u, list_v, index)
            ranks[level] += 1
            if handed + n > buffers.shape[1]:
                return -1, 0
            du = u1 - u0
            dv = v1 - v0
            dz = z1 - z0
            prev = 0.0
            for p in range(n):
                sa, sb, prev, state = _next_piece(list_u, list_v, index, state, prev)
                width = sb - sa
                if not width > 0:
                    continue
                mid = 0.5 * (sa + sb)
                mu = int(min(max(cu0 + mid * (cu1 - cu0), 0.0), cols - 1e-9))
                mv = int(min(max(cv0 + mid * (cv1 - cv0), 0.0), rows - 1e-9))
                za = z0 + sa * dz
                zb = z0 + sb * dz
                below = max(za, zb) < bound[mv, mu, 0]
                under += width * sub_length if below else 0.0        # + 0.0 leaves a sum >= 0 as it is
                buffers[handed_on, handed, _U0] = u0 + sa * du       # kept only if the piece is handed on
                buffers[handed_on, handed, _V0] = v0 + sa * dv
                buffers[handed_on, handed, _Z0] = za
                buffers[handed_on, handed, _U1] = u0 + sb * du
                buffers[handed_on, handed, _V1] = v0 + sb * dv
                buffers[handed_on, handed, _Z1] = zb
                buffers[handed_on, handed, _LENGTH] = sub_length * (sb - sa)
                handed += 1 if (min(za, zb) < bound[mv, mu, 1] and not below) else 0
        sums[level] = under
        inputs = handed_on
        count = handed
    return count, inputs


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _clear_of_blocks(bound, u0, v0, u1, v1, z0, z1):
    """Whether the segment ``(u0, v0, z0) → (u1, v1, z1)`` (``u, v`` in blocks of ``bound``'s
    level) is at or above the highest node of every block of its bounding box, widened by
    ``10⁻⁹ + 10⁻¹⁴ (|u0| + |u1|)`` blocks (and so in ``v``), with a margin of ``10⁻¹⁴ (|z0| + |z1|)``
    below its lower end: then every piece the level cuts it into is clear (its block indices, from
    midpoints ``u0 + s (u1 − u0)`` rounded within ``3·2⁻⁵³ (2|u0| + |u1|)``, stay in the box, and
    its altitudes, rounded, above that margin) and it adds nothing to any level. False as
    well for a box of more than :data:`CLEAR_BOX_BLOCKS` blocks (the test would cost more than it
    saves)."""
    rows, cols, _ = bound.shape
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
            if not z >= bound[j, i, 1]:
                return False
    return True


@njit(cache=True, nogil=True, error_model="numpy")
def _with_room(buffers):
    """``buffers`` (two lists of sub-segments, ``(2, capacity, 7)``) with twice the capacity."""
    grown = np.empty((2, 2 * buffers.shape[1], buffers.shape[2]))
    grown[:, :buffers.shape[1]] = buffers
    return grown


@njit(cache=True, nogil=True, error_model="numpy")
def under_lengths(A, B, z_shift, H, nearest, top_height, origin_x, origin_y, cell_x, cell_y, block_sizes, bounds):
    """Exact length of each segment ``A[k] → B[k]`` (``(k, 3)``, map coordinates, altitudes raised
    by ``z_shift`` when it is not 0) strictly below the grid terrain ``H``: NaN for a segment with a
    non-finite coordinate. ``top_height``: the highest node; ``bounds[L][J, I] = (lowest, highest)``
    node of the blocks of ``block_sizes[L]`` cells (:func:`.grid_kernel.walk_bounds`: the block
    minima and maxima side by side, one memory access for both), coarsest first (``block_sizes``
    may be empty; ``bounds`` then holds one unused array).

    The same lengths, bit for bit, as :func:`.grid_kernel.segment_under_length` with the same
    blocks (module docstring)."""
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
            if _clear_of_blocks(bounds[0], u0 / b, v0 / b, u1 / b, v1 / b, az, bz):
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
            count, inputs = _coarse_levels(buffers, block_sizes, bounds, ranks, sums)
            if count >= 0:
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
