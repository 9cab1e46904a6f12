"""The exact length of straight segments under a gridded terrain, vectorised over all segments.

This is the method and its numpy formulation, kept as the reference: :class:`.grid.ElevationGrid`
computes the same lengths, bit for bit, by the compiled walk of :mod:`.grid_walk`, one segment at
a time (``ElevationGrid.reference_under_length`` calls :func:`segment_under_length`).

**Exact length under the terrain.** On a straight segment ``A + s·(B − A)``, ``s ∈ [0, 1]``, both
local cell coordinates are linear in ``s`` and the altitude is linear in ``s``, so inside one
cell the clearance ``g(s) = z(s) − h(s)`` is a polynomial of degree two (bilinear: the ``f_x f_y``
term; nearest: degree one). :func:`segment_under_length` splits every segment where it crosses
a grid line (bilinear: the node lines; nearest: the half-way lines), solves ``g = 0`` on every
piece, and adds up the parts with ``g < 0``: the result is exact up to rounding, with no
sampling. It is vectorised over all segments of all paths at once: the crossings of every
segment are generated in flat arrays, each list already in order along its segment, and the
two lists (``x`` lines, ``y`` lines) merged by rank (no sort, no Python loop over segments,
pieces or paths).

Two shortcuts, both exact, keep it fast. Coarse passes first decide whole stretches: the grid
is cut into blocks of ``b × b`` cells (``b`` in :data:`LEVELS`, coarsest first), and a segment is
split at the block lines; a piece at or above its block's highest node is clear, one below its
block's lowest node is under all along (a bilinear or nearest surface takes its extremes over a
cell at its nodes), and only the others go on to the next, finer pass. Then, per cell piece, one
above the highest corner of its cell is clear and one below the lowest corner is under all
along; only the others need the roots.

Every function here works on the height array ``H[row = y, col = x]`` in grid coordinates
(column ``u``, row ``v``; node ``H[j, i]`` at ``(i, j)``); :class:`.grid.ElevationGrid` maps map
coordinates to them.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

Interpolation = Literal["bilinear", "nearest"]

#: Block sizes (in cells) of the coarse passes of :func:`segment_under_length`, coarsest first.
LEVELS = (16, 4)
BLOCK = LEVELS[0]


def grid_height(H: np.ndarray, u, v, interpolation: Interpolation = "bilinear") -> np.ndarray:
    """Height at grid coordinates ``(u, v)`` (column, row; node ``H[j, i]`` at ``(i, j)``), clamped to the grid."""
    ny, nx = H.shape
    bad = np.isnan(u) | np.isnan(v)
    u = np.clip(np.where(bad, 0.0, u), 0.0, nx - 1.0)
    v = np.clip(np.where(bad, 0.0, v), 0.0, ny - 1.0)
    if interpolation == "nearest":
        h = H[np.floor(v + 0.5).astype(np.intp), np.floor(u + 0.5).astype(np.intp)]
    else:
        i = np.minimum(np.floor(u).astype(np.intp), nx - 2)
        j = np.minimum(np.floor(v).astype(np.intp), ny - 2)
        fx, fy = u - i, v - j
        h00, h10, h01, h11 = H[j, i], H[j, i + 1], H[j + 1, i], H[j + 1, i + 1]
        h = h00 + (h10 - h00) * fx + (h01 - h00) * fy + (h00 - h10 - h01 + h11) * fx * fy
    return np.where(bad, np.nan, h) if bad.any() else h


def _block_max(H: np.ndarray, b: int) -> np.ndarray:
    """``M[J, I]`` = max of ``H`` over nodes ``[J·b, (J+1)·b] × [I·b, (I+1)·b]`` (blocks share their edge nodes)."""
    ny, nx = H.shape
    by, bx = -(-(ny - 1) // b), -(-(nx - 1) // b)
    P = np.full((by * b + 1, bx * b + 1), -np.inf)
    P[:ny, :nx] = H
    rows = np.maximum(P[:-1].reshape(by, b, -1).max(axis=1), P[b::b])        # (by, bx·b + 1)
    return np.maximum(rows[:, :-1].reshape(by, bx, b).max(axis=2), rows[:, b::b])


def _crossings(u0, u1, first_line: float, last_line: float, step: float, ends: bool = False):
    """For every segment ``k`` with coordinate ``u0[k] → u1[k]``, the parameters ``s ∈ [0, 1]``
    where it crosses the lines ``first_line, first_line + step, … ≤ last_line``; with ``ends``,
    also ``s = 0`` and ``s = 1`` of every segment.

    Returns ``(segment index, s)`` flat arrays, segment after segment, each in increasing ``s``.
    """
    du = u1 - u0
    lo = np.minimum(u0, u1)
    hi = np.maximum(u0, u1)
    a = np.maximum(np.ceil((lo - first_line) / step), 0.0)
    b = np.minimum(np.floor((hi - first_line) / step), np.floor((last_line - first_line) / step + 1e-9))
    count = np.where(du != 0, np.maximum(b - a + 1, 0.0), 0.0).astype(np.intp)
    extra = 2 if ends else 0
    reps = count + extra
    total = int(reps.sum())
    seg = np.repeat(np.arange(u0.shape[0]), reps)
    if total == 0:
        return seg, np.zeros(0)
    offset = np.arange(total) - np.repeat(np.cumsum(reps) - reps, reps) - (1 if ends else 0)
    # lines in the direction of travel, so that s increases along each segment
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(du[seg] > 0, a[seg] + offset, b[seg] - offset)
        s = (first_line + k * step - u0[seg]) / du[seg]
    if ends:
        s[offset < 0] = 0.0
        s[offset >= count[seg]] = 1.0
    return seg, s


def _pieces(u0, v0, u1, v1, lines_u, lines_v):
    """Split every segment at its crossings of the grid lines. ``lines_* = (first, last, step)``.

    Returns ``(segment, s_start, s_end)`` of every piece (pieces of a segment in order). The two
    sorted lists of crossings (``u`` lines with the segment ends, ``v`` lines) are merged by
    rank on the key ``segment + s/2``, without a sort.
    """
    su, tu = _crossings(u0, u1, *lines_u, ends=True)
    sv, tv = _crossings(v0, v1, *lines_v)
    if sv.size:
        ku, kv = su + 0.5 * tu, sv + 0.5 * tv
        pos_u = np.arange(su.size) + np.searchsorted(kv, ku, side="left")
        pos_v = np.arange(sv.size) + np.searchsorted(ku, kv, side="right")
        seg = np.empty(su.size + sv.size, dtype=np.intp)
        s = np.empty(seg.size)
        seg[pos_u], seg[pos_v] = su, sv
        s[pos_u], s[pos_v] = tu, tv
    else:
        seg, s = su, tu
    keep = seg[:-1] == seg[1:]
    sa, sb = s[:-1][keep], s[1:][keep]
    return seg[:-1][keep], sa, np.maximum(sb, sa)


def _negative_measure(c2, c1, c0) -> np.ndarray:
    """Measure of ``{s ∈ [0, 1] : c2 s² + c1 s + c0 < 0}`` for arrays of coefficients: the roots in
    ``[0, 1]`` cut it into at most three intervals, each of one sign, tested at its middle."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = c1 * c1 - 4.0 * c2 * c0
        real = disc >= 0
        root = np.sqrt(np.where(real, disc, 0.0))
        q = -0.5 * (c1 + np.copysign(root, c1))
        r1 = np.where(c2 != 0, q / c2, np.where(c1 != 0, -c0 / c1, 0.0))
        r2 = np.where(q != 0, c0 / q, r1)
    r1 = np.where(real & np.isfinite(r1), np.clip(r1, 0.0, 1.0), 0.0)
    r2 = np.where(real & np.isfinite(r2), np.clip(r2, 0.0, 1.0), 0.0)
    lo, hi = np.minimum(r1, r2), np.maximum(r1, r2)
    out = np.zeros_like(c0)
    for a, b in ((0.0, lo), (lo, hi), (hi, 1.0)):
        m = 0.5 * (a + b)
        out += np.where((c2 * m + c1) * m + c0 < 0, b - a, 0.0)
    return out


