"""The certified clearance of U12: the default :meth:`.Terrain.under_length`, for any terrain with a curvature bound.

:func:`certified_under_length` proves each piece of a segment clear of the terrain or finds a
point below it; it asks the terrain only for :meth:`~.Terrain.clearance`,
:meth:`~.Terrain.sample_clearance`, :attr:`~.Terrain.curvature_bound`,
:meth:`~.Terrain.segment_curvature_bounds` and :meth:`~.Terrain.crossing_clearance`. The
compiled single pass of the terrain of Eq. (1) (:mod:`.sine_kernel`, and its coarse-to-fine form
:mod:`.sine_coarse`) runs the same algorithm and gives the same lengths and verdicts.

Certified clearance (U12, proof in ``docs/ucav.md``). Each segment of length ``L`` is
split into ``ceil(L / step)`` equal pieces. Along the straight path the clearance
``g = z − height`` has second derivative ``<= H·|u_xy|²`` (``H`` the
:attr:`curvature_bound`, ``u_xy`` the horizontal part of the unit direction), so on a
piece of horizontal length ``h``, ``g(t) >= (1 − t)·g0 + t·g1 − c·t·(1 − t)`` for ``t ∈
[0, 1]`` with ``c = H·h²/2``. A piece whose ends are on or above the terrain and whose
lower bound stays ``>= 0`` (``√g0 + √g1 >= √c``) is certified clear; one whose lower bound dips below 0
is split in four and the parts are checked again, until each part is certified, has an
end below the terrain, or can dip by at most ``tolerance`` (``c/4 <= tolerance``: counts
as touching). A piece with an end below contributes, as in plain sampling, the part of
its length where the linear interpolation of ``g`` is negative, from the end values
:meth:`~.Terrain.crossing_clearance` gives (the exact clearances by default); a clearance in
``[−tolerance, 0)`` counts as 0. So ``L_under > 0`` if and only if a point of the segment
was found more than ``tolerance`` below the terrain, and ``L_under = 0`` certifies that
no point dips deeper than ``tolerance``, whatever ``step``.

The error bound encloses the exact length of ``{g < 0}``: per piece with an end below,
the distance of the estimate to the lengths where the lower bound and the upper bound
(from ``H⁺_j``) are negative, and how far approximate end values can move its share; per
touching piece its length.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from metaswarm.base.errors import ConfigError

if TYPE_CHECKING:
    from .interface import Terrain


#: Most samples a segment may need at the step of :meth:`Terrain.under_length` (sample indices
#: stay exact in float32, and a segment's samples fit in memory).
MAX_SEGMENT_SAMPLES = 2**24 - 1


def checked_step(step) -> float:
    """``step`` as a float, or :class:`~metaswarm.base.errors.ConfigError` unless it is a finite number > 0."""
    try:
        value = float(step) if not isinstance(step, (str, bytes)) else math.nan
    except (TypeError, ValueError):
        value = math.nan
    if not 0.0 < value < math.inf:                          # (NaN fails this)
        raise ConfigError(f"under_length: step = {step!r} is invalid: must be a finite number > 0")
    return value


def unsampled_message(lengths: np.ndarray, j: int, step: float) -> str:
    """Why segment ``j`` (length ``lengths[j]``) cannot be sampled at ``step``."""
    if not np.isfinite(lengths[j]):
        return (f"under_length: segment {j} has no finite length ({lengths[j]}): its end points must be finite "
                f"numbers less than about 1e150 apart")
    return (f"under_length: segment {j} needs {lengths[j] / step:,.0f} samples at step {step:g}; at most "
            f"{MAX_SEGMENT_SAMPLES:,} are supported: use a larger step")


def check_sampling(lengths: np.ndarray, step: float) -> None:
    """Raise :class:`~metaswarm.base.errors.ConfigError` unless ``step`` is a finite number > 0 and
    every segment length is finite and needs at most :data:`MAX_SEGMENT_SAMPLES` samples at it,
    before anything is sized from them: one sum decides when every length is small enough."""
    step = checked_step(step)
    total = float(np.add.reduce(lengths)) if lengths.size else 0.0
    if total / step <= MAX_SEGMENT_SAMPLES:                 # (NaN or inf fails this)
        return
    bad = np.flatnonzero(~(lengths <= MAX_SEGMENT_SAMPLES * step))
    if bad.size:
        raise ConfigError(unsampled_message(lengths, int(bad[0]), step))


def certified_under_length(terrain: Terrain, starts: np.ndarray, ends: np.ndarray, step: float, *,
                           exclude_start: np.ndarray | None = None, exclude_end: np.ndarray | None = None,
                           tolerance: float = 1e-9, with_error: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """:meth:`.Terrain.under_length` of ``terrain`` by the certified clearance (module docstring):
    per segment ``starts[j] → ends[j]``, the length below the terrain and, with ``with_error``,
    a bound of its error."""
    starts = np.asarray(starts, dtype=float)
    ends = np.asarray(ends, dtype=float)
    k = starts.shape[0]
    D = ends - starts
    L = np.sqrt(np.einsum("kc,kc->k", D, D))
    check_sampling(L, step)
    counts = np.maximum(1.0, np.ceil(L / step))
    steps = D / counts[:, None]
    h2 = np.einsum("kc,kc->k", steps[:, :2], steps[:, :2])
    dip = (0.5 * float(terrain.curvature_bound)) * h2      # c of one base piece, per segment
    n_pieces = counts.astype(np.int64)
    g, error = terrain.sample_clearance(starts, steps, n_pieces)
    first = np.cumsum(n_pieces + 1) - (n_pieces + 1)
    last = first + n_pieces
    layout = _Layout(terrain, starts, steps, first, last, tolerance)

    # Excluded ends count as ``>= 0``: raised to just above ``error + tolerance``, their
    # lower bound ``g − error − tolerance`` is that of the clamped clearance.
    raised = np.nextafter(g.dtype.type(error + tolerance), g.dtype.type(np.inf))
    excluded = [first[exclude_start]] if exclude_start is not None else []
    excluded += [last[exclude_end]] if exclude_end is not None else []
    if excluded:
        idx = np.concatenate(excluded) if len(excluded) > 1 else excluded[0]
        g[idx] = np.maximum(g[idx], raised)
        layout.excluded = np.zeros(g.shape[0], dtype=bool)
        layout.excluded[idx] = True
    # Samples below the terrain: surely so, or (uncertain sign) recomputed exactly, so that
    # which pieces are below does not depend on ``error`` (nor on the rest of the batch).
    # ``near``: samples within the largest dip bound of a base piece above the surface, or
    # of uncertain sign (used again below).
    high, low = 0.25 * float(dip.max(initial=0.0)) + error, -(error + tolerance)
    near = np.flatnonzero(np.abs(g - 0.5 * (high + low)) <= 0.5 * (high - low))
    neg = g < low
    if error > 0 and near.size:
        amb = near[np.abs(g[near]) <= error + tolerance]
        if amb.size:
            neg[amb] = layout.exact(amb, layout.segment(amb)) < 0

    # Pieces with an end surely below: their share, as in plain sampling, from exact values.
    piece = L / counts
    both = np.zeros(g.shape[0], dtype=np.int8)
    np.logical_and(neg[:-1], neg[1:], out=both[:-1].view(bool))
    both[last] = 0                                    # no piece joins two segments
    under = np.add.reduceat(both, first, dtype=np.int64) * piece
    cross = np.flatnonzero(neg[:-1] != neg[1:])
    if cross.size:
        cross_seg = layout.segment(cross)
        inside = cross < last[cross_seg]                # (not a "piece" joining two segments)
        cross, cross_seg = cross[inside], cross_seg[inside]
        shares, share_err = _shares(layout, cross, cross_seg, piece, k)
        under += shares
    dip_high = err = None
    if with_error:
        upper = terrain.segment_curvature_bounds(starts, ends)[1]
        # a vertical segment (h2 = 0) does not dip, whatever the bound (infinite on the cone point)
        dip_high = 0.5 * np.where(h2 > 0, upper, 0.0) * h2
        err = _sampled_error(g, error, layout, neg, last, piece, dip, dip_high)
        if cross.size:
            err += share_err

    # Pieces next to a sample near the surface (within the largest dip bound of a base
    # piece), no end below: certified when ``√g0 + √g1 >= √c`` for lower bounds ``g − error
    # − tolerance`` of their end clearances (docs/ucav.md); the others get exact end
    # clearances and are certified or refined.
    if near.size:
        seg = layout.segment(near)
        left = np.concatenate([near - 1, near])       # pieces ending and starting at a near sample
        seg = np.concatenate([seg, seg])
        with np.errstate(invalid="ignore"):           # (a negative lower bound: NaN, not certified)
            r = np.sqrt(np.concatenate([g.take(left, mode="clip"), g.take(left + 1, mode="clip")]) + low)
            n_left = left.size
            doubt = np.flatnonzero(~(r[:n_left] + r[n_left:] >= np.sqrt(dip[seg])))
        if doubt.size:
            left, seg = left[doubt], seg[doubt]
            ok = (left >= first[seg]) & (left < last[seg])   # (not a "piece" joining two segments)
            left = left[ok]
            left = np.unique(left[~(neg[left] | neg[left + 1])])
            seg = layout.segment(left)
            q = left.size
            ge = layout.exact(np.concatenate([left, left + 1]), np.concatenate([seg, seg]))
            g0, g1 = ge[:q], ge[q:]                   # (>= 0: no end below)
            if left.size:
                extra, extra_err = _refine(layout, dip, dip_high, piece, seg,
                                           (left - first[seg]).astype(float), g0, g1, tolerance, with_error)
                under += extra
                if with_error:
                    err += extra_err
    return under, err


def _shares(layout, idx, seg, piece, k):
    """Per segment, the length below of the base pieces starting at samples ``idx`` (one end
    below), from the clearances :meth:`.Terrain.crossing_clearance` gives at their ends, and a
    bound of its distance from the shares of the exact clearances ``g0, g1``: with the ends moved
    by at most ``gap0, gap1`` and their signs kept, the share ``|g0|/(|g0| + |g1|)`` moves by
    ``|δ0·|g1'| − δ1·|g0'|| / ((|g0'| + |g1'|)(|g0| + |g1|)) <= max(gap0, gap1) / (|g0| + |g1|)``
    (primes: the moved values)."""
    m = idx.size
    ends, ends_seg = np.concatenate([idx, idx + 1]), np.concatenate([seg, seg])
    exact = layout.exact(ends, ends_seg)
    excluded = layout.excluded[ends] if layout.excluded is not None else np.zeros(2 * m, dtype=bool)
    ge, gaps = layout.terrain.crossing_clearance(layout.points(ends, ends_seg), exact, excluded, layout.tolerance)
    g0, g1 = ge[:m], ge[m:]
    with np.errstate(divide="ignore", invalid="ignore"):
        moved = np.minimum(np.maximum(gaps[:m], gaps[m:]) / (np.abs(exact[:m]) + np.abs(exact[m:])), 1.0)
    moved[~(gaps[:m] + gaps[m:] > 0)] = 0.0
    return _share_sum(g0, g1, seg, piece, k), np.bincount(seg, weights=moved * piece[seg], minlength=k)


def _refine(layout, dip, dip_high, piece, seg, a, g0, g1, tolerance, with_error, parts: int = 4):
    """Certify the pieces ``[a, a + w]`` (in units of their segment's base step) whose ends
    have exact clearances ``g0, g1 >= 0``, splitting in ``parts`` the ones that cannot be
    certified yet (U12). Returns the length found below and its error bound, per segment."""
    k = piece.shape[0]
    under = np.zeros(k)
    err = np.zeros(k) if with_error else None
    w = 1.0
    q = np.arange(1, parts, dtype=float)
    root_dip = np.sqrt(dip)
    while seg.size:
        rc = root_dip[seg] * w                          # √c of the pieces
        split = np.sqrt(g0) + np.sqrt(g1) < rc          # not certified clear (docs/ucav.md) ...
        touching = split & (rc * rc <= 4 * tolerance)   # ... but able to dip at most the tolerance
        if touching.any():
            split &= ~touching
            if with_error:
                err += np.bincount(seg[touching], weights=w * piece[seg[touching]], minlength=k)
        if not split.any():
            break
        seg, a, g0, g1 = seg[split], a[split], g0[split], g1[split]
        w /= parts
        s = a[:, None] + w * q                          # new samples, (m, parts − 1)
        inner = layout.exact_at(seg, s)
        G = np.concatenate([g0[:, None], inner, g1[:, None]], axis=1)
        lo, hi = G[:, :-1].ravel(), G[:, 1:].ravel()
        seg = np.repeat(seg, parts)
        a = (a[:, None] + w * np.arange(parts, dtype=float)).ravel()
        below = (lo < 0) | (hi < 0)
        if below.any():
            b0, b1, bs = lo[below], hi[below], seg[below]
            share = (np.maximum(-b0, 0.0) + np.maximum(-b1, 0.0)) / (np.abs(b0) + np.abs(b1))
            length = w * piece[bs]
            under += np.bincount(bs, weights=share * length, minlength=k)
            if with_error:
                bound = _interpolation_error(b0, b1, b0, b1, dip[bs] * (w * w), dip_high[bs] * (w * w))
                err += np.bincount(bs, weights=bound * length, minlength=k)
            keep = ~below
            seg, a, g0, g1 = seg[keep], a[keep], lo[keep], hi[keep]
        else:
            g0, g1 = lo, hi
    return under, err


def _sampled_error(g, error, layout, neg, last, piece, dip, dip_high):
    """Error bound of the base pieces with an end below the terrain (see :meth:`under_length`),
    from exact clearances at their ends. A piece whose upper bound stays below 0 (both ends
    deeper than ``error + c⁺/4``) is under all along: no error, skipped."""
    k = piece.shape[0]
    idx = np.flatnonzero(neg[:-1] | neg[1:])
    if idx.size:
        seg = layout.segment(idx)
        margin = error + 0.25 * dip_high[seg]
        keep = (idx < last[seg]) & ~((g[idx] < -margin) & (g[idx + 1] < -margin))
        idx, seg = idx[keep], seg[keep]
    if not idx.size:
        return np.zeros(k)
    m = idx.size
    ge = layout.exact(np.concatenate([idx, idx + 1]), np.concatenate([seg, seg]))
    bound = _interpolation_error(ge[:m], ge[m:], ge[:m], ge[m:], dip[seg], dip_high[seg])
    return np.bincount(seg, weights=bound * piece[seg], minlength=k)


class _Layout:
    """Samples ``starts[j] + i·steps[j]``, ``i = 0 … last[j] − first[j]``, of a batch of
    segments, listed segment after segment from ``first[j]``; exact clearances at any of them,
    excluded ends clamped to ``>= 0``."""

    def __init__(self, terrain: Terrain, starts, steps, first, last, tolerance):
        self.terrain, self.starts, self.steps, self.first, self.last = terrain, starts, steps, first, last
        self.tolerance = tolerance
        self.excluded: np.ndarray | None = None           # mask of the excluded samples

    def segment(self, idx: np.ndarray) -> np.ndarray:
        return np.searchsorted(self.first, idx, side="right") - 1

    def exact(self, idx: np.ndarray, seg: np.ndarray) -> np.ndarray:
        """Clearance at samples ``idx`` of segments ``seg``."""
        g = self.exact_at(seg, idx - self.first[seg])
        if self.excluded is not None:
            np.maximum(g, 0.0, out=g, where=self.excluded[idx])
        return g

    def points(self, idx: np.ndarray, seg: np.ndarray) -> np.ndarray:
        """Samples ``idx`` of segments ``seg``, ``(m, 3)``, formed as :meth:`exact_at` forms them."""
        return self.starts[seg] + (idx - self.first[seg])[:, None] * self.steps[seg]

    def exact_at(self, seg: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Clearance at ``starts[seg] + s·steps[seg]`` (``s`` of shape ``(m,)`` or ``(m, q)``);
        a clearance in ``[−tolerance, 0)`` counts as touching, 0 (U12, U13)."""
        if s.ndim == 1:
            g = self.terrain.clearance(self.starts[seg] + s[:, None] * self.steps[seg])
        else:
            pos = self.starts[seg][:, None, :] + s[..., None] * self.steps[seg][:, None, :]
            g = self.terrain.clearance(pos.reshape(-1, 3)).reshape(s.shape)
        np.maximum(g, 0.0, out=g, where=g >= -self.tolerance)
        return g


def _share_sum(g0, g1, seg, piece, k):
    """Per segment, the length where the chord between clearances ``g0`` and ``g1`` (at least
    one negative) is negative, over base pieces of segments ``seg``."""
    share = (np.maximum(-g0, 0.0) + np.maximum(-g1, 0.0)) / (np.abs(g0) + np.abs(g1))
    return np.bincount(seg, weights=share * piece[seg], minlength=k)


def _negative_fraction(g0, g1, kappa):
    """Measure of ``{t ∈ [0, 1]: (1 − t)·g0 + t·g1 − kappa·t·(1 − t) < 0}``; ``kappa = −inf``
    gives 0 (the bound is +inf inside the piece)."""
    g0, g1, kappa = np.broadcast_arrays(np.asarray(g0, float), np.asarray(g1, float), np.asarray(kappa, float))
    out = np.empty(g0.shape)
    finite = np.isfinite(kappa)
    out[~finite] = np.where(kappa[~finite] > 0, 1.0, 0.0)
    a, g0f, g1f = kappa[finite], g0[finite], g1[finite]
    scale = np.maximum(np.maximum(np.abs(a), np.abs(g0f)), np.abs(g1f))   # (no under- or overflow)
    scale[scale == 0] = 1.0
    a, g0f, g1f = a / scale, g0f / scale, g1f / scale
    b = g1f - g0f - a
    c = g0f
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        linear = np.where(g0f == g1f, (g0f < 0).astype(float),
                          np.clip(np.where(g0f < 0, g0f / (g0f - g1f), g1f / (g1f - g0f)), 0.0, 1.0))
        linear = np.where((g0f >= 0) & (g1f >= 0), 0.0, np.where((g0f < 0) & (g1f < 0), 1.0, linear))
        disc = b * b - 4 * a * c
        root = np.sqrt(np.maximum(disc, 0.0))
        qq = -0.5 * (b + np.copysign(root, b))
        r1, r2 = qq / a, np.where(qq != 0, c / qq, qq / a)
        lo, hi = np.minimum(r1, r2), np.maximum(r1, r2)
        between = np.clip(np.minimum(hi, 1.0) - np.maximum(lo, 0.0), 0.0, 1.0)
        between = np.where(np.isfinite(between), between, 0.0)
        quad = np.where(a > 0, np.where(disc > 0, between, 0.0), np.where(disc > 0, 1.0 - between, 1.0))
    out[finite] = np.where(a == 0, linear, quad)
    return out


def _interpolation_error(low0, low1, high0, high1, c_low, c_high):
    """Per piece with an end below: how far the linear-interpolation share (from the exact
    values, here between ``low`` and ``high``) can be from the true share of ``{g < 0}``, given
    ``g >= lin(low) − c_low·t(1−t)`` and ``g <= lin(high) + c_high·t(1−t)``."""
    upper = _negative_fraction(low0, low1, c_low)
    lower = _negative_fraction(high0, high1, -np.asarray(c_high, float))
    estimate_hi = _negative_fraction(low0, low1, 0.0)
    estimate_lo = _negative_fraction(high0, high1, 0.0)
    return np.maximum(upper - estimate_lo, estimate_hi - lower)

