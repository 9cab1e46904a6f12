"""The terrain interface of the cost model, and the terrain of Eq. (1) as one implementation.

:class:`Terrain` is everything the cost model (:mod:`.cost`), the scenario (U2, U7) and the
figures ask of a terrain: heights, a bound on its curvature along horizontal lines (U12), its
range over the map rectangle (U7) and the length of a batch of segments below it
(:meth:`Terrain.under_length`, the collision term of Eq. 11). A terrain may override
:meth:`~Terrain.under_length` with an exact computation of its own; the default works from
:meth:`~Terrain.height` alone.

:class:`SineTerrain` is Eq. (1), ``z(x, y) = sin(x/5 + 1) + sin(y/5) + cos(a·r) + sin(b·r)``
with ``r = sqrt(x² + y²)`` (U1). Two evaluations of it are provided:

- :func:`height`: double precision; used for ``Z_min``/``Z_max``, for raising the endpoints
  (U2), for figures, and as the reference.
- :func:`height_f32` with :func:`fast_error_bound`: single precision (``numpy.sin`` on float32
  is about 20× faster than on float64 on this kind of machine), with a bound on the deviation.
  :meth:`SineTerrain.sample_clearance` uses it only to classify sample points whose clearance
  exceeds the bound; the others are recomputed with :func:`height`, so the cost is the one the
  double-precision terrain gives.

Without the error bound (the search's totals), :meth:`SineTerrain.under_length` runs the same
algorithm as one compiled pass per segment (:mod:`.sine_kernel`), with the same results.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

_F32 = np.float32
_EPS32 = float(np.finfo(np.float32).eps)  # 2**-23


def height(x, y, a: float = 0.2, b: float = 0.1) -> np.ndarray:
    """Terrain altitude ``z(x, y)`` of Eq. (1) in double precision (U1: ``a = 0.2``, ``b = 0.1``)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    r = np.hypot(x, y)
    z = np.cos(a * r)                                    # (full broadcast shape first)
    z += np.sin(x * 0.2 + 1)
    z += np.sin(y * 0.2)
    z += np.sin(b * r)
    return z


def height_f32(x: np.ndarray, y: np.ndarray, a: float, b: float) -> np.ndarray:
    """Eq. (1) in single precision, for float32 arrays ``x`` and ``y``, which it overwrites
    (they serve as scratch space). Returns a new float32 array.

    See :func:`fast_error_bound` for how far this is from :func:`height`.
    """
    r = x * x
    r += y * y
    np.sqrt(r, out=r)
    x *= _F32(0.2)
    x += _F32(1.0)
    z = np.sin(x)
    y *= _F32(0.2)
    z += np.sin(y, out=y)
    np.multiply(r, _F32(a), out=x)
    z += np.cos(x, out=x)
    r *= _F32(b)
    z += np.sin(r, out=r)
    return z


def fast_error_bound(x_max: float, y_max: float, z_max: float, a: float, b: float) -> float:
    """An upper bound of ``|g32 − g|`` for the clearance ``g = z − height(x, y)`` of a point
    ``(x, y, z)`` with ``|x| <= x_max``, ``|y| <= y_max``, ``|z| <= z_max``, when the point itself
    was formed in single precision (``x0 + k·dx`` with at most six float32 roundings of
    quantities up to ``2·max``) and the terrain evaluated by :func:`height_f32`.

    Terms, each in units of ``eps32 = 2**-23``: position errors ``6·max`` per coordinate, turned
    into terrain errors by the Lipschitz constants ``0.2 + |a| + |b|`` of Eq. (1) in x and y;
    each sine argument ``v`` off by ``3·(|v| + 1)`` more; 2 ulp per sine; ``6`` for the three
    additions of values up to 4; ``|z| + 4`` for the final subtraction. The result is four times
    their sum, a generous margin.
    """
    r_max = float(np.hypot(x_max, y_max))
    slope = 0.2 + abs(a) + abs(b)
    position = 6 * (x_max + y_max) * slope + 6 * z_max
    args = (x_max / 5 + 1, y_max / 5, abs(a) * r_max, abs(b) * r_max)
    terrain = sum(3 * (v + 1) + 2 for v in args) + 6
    return 4.0 * _EPS32 * (position + terrain + z_max + 4)