def cell_coefficients(H: np.ndarray) -> np.ndarray:
    """Per cell ``(j, i)`` (flat index ``j·(n_x − 1) + i``) the bilinear form ``h00, h10 − h00,
    h01 − h00, h00 − h10 − h01 + h11`` and the cell's lowest and highest corner, shape ``(cells, 6)``."""
    h00, h10, h01, h11 = H[:-1, :-1], H[:-1, 1:], H[1:, :-1], H[1:, 1:]
    low = np.minimum(np.minimum(h00, h10), np.minimum(h01, h11))
    high = np.maximum(np.maximum(h00, h10), np.maximum(h01, h11))
    return np.stack([h00, h10 - h00, h01 - h00, h00 - h10 - h01 + h11, low, high], axis=-1).reshape(-1, 6)


def _under_on_pieces(H, C, u0, v0, z0, u1, v1, z1, seg, sa, sb, interpolation):
    """Parameter measure (share of ``s``) of every piece below the terrain ``H`` (grid coordinates);
    ``C`` = :func:`cell_coefficients` of ``H``. Bilinear: a piece above its cell's highest corner
    is clear and one below its lowest corner is under all along (a bilinear surface takes its
    extremes over a cell at the corners); only the others need the roots."""
    ny, nx = H.shape
    du, dv, dz = (u1 - u0)[seg], (v1 - v0)[seg], (z1 - z0)[seg]
    bu, bv, bz = u0[seg], v0[seg], z0[seg]
    ua = np.clip(bu + sa * du, 0.0, nx - 1.0)
    ub = np.clip(bu + sb * du, 0.0, nx - 1.0)
    va = np.clip(bv + sa * dv, 0.0, ny - 1.0)
    vb = np.clip(bv + sb * dv, 0.0, ny - 1.0)
    za = bz + sa * dz
    zb = bz + sb * dz
    width = sb - sa
    if interpolation == "nearest":
        h = H[np.floor(0.5 * (va + vb) + 0.5).astype(np.intp), np.floor(0.5 * (ua + ub) + 0.5).astype(np.intp)]
        return _negative_measure(np.zeros_like(za), zb - za, za - h) * width
    i = np.minimum((0.5 * (ua + ub)).astype(np.intp), nx - 2)
    j = np.minimum((0.5 * (va + vb)).astype(np.intp), ny - 2)
    cell = j * (nx - 1) + i
    low, high = C[cell, 4], C[cell, 5]
    z_lo, z_hi = np.minimum(za, zb), np.maximum(za, zb)
    out = np.where(z_hi < low, width, 0.0)                 # under all along
    mixed = np.flatnonzero((z_lo < high) & (z_hi >= low))
    if mixed.size:
        h00, ex, ey, kk = C[cell[mixed], :4].T
        i, j = i[mixed], j[mixed]
        px, qx = ua[mixed] - i, ub[mixed] - ua[mixed]      # f_x = px + qx·σ, σ ∈ [0, 1] along the piece
        py, qy = va[mixed] - j, vb[mixed] - va[mixed]
        a_, b_ = za[mixed], zb[mixed]
        c2 = -kk * qx * qy
        c1 = (b_ - a_) - (ex * qx + ey * qy + kk * (px * qy + py * qx))
        c0 = a_ - (h00 + ex * px + ey * py + kk * px * py)
        out[mixed] = _negative_measure(c2, c1, c0) * width[mixed]
    return out


