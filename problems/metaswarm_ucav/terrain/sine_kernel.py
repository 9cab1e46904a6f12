"""The certified ``L_under`` of Eq. (11) on the terrain of Eq. (1), compiled: one pass per segment.

:meth:`.SineTerrain.under_length` calls :func:`under_lengths` when the error bound of ``L_under``
is not asked for (the search's totals-only path, :meth:`.CostModel.total`). It computes what
:meth:`.Terrain.under_length` computes (U12: samples every ``L/ceil(L/step)``, pieces with an
end below the terrain counted by linear interpolation, the others certified by ``√g0 + √g1 >=
√c`` or split in four until certified, below, or able to dip by at most the tolerance), from
double-precision clearances only: the general numpy method classifies samples in single
precision and recomputes the uncertain ones, which gives the same verdicts and lengths (see
``docs/ucav.md``, Performance). The end of a crossing piece whose fast float64 clearance has a
sure sign gives that value to the piece's share (:func:`.sine_fast.crossing_end`; the general
method takes the same through :meth:`.SineTerrain.crossing_clearance`). One loop over the
samples of each segment replaces some 150 numpy calls per evaluation, which is what the fixed
cost of a call was made of.

The coarse-to-fine form of the pass, which gives the same lengths bit for bit, is
:mod:`.sine_coarse`.

Compiled with numba on first use and cached on disk (``cache=True``): the first call in a fresh
environment compiles for a few seconds; later processes load the cached machine code.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .sine_fast import crossing_end, fast_clearance

#: Parts a piece is split into when it cannot be certified (as in :func:`.certified._refine`).
_PARTS = 4
#: Initial room for pending pieces of a refinement (each level adds at most ``_PARTS − 1``; grows).
_STACK = 64


@njit(cache=True, nogil=True)
def segment_pieces(D, L, step):
    """The base pieces of U12 of segments with vectors ``D (k, 3)`` and lengths ``L (k,)``:
    ``(steps (k, 3), counts (k,), pieces (k,))``, ``counts[j] = max(1, ceil(L_j / step))``
    pieces of length ``L_j / counts[j]`` each, as :meth:`.Terrain.under_length` forms them."""
    k = D.shape[0]
    steps = np.empty((k, 3))
    counts = np.empty(k, dtype=np.int64)
    pieces = np.empty(k)
    for j in range(k):
        c = max(1.0, math.ceil(L[j] / step))
        steps[j, 0], steps[j, 1], steps[j, 2] = D[j, 0] / c, D[j, 1] / c, D[j, 2] / c
        counts[j] = int(c)
        pieces[j] = L[j] / c
    return steps, counts, pieces


@njit(cache=True, nogil=True)
def first_unsampled(L, step, limit):
    """The first segment whose length ``L[j]`` exceeds ``limit·step`` (more than ``limit`` samples
    at ``step``) or is not finite (NaN fails the comparison), or −1: checked before
    :func:`segment_pieces` turns the lengths into sample counts (one pass the compiler vectorises,
    then a search only if something failed)."""
    longest = limit * step
    good = 0
    for j in range(L.shape[0]):
        good += L[j] <= longest
    if good == L.shape[0]:
        return -1
    for j in range(L.shape[0]):
        if not L[j] <= longest:
            return j
    return -1


@njit(cache=True, nogil=True, inline="always")
def _segment32(starts, steps, counts, j, reach):
    """Start and step of segment ``j`` rounded to float32, as the sample points are formed from
    them; ``reach`` raised to its largest ``|start| + |step|·counts`` per coordinate."""
    x0, y0, z0 = np.float32(starts[j, 0]), np.float32(starts[j, 1]), np.float32(starts[j, 2])
    sx, sy, sz = np.float32(steps[j, 0]), np.float32(steps[j, 1]), np.float32(steps[j, 2])
    fc = np.float32(counts[j])
    reach[0] = max(reach[0], abs(x0) + abs(sx) * fc)
    reach[1] = max(reach[1], abs(y0) + abs(sy) * fc)
    reach[2] = max(reach[2], abs(z0) + abs(sz) * fc)
    return x0, y0, z0, sx, sy, sz


@njit(cache=True, nogil=True)
def sample_points32(starts, steps, counts):
    """Sample points ``starts[j] + i·steps[j]``, ``i = 0 … counts[j]``, segment after segment,
    formed in single precision as :func:`.sine.fast_error_bound` assumes (``start``, ``step``
    and ``i`` rounded to float32, then one product and one sum, each rounded): ``x, y, z``
    float32 arrays, and the largest ``|start| + |step|·counts`` per coordinate (``inf`` if it
    overflows float32)."""
    total = 0
    for j in range(counts.shape[0]):
        total += counts[j] + 1
    reach = np.zeros(3, dtype=np.float32)
    x = np.empty(total, dtype=np.float32)
    y = np.empty(total, dtype=np.float32)
    z = np.empty(total, dtype=np.float32)
    o = 0
    for j in range(starts.shape[0]):
        x0, y0, z0, sx, sy, sz = _segment32(starts, steps, counts, j, reach)
        for i in range(counts[j] + 1):
            fi = np.float32(i)
            x[o] = sx * fi + x0
            y[o] = sy * fi + y0
            z[o] = sz * fi + z0
            o += 1
    return x, y, z, reach


@njit(cache=True, nogil=True)
def _clearance(x, y, z, a, b, tolerance):
    """``z − height(x, y)`` of Eq. (1), the same operations in the same order as
    :func:`.sine.height`; a clearance in ``[−tolerance, 0)`` counts as 0 (U12, U13)."""
    r = math.hypot(x, y)
    h = math.cos(a * r)
    h += math.sin(x * 0.2 + 1)
    h += math.sin(y * 0.2)
    h += math.sin(b * r)
    g = z - h
    if g < 0.0 and g >= -tolerance:
        g = 0.0
    return g


@njit(cache=True, nogil=True)
def _share(g0, g1):
    """Fraction of a piece where the chord between ``g0`` and ``g1`` (one negative) is negative."""
    return (max(-g0, 0.0) + max(-g1, 0.0)) / (abs(g0) + abs(g1))


@njit(cache=True, nogil=True, inline="always")
def _crossing_end(e, fast64, margin, known, exact, excluded, x, y, z, a, b, tolerance):
    """The clearance an end of a crossing piece takes in its share: its fast value
    (:func:`.sine_fast.crossing_end`; ``e`` itself when ``fast64``, else computed at the point)
    where it may stand in, else the exact one (``exact`` if ``known``), clamped at an excluded end.

    Where ``fast64``, ``margin`` (the batch's bound plus the tolerance) is at least the point's
    ``point_gap + tolerance`` (both bounds grow with the coordinates, and the batch's covers
    every point of it), so ``|e| > margin`` settles the rule without the point's own bound."""
    if fast64 and abs(e) > margin:
        return 0.0 if excluded and e < 0.0 else e
    v = crossing_end(e if fast64 else fast_clearance(x, y, z, a, b), x, y, z, a, b, tolerance, excluded)
    if not math.isnan(v):
        return v
    if not known:
        exact = _clearance(x, y, z, a, b, tolerance)
    return max(exact, 0.0) if excluded else exact


@njit(cache=True, nogil=True, inline="always")
def _pieces(x0, y0, z0, sx, sy, sz, n, piece, root_dip, lo, hi, fast, fast64, base, exclude_start, exclude_end,
            margin, tolerance, a, b, crossing, n_levels, levels, stack, children):
    """The pieces ``[i, i + 1]``, ``i = lo … hi − 1``, of one segment of ``n`` pieces (samples
    ``(x0, y0, z0) + i·(sx, sy, sz)``), left to right, the loop of :func:`under_lengths` (which runs it over
    every piece) and of :func:`.sine_coarse.under_lengths` (over the undecided ones);
    ``fast[base + i − lo]`` is the fast clearance of sample ``i`` within ``margin − tolerance``,
    :func:`.sine_fast.fast_clearance` itself where ``fast64``. Adds to ``crossing`` (the shares
    of the pieces with one end below) and to ``levels`` (per refinement level), in this order;
    returns ``(pieces with both ends below, crossing, n_levels, levels, stack)`` (``levels`` and
    ``stack`` grown if they had to)."""
    n_both = 0                                        # pieces with both ends below
    # sample i: fast value e1, exact value x1 (computed when needed: known1), sure sign
    e1 = fast[base]
    known1 = False
    x1 = 0.0
    excl1 = (lo == 0) and exclude_start
    for i in range(lo, hi):
        e0, known0, x0v, excl0 = e1, known1, x1, excl1
        e1 = fast[base + i - lo + 1]
        known1 = False
        excl1 = (i == n - 1) and exclude_end
        # signs: sure from the fast value, else from the exact one
        if excl0 or e0 > margin:
            neg0 = False
        elif e0 < -margin:
            neg0 = True
        else:
            if not known0:
                x0v = _clearance(x0 + i * sx, y0 + i * sy, z0 + i * sz, a, b, tolerance)
                known0 = True
            neg0 = x0v < 0.0
        if excl1 or e1 > margin:
            neg1 = False
        elif e1 < -margin:
            neg1 = True
        else:
            s = i + 1.0
            x1 = _clearance(x0 + s * sx, y0 + s * sy, z0 + s * sz, a, b, tolerance)
            if excl1:
                x1 = max(x1, 0.0)
            known1 = True
            neg1 = x1 < 0.0
        if neg0 and neg1:
            n_both += 1
            continue
        if not (neg0 or neg1):
            # lower bounds of the clearances the certificate below would use (an excluded end's is >= 0)
            lb0 = max(e0 - margin, 0.0) if excl0 else e0 - margin
            lb1 = max(e1 - margin, 0.0) if excl1 else e1 - margin
            if lb0 >= 0.0 and lb1 >= 0.0 and math.sqrt(lb0) + math.sqrt(lb1) >= root_dip:
                continue                            # certified clear from the fast values
        if neg0 or neg1:
            # one end below: the share from the ends' fast values where they may stand in (U12)
            g0 = _crossing_end(e0, fast64, margin, known0, x0v, excl0, x0 + i * sx, y0 + i * sy, z0 + i * sz, a, b,
                               tolerance)
            s = i + 1.0
            g1 = _crossing_end(e1, fast64, margin, known1, x1, excl1, x0 + s * sx, y0 + s * sy, z0 + s * sz, a, b,
                               tolerance)
            crossing += _share(g0, g1) * piece
            continue
        if not known0:
            x0v = _clearance(x0 + i * sx, y0 + i * sy, z0 + i * sz, a, b, tolerance)
            if excl0:
                x0v = max(x0v, 0.0)
        if not known1:
            s = i + 1.0
            x1 = _clearance(x0 + s * sx, y0 + s * sy, z0 + s * sz, a, b, tolerance)
            if excl1:
                x1 = max(x1, 0.0)
            known1 = True
        g0, g1 = x0v, x1
        if math.sqrt(g0) + math.sqrt(g1) >= root_dip:
            continue                                # certified clear
        # refine [i, i + 1] depth first, children left to right (so each level's shares are
        # summed in the order of the level-by-level general method: the same floating-point sums)
        stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3], stack[0, 4] = float(i), 1.0, g0, g1, 0.0
        top = 1
        while top:
            top -= 1
            pa, w, p0, p1, d = stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3], int(stack[top, 4])
            rc = root_dip * w
            if math.sqrt(p0) + math.sqrt(p1) >= rc or rc * rc <= 4 * tolerance:
                continue                            # certified, or touching at most
            w /= _PARTS
            d += 1
            if d >= levels.shape[0]:
                levels = np.concatenate((levels, np.zeros(levels.shape[0])))
            if top + _PARTS > stack.shape[0]:
                bigger = np.empty((2 * stack.shape[0], 5))
                bigger[:top] = stack[:top]
                stack = bigger
            n_levels = max(n_levels, d + 1)
            prev = p0
            pushed = 0
            for q in range(1, _PARTS + 1):
                if q < _PARTS:
                    t = pa + w * q
                    cur = _clearance(x0 + t * sx, y0 + t * sy, z0 + t * sz, a, b, tolerance)
                else:
                    cur = p1
                if prev < 0.0 or cur < 0.0:
                    levels[d] += _share(prev, cur) * (w * piece)
                else:
                    children[pushed, 0], children[pushed, 1], children[pushed, 2] = pa + w * (q - 1), prev, cur
                    pushed += 1
                prev = cur
            for c in range(pushed - 1, -1, -1):
                stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3], stack[top, 4] = (
                    children[c, 0], w, children[c, 1], children[c, 2], float(d))
                top += 1
    return n_both, crossing, n_levels, levels, stack