def grid_axis(lo: float, hi: float, step: float) -> np.ndarray:
    """Grid ``lo, lo + step, …`` that includes both ends ``lo`` and ``hi`` (U13)."""
    n = int(np.floor((hi - lo) / step + 1e-9))
    axis = lo + step * np.arange(n + 1)
    if hi - axis[-1] > 1e-9 * max(1.0, abs(hi)):
        axis = np.append(axis, hi)
    else:
        axis[-1] = hi
    return axis


class Terrain(ABC):
    """A terrain ``z = height(x, y)`` as the cost model sees it.

    Implementations provide :meth:`height` and :attr:`curvature_bound`; the rest has defaults
    built on them. The cost model calls :meth:`under_length` only, so a terrain that can do
    better than the default (say, piecewise polynomial with exact roots) overrides that one
    method.
    """

    @abstractmethod
    def height(self, x, y) -> np.ndarray:
        """Terrain altitude at ``(x, y)``: float64, broadcasting like numpy, vectorised."""

    @property
    @abstractmethod
    def curvature_bound(self) -> float:
        """``H`` of U12: along any straight horizontal line (unit speed) the terrain's second
        derivative is ``>= −H``. It bounds how far the clearance of a straight segment can dip
        below its linear interpolation between two samples."""

    def segment_curvature_bounds(self, starts: np.ndarray, ends: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per segment ``(H_j, H⁺_j)``: along the horizontal line of segment ``j`` the terrain's
        second derivative lies in ``[−H_j, H⁺_j]``. The default is :attr:`curvature_bound` and
        ``inf`` (no upper bound known). The verdict uses :attr:`curvature_bound`; ``H⁺_j`` only
        tightens the error bound of ``L_under``."""
        k = starts.shape[0]
        return np.full(k, float(self.curvature_bound)), np.full(k, np.inf)

    def height_range(self, x_range, y_range, grid_step: float) -> tuple[float, float]:
        """``(min, max)`` of the terrain over the map rectangle, on the grid of U7 (both ends
        of each range included, U13)."""
        from metaswarm.base.limits import check_memory

        nx, ny = ((float(r[1]) - float(r[0])) / grid_step + 2 for r in (x_range, y_range))
        check_memory(3 * 8 * nx * ny, f"the terrain grid at grid_step = {grid_step:g} ({nx:,.0f} × {ny:,.0f} points)")
        gx = grid_axis(float(x_range[0]), float(x_range[1]), grid_step)
        gy = grid_axis(float(y_range[0]), float(y_range[1]), grid_step)
        z = self.height(gx[:, None], gy[None, :])
        return float(z.min()), float(z.max())

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """``z − height(x, y)`` of points ``(q, 3)``, in double precision."""
        return points[:, 2] - self.height(points[:, 0], points[:, 1])

    def sample_clearance(self, starts: np.ndarray, steps: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, float]:
        """Clearance at every sample of a batch of segments, and a bound of its error.

        Segment ``j`` has ``counts[j] + 1`` samples ``starts[j] + i·steps[j]``, ``i = 0 …
        counts[j]``, and the result lists them segment after segment. The default evaluates
        them exactly (error 0); a terrain may return a faster approximation ``g`` with
        ``|g − exact| <= error``: samples within ``error`` of a decision are recomputed by
        :meth:`clearance`.
        """
        reps = counts + 1
        first = np.cumsum(reps) - reps
        seg = np.repeat(np.arange(counts.size), reps)
        i = np.arange(int(reps.sum())) - first[seg]
        return self.clearance(starts[seg] + i[:, None] * steps[seg]), 0.0

    def under_length(self, starts: np.ndarray, ends: np.ndarray, step: float, *,
                     exclude_start: np.ndarray | None = None, exclude_end: np.ndarray | None = None,
                     tolerance: float = 1e-9, with_error: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Length of each straight segment ``starts[j] → ends[j]`` (``(k, 3)`` each) below the
        terrain, and a bound of its error (``None`` when ``with_error`` is false).

        ``step`` is the base sampling resolution; ``exclude_start[j]`` / ``exclude_end[j]``
        (boolean ``(k,)``) exclude that end of segment ``j`` itself (S and T of Eq. 11: its
        clearance counts as ``>= 0``). ``tolerance`` is the depth below which a dip counts as
        touching (U12, U13).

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
        its length where the linear interpolation of ``g`` is negative; a clearance in
        ``[−tolerance, 0)`` counts as 0. So ``L_under > 0`` if and only if a point of the segment
        was found more than ``tolerance`` below the terrain, and ``L_under = 0`` certifies that
        no point dips deeper than ``tolerance``, whatever ``step``.

        The error bound encloses the exact length of ``{g < 0}``: per piece with an end below,
        the distance of the estimate to the lengths where the lower bound and the upper bound
        (from ``H⁺_j``) are negative; per touching piece its length.
        """
        starts = np.asarray(starts, dtype=float)
        ends = np.asarray(ends, dtype=float)
        k = starts.shape[0]
        D = ends - starts
        L = np.sqrt(np.einsum("kc,kc->k", D, D))
        counts = np.maximum(1.0, np.ceil(L / step))
        steps = D / counts[:, None]
        h2 = np.einsum("kc,kc->k", steps[:, :2], steps[:, :2])
        dip = (0.5 * float(self.curvature_bound)) * h2      # c of one base piece, per segment
        n_pieces = counts.astype(np.int64)
        g, error = self.sample_clearance(starts, steps, n_pieces)
        first = np.cumsum(n_pieces + 1) - (n_pieces + 1)
        last = first + n_pieces
        layout = _Layout(self, starts, steps, first, last, tolerance)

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
            under += self._shares(layout, cross, cross_seg, piece, k)
        dip_high = err = None
        if with_error:
            dip_high = 0.5 * self.segment_curvature_bounds(starts, ends)[1] * h2
            err = self._sampled_error(g, error, layout, neg, last, piece, dip, dip_high)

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
                    extra, extra_err = self._refine(layout, dip, dip_high, piece, seg,
                                                    (left - first[seg]).astype(float), g0, g1, tolerance, with_error)
                    under += extra
                    if with_error:
                        err += extra_err
        return under, err

    @staticmethod
    def _shares(layout, idx, seg, piece, k):
        """Per segment, the length below of the base pieces starting at samples ``idx``."""
        m = idx.size
        ge = layout.exact(np.concatenate([idx, idx + 1]), np.concatenate([seg, seg]))
        return _share_sum(ge[:m], ge[m:], seg, piece, k)

    def _refine(self, layout, dip, dip_high, piece, seg, a, g0, g1, tolerance, with_error, parts: int = 4):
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

    def _sampled_error(self, g, error, layout, neg, last, piece, dip, dip_high):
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


class SineTerrain(Terrain):
    """The terrain of Eq. (1): ``sin(x/5 + 1) + sin(y/5) + cos(a·r) + sin(b·r)``, ``r = |(x, y)|``
    (U1: ``a = 0.2``, ``b = 0.1``).

    Curvature bound (U12). Along a horizontal line ``(x, y) = p + t·e`` with ``|e| = 1``:

    - ``sin(x/5 + 1)`` and ``sin(y/5)`` have second derivatives ``−e_x²/25·sin(·)`` and
      ``−e_y²/25·sin(·)``, together ``>= −(e_x² + e_y²)/25 = −1/25``;
    - ``r(t) = |p + t·e|`` has ``r' = cos φ`` and ``r'' = sin²φ / r >= 0`` (``φ`` the angle
      between ``e`` and the radius), so ``d²/dt² cos(a·r) = −a²r'²cos(a·r) − a·r''·sin(a·r)``.
      The first part is ``>= −a²``; the second is not bounded as ``r → 0`` — but there ``cos``
      is smooth in ``(x, y)`` itself: ``cos(a·r)`` is an even analytic function of ``r``, with
      Hessian eigenvalues ``−a·sin(a·r)/r`` (tangential) and ``−a²cos(a·r)`` (radial), both
      ``>= −a²`` since ``|sin(u)/u| <= 1``. Hence ``>= −a²`` along every line.
    - ``sin(b·r)`` has Hessian eigenvalues ``b·cos(b·r)/r`` (tangential) and ``−b²sin(b·r)``
      (radial). The radial one is ``>= −b²``; the tangential one is ``>= −b/r`` when
      ``cos(b·r) < 0``, i.e. for ``b·r > π/2``, where ``b/r < 2b²/π < b²``. So ``>= −b²``
      everywhere (at ``r = 0`` the function has a cone point with positive curvature only:
      ``sin(b·r) ≈ b·r`` is convex along every line).

    Together ``H = 1/25 + a² + b²`` (``0.09`` for U1's values), for ``b >= 0`` (the scenario
    requires it: with ``b < 0`` the cone at the origin is concave and no bound exists).

    Upper bound, per segment (:meth:`segment_curvature_bounds`): the same eigenvalues are
    ``<= 1/25``, ``<= a²`` and ``<= max(b², b/ρ)``, with ``ρ`` the distance of the segment's
    horizontal line from the origin (the cone point); ``inf`` when the line passes through it.
    """

    def __init__(self, a: float = 0.2, b: float = 0.1):
        self.a, self.b = float(a), float(b)

    def __repr__(self) -> str:
        return f"SineTerrain(a={self.a!r}, b={self.b!r})"

    def __eq__(self, other) -> bool:
        return isinstance(other, SineTerrain) and (self.a, self.b) == (other.a, other.b)

    def __hash__(self) -> int:
        return hash((SineTerrain, self.a, self.b))

    def height(self, x, y) -> np.ndarray:
        return height(x, y, self.a, self.b)

    @property
    def curvature_bound(self) -> float:
        return 1 / 25 + self.a * self.a + self.b * self.b

    def segment_curvature_bounds(self, starts, ends) -> tuple[np.ndarray, np.ndarray]:
        k = starts.shape[0]
        dx, dy = ends[:, 0] - starts[:, 0], ends[:, 1] - starts[:, 1]
        h = np.hypot(dx, dy)
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = np.where(h > 0, np.abs(starts[:, 0] * dy - starts[:, 1] * dx) / h, np.hypot(starts[:, 0], starts[:, 1]))
            cone = np.where(rho > 0, self.b / rho, np.inf) if self.b else np.zeros(k)
        upper = 1 / 25 + self.a * self.a + np.maximum(self.b * self.b, cone)
        return np.full(k, self.curvature_bound), upper

    def under_length(self, starts, ends, step, *, exclude_start=None, exclude_end=None,
                     tolerance: float = 1e-9, with_error: bool = True):
        """As :meth:`Terrain.under_length`; without the error bound (the search's totals-only
        path) by the compiled single pass of :func:`.sine_kernel.under_lengths`, which gives
        the same lengths and verdicts."""
        if with_error:
            return super().under_length(starts, ends, step, exclude_start=exclude_start, exclude_end=exclude_end,
                                        tolerance=tolerance, with_error=True)
        from .sine_kernel import segment_pieces, under_lengths

        starts = np.ascontiguousarray(starts, dtype=float)
        D = ends - starts
        steps, counts, pieces = segment_pieces(D, np.sqrt(np.einsum("kc,kc->k", D, D)), float(step))
        fast, error = self.sample_clearance(starts, steps, counts)
        no = np.zeros(counts.size, dtype=bool) if exclude_start is None or exclude_end is None else None
        under = under_lengths(starts, steps, counts, pieces, fast, float(error),
                              no if exclude_start is None else exclude_start, no if exclude_end is None else exclude_end,
                              float(tolerance), float(self.curvature_bound), self.a, self.b)
        return under, None

    def sample_clearance(self, starts, steps, counts) -> tuple[np.ndarray, float]:
        """Clearance of all samples in single precision (:func:`height_f32`), with the bound
        of :func:`fast_error_bound` for points formed as ``start + i·step`` in float32; in
        double precision (error 0) for coordinates too large for that to help."""
        from .sine_kernel import sample_points32

        with np.errstate(over="ignore", invalid="ignore"):
            x, y, z, reach = sample_points32(starts, steps, counts)
        if not reach.max() < _FLOAT32_REACH:               # (also when it overflowed)
            return super().sample_clearance(starts, steps, counts)
        z -= height_f32(x, y, self.a, self.b)
        return z, fast_error_bound(*reach.tolist(), self.a, self.b)


#: Beyond this many map units from the origin, samples are evaluated in double precision.
_FLOAT32_REACH = 1e6