def block_bounds(H: np.ndarray, levels=LEVELS) -> tuple[tuple[int, np.ndarray, np.ndarray], ...]:
    """Per level ``b`` of :data:`LEVELS`: ``(b, block maxima, block minima)`` of ``H`` (:func:`_block_max`)."""
    return tuple((b, _block_max(H, b), -_block_max(-H, b)) for b in levels)


def walk_bounds(blocks) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The :func:`block_bounds` ``blocks`` as the compiled walk (:func:`.grid_walk.under_lengths`)
    reads them: the block sizes; one flat table of every level's block minima and maxima, side by
    side (``bounds[2 p]``, ``bounds[2 p + 1]`` for block ``p``, one memory access for both), the
    levels one after the other, each row by row; and per level ``(first block, rows, columns)``."""
    sizes = np.array([b for b, _, _ in blocks], dtype=np.int64)
    shapes = np.zeros((len(blocks), 3), dtype=np.int64)
    pairs = [np.zeros((1, 2))]                              # one unused pair when there are no levels
    first = 0
    for level, (_, top, bottom) in enumerate(blocks):
        shapes[level] = (first, *top.shape)
        pairs.append(np.stack([bottom, top], axis=-1).reshape(-1, 2))
        first += top.size
    bounds = np.concatenate(pairs[1:] if blocks else pairs).reshape(-1)
    return sizes, np.ascontiguousarray(bounds), shapes


def _coarse(level, seg, u0, v0, z0, u1, v1, z1, length, out):
    """One coarse pass: split the (sub-)segments at the block lines of ``level = (b, top, bottom)``;
    a piece at or above its block's maximum is clear, one below its block's minimum is under all
    along (added to ``out[seg]``); the others are returned as sub-segments for the next pass."""
    b, top, bottom = level
    by, bx = top.shape
    cu0, cv0, cu1, cv1 = u0 / b, v0 / b, u1 / b, v1 / b
    k, sa, sb = _pieces(cu0, cv0, cu1, cv1, (1.0, bx - 1.0, 1.0), (1.0, by - 1.0, 1.0))
    mid = 0.5 * (sa + sb)
    mu = np.clip(cu0[k] + mid * (cu1 - cu0)[k], 0.0, bx - 1e-9).astype(np.intp)
    mv = np.clip(cv0[k] + mid * (cv1 - cv0)[k], 0.0, by - 1e-9).astype(np.intp)
    dz = (z1 - z0)[k]
    za = z0[k] + sa * dz
    zb = z0[k] + sb * dz
    z_lo, z_hi = np.minimum(za, zb), np.maximum(za, zb)
    width = sb - sa
    under = (z_hi < bottom[mv, mu]) & (width > 0)
    if under.any():
        out += np.bincount(seg[k[under]], weights=width[under] * length[k[under]], minlength=out.shape[0])
    low = (z_lo < top[mv, mu]) & ~under & (width > 0)
    k, sa, sb = k[low], sa[low], sb[low]
    du, dv, dz = (u1 - u0)[k], (v1 - v0)[k], (z1 - z0)[k]
    return (seg[k], u0[k] + sa * du, v0[k] + sa * dv, z0[k] + sa * dz, u0[k] + sb * du, v0[k] + sb * dv,
            z0[k] + sb * dz, length[k] * (sb - sa))


def segment_under_length(H, origin, cell_size, A, B, interpolation: Interpolation = "bilinear",
                         blocks=None, coefficients: np.ndarray | None = None) -> np.ndarray:
    """Exact length of each segment ``A[k] → B[k]`` (``(k, 3)``) strictly below the grid terrain ``H``
    (module docstring). ``blocks``: :func:`block_bounds` of ``H``, for the coarse passes (none if
    not given); ``coefficients``: :func:`cell_coefficients` of ``H`` (computed when not given)."""
    if coefficients is None and interpolation == "bilinear":
        coefficients = cell_coefficients(H)
    k = A.shape[0]
    out = np.zeros(k)
    if k == 0:
        return out
    D = B - A
    scale = np.abs(D).max(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        L = scale * np.sqrt(np.square(np.where(scale[:, None] > 0, D / scale[:, None], 0.0)).sum(axis=1))  # no overflow
    finite = np.isfinite(A).all(axis=1) & np.isfinite(B).all(axis=1)
    if not finite.all():                          # NaN or infinite coordinates: NaN length
        out[finite] = segment_under_length(H, origin, cell_size, A[finite], B[finite], interpolation, blocks, coefficients)
        out[~finite] = np.nan
        return out
    cx, cy = cell_size
    u0, v0 = (A[:, 0] - origin[0]) / cx, (A[:, 1] - origin[1]) / cy
    u1, v1 = (B[:, 0] - origin[0]) / cx, (B[:, 1] - origin[1]) / cy
    z0, z1 = A[:, 2], B[:, 2]
    idx = np.flatnonzero(np.minimum(z0, z1) < H.max())
    sub = (idx, u0[idx], v0[idx], z0[idx], u1[idx], v1[idx], z1[idx], L[idx])
    for level in blocks or ():
        if sub[0].size == 0:
            return out
        sub = _coarse(level, *sub, out)
    seg, su0, sv0, sz0, su1, sv1, sz1, length = sub
    if seg.size:
        share = _fine(H, coefficients, su0, sv0, sz0, su1, sv1, sz1, interpolation)
        out += np.bincount(seg, weights=share * length, minlength=k)
    return out


def _fine(H, C, u0, v0, z0, u1, v1, z1, interpolation) -> np.ndarray:
    """Share of each (sub-)segment's parameter range below the terrain, cell by cell."""
    ny, nx = H.shape
    off = 0.5 if interpolation == "nearest" else 0.0
    lines_u = (off, nx - 1.0 - off, 1.0)
    lines_v = (off, ny - 1.0 - off, 1.0)
    seg, sa, sb = _pieces(u0, v0, u1, v1, lines_u, lines_v)
    part = _under_on_pieces(H, C, u0, v0, z0, u1, v1, z1, seg, sa, sb, interpolation)
    return np.bincount(seg, weights=part, minlength=u0.shape[0])