@njit(cache=True, nogil=True)
def under_lengths(starts, steps, counts, pieces, fast, error, exclude_start, exclude_end, tolerance, curvature, a, b):
    """Certified length below the terrain of each segment ``j`` of a batch (U12, Eq. 11).

    Segment ``j`` has samples ``starts[j] + i·steps[j]``, ``i = 0 … counts[j]``, pieces of
    length ``pieces[j]``; ``fast`` holds an approximate clearance of every sample, segment after
    segment, within ``error`` of the exact one (:meth:`.SineTerrain.sample_clearance`);
    ``exclude_start[j]`` / ``exclude_end[j]`` exclude that end (clearance counted ``>= 0``);
    ``curvature`` is the bound ``H`` of U12, ``a`` and ``b`` those of Eq. (1).

    ``fast`` only decides what it decides surely (a sample more than ``error + tolerance``
    from the surface; a piece certified by the lower bounds ``fast − error − tolerance``); every
    other decision and every length comes from exact clearances, but for the crossing pieces'
    ends of sure sign, which take :func:`.sine_fast.fast_clearance` computed at the point
    (:func:`_crossing_end`), so the result does not depend on ``error``. This is the plain pass over every piece;
    :func:`.sine_coarse.under_lengths` gives the same bits after skipping the pieces a
    coarse bound decides, with the same loop (:func:`_pieces`).
    """
    k = starts.shape[0]
    out = np.zeros(k)
    stack = np.empty((_STACK, 5))                     # pending pieces: start, width, g0, g1, level
    children = np.empty((_PARTS, 3))
    levels = np.zeros(64)                             # per refinement level, the length found below
    margin = error + tolerance
    first = 0
    for j in range(k):
        x0, y0, z0 = starts[j, 0], starts[j, 1], starts[j, 2]
        sx, sy, sz = steps[j, 0], steps[j, 1], steps[j, 2]
        n = counts[j]
        piece = pieces[j]
        root_dip = math.sqrt((0.5 * curvature) * (sx * sx + sy * sy))
        levels[:] = 0.0
        n_both, crossing, n_levels, levels, stack = _pieces(
            x0, y0, z0, sx, sy, sz, n, piece, root_dip, 0, n, fast, False, first, exclude_start[j], exclude_end[j], margin,
            tolerance, a, b, 0.0, 1, levels, stack, children)
        refined = 0.0
        for d in range(1, n_levels):
            refined += levels[d]
        out[j] = (n_both * piece + crossing) + refined
        first += n + 1
    return out
