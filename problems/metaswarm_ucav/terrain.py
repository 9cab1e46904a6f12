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
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

_F32 = np.float32
_EPS32 = float(np.finfo(np.float32).eps)  # 2**-23


def height(x, y, a: float = 0.2, b: float = 0.1) -> np.ndarray:
    """Terrain altitude ``z(x, y)`` of Eq. (1) in double precision (U1: ``a = 0.2``, ``b = 0.1``)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    r = np.sqrt(x * x + y * y)
    return np.sin(x / 5 + 1) + np.sin(y / 5) + np.cos(a * r) + np.sin(b * r)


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
        ``inf`` (no upper bound known); ``H_j`` decides the verdict, ``H⁺_j`` only tightens the
        error bound of ``L_under``."""
        k = starts.shape[0]
        return np.full(k, float(self.curvature_bound)), np.full(k, np.inf)

    def height_range(self, x_range, y_range, grid_step: float) -> tuple[float, float]:
        """``(min, max)`` of the terrain over the map rectangle, on the grid of U7 (both ends
        of each range included, U13)."""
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

        Each segment of length ``L`` is split into ``ceil(L / step)`` equal pieces; a piece
        contributes the part of its length where the linear interpolation of the clearance
        between its ends is negative (U12, sampled reading; the error is not bounded: ``inf``).
        """
        starts = np.asarray(starts, dtype=float)
        ends = np.asarray(ends, dtype=float)
        k = starts.shape[0]
        D = ends - starts
        L = np.sqrt(np.einsum("kc,kc->k", D, D))
        counts = np.maximum(1, np.ceil(L / step)).astype(np.int64)
        steps = D / counts[:, None]
        g, error = self.sample_clearance(starts, steps, counts)
        reps = counts + 1
        first = np.cumsum(reps) - reps
        last = first + counts
        neg = g < 0
        near = np.flatnonzero(np.abs(g) <= error) if error > 0 else np.zeros(0, dtype=np.int64)
        if exclude_start is not None:
            neg[first[exclude_start]] = False
        if exclude_end is not None:
            neg[last[exclude_end]] = False
        excluded = np.zeros(g.shape[0], dtype=bool)
        if exclude_start is not None:
            excluded[first[exclude_start]] = True
        if exclude_end is not None:
            excluded[last[exclude_end]] = True
        if near.size:
            neg[near] = (self._exact(near, first, starts, steps) < 0) & ~excluded[near]
        piece = L / counts
        both = neg[:-1] & neg[1:]
        both[last[:-1]] = False                          # no piece joins two segments
        both_i = np.zeros(g.shape[0], dtype=np.int8)
        both_i[:-1] = both
        under = np.add.reduceat(both_i, first, dtype=np.int64) * piece
        cross = np.flatnonzero(neg[:-1] != neg[1:])
        cross = cross[np.isin(cross, last, invert=True)] if cross.size else cross
        if cross.size:
            ends_idx = np.concatenate([cross, cross + 1])
            ge = self._exact(ends_idx, first, starts, steps)
            ge = np.where(excluded[ends_idx], np.maximum(ge, 0.0), ge)
            g0, g1 = ge[: cross.size], ge[cross.size :]
            share = (np.maximum(-g0, 0.0) + np.maximum(-g1, 0.0)) / (np.abs(g0) + np.abs(g1))
            seg = np.searchsorted(first, cross, side="right") - 1
            under += np.bincount(seg, weights=share * piece[seg], minlength=k)
        return under, (np.full(k, np.inf) if with_error else None)

    def _exact(self, idx, first, starts, steps) -> np.ndarray:
        """Double-precision clearance at samples ``idx`` of the layout of :meth:`sample_clearance`."""
        seg = np.searchsorted(first, idx, side="right") - 1
        i = (idx - first[seg]).astype(float)
        return self.clearance(starts[seg] + i[:, None] * steps[seg])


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

    def sample_clearance(self, starts, steps, counts) -> tuple[np.ndarray, float]:
        """Clearance of all samples in single precision (:func:`height_f32`), with the bound
        of :func:`fast_error_bound` for points formed as ``start + i·step`` in float32."""
        reps = counts + 1
        first = np.cumsum(reps) - reps
        N = int(reps.sum())
        rows = np.empty((7, counts.size), dtype=np.float32)
        rows[0:3] = starts.T
        rows[3:6] = steps.T
        rows[6] = first                                  # (exact in float32 below 2**24)
        R = np.repeat(rows, reps, axis=1)
        i = np.subtract(_arange32(N), R[6], out=R[6])   # sample index within its segment
        x, y, z = R[3], R[4], R[5]
        for c in (x, y, z):
            c *= i
        x += R[0]
        y += R[1]
        z += R[2]
        z -= height_f32(x, y, self.a, self.b)
        ends = np.abs(rows[0:3]) + np.abs(rows[3:6]) * counts.astype(np.float32)
        bound = fast_error_bound(*np.maximum(np.abs(rows[0:3]), ends).max(axis=1).tolist(), self.a, self.b)
        return z, bound


_RANGE32 = [np.arange(0, dtype=np.float32)]


def _arange32(N: int) -> np.ndarray:
    """``0, 1, …, N−1`` as float32 (kept between calls)."""
    if _RANGE32[0].shape[0] < N:
        _RANGE32[0] = np.arange(max(N, 2 * _RANGE32[0].shape[0]), dtype=np.float32)
    return _RANGE32[0][:N]
