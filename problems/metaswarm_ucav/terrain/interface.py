"""The terrain interface of the cost model: what a terrain must provide, and the defaults built on it.

:class:`Terrain` is everything the cost model (:mod:`metaswarm_ucav.cost`), the scenario (U2, U7) and the
figures ask of a terrain: heights, a bound on its curvature along horizontal lines (U12), its
range over the map rectangle (U7) and the length of a batch of segments below it
(:meth:`Terrain.under_length`, the collision term of Eq. 11). A terrain provides
:meth:`~Terrain.height` and :attr:`~Terrain.curvature_bound`; it may override
:meth:`~Terrain.under_length` with an exact computation of its own (the gridded terrain,
:mod:`.grid`, does). The default :meth:`~Terrain.under_length` is the certified clearance of U12
(:mod:`.certified`), which works from :meth:`~Terrain.clearance` and
:meth:`~Terrain.sample_clearance` alone.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .certified import certified_under_length


def grid_axis(lo: float, hi: float, step: float) -> np.ndarray:
    """Grid ``lo, lo + step, …`` that includes both ends ``lo`` and ``hi`` (U13)."""
    n = int(np.floor((hi - lo) / step + 1e-9))
    axis = lo + step * np.arange(n + 1)
    if hi - axis[-1] > 1e-9 * max(1.0, abs(hi)):
        axis = np.append(axis, hi)
    else:
        axis[-1] = hi
    return axis


def runs_own(obj, functions: dict) -> bool:
    """Whether each method ``obj.name`` of ``functions`` (name → function) is that function, as
    its class defined it: not overridden by a subclass, not replaced on the class or on the
    instance (a compiled pass may then stand in for it). The functions are the class's own, taken
    when the class was defined."""
    cls = type(obj)
    own = getattr(obj, "__dict__", ())
    for name, function in functions.items():
        if getattr(cls, name, None) is not function or name in own:
            return False
    return True


class Terrain(ABC):
    """A terrain ``z = height(x, y)`` as the cost model sees it.

    Implementations provide :meth:`height` and :attr:`curvature_bound`; the rest has defaults
    built on them. The cost model calls :meth:`under_length` only, so a terrain that can do
    better than the default (say, piecewise polynomial with exact roots) overrides that one
    method.
    """

    #: Whether the work and memory of :meth:`under_length` grow with the samples of the segments
    #: (``length / step`` each), as the default method's do. The cost model then cuts a batch
    #: into chunks of at most :attr:`.CostModel.chunk_points` samples (and refuses a path of more
    #: than :data:`.cost.MAX_SAMPLES_PER_PATH`); a terrain that computes its lengths without
    #: sampling (the gridded terrain: exact, cell by cell) sets it false, and its batches are
    #: cut by paths only (:attr:`.CostModel.chunk_paths`).
    samples_segments: bool = True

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

    def crossing_clearance(self, points: np.ndarray, exact: np.ndarray, excluded: np.ndarray,
                           tolerance: float) -> tuple[np.ndarray, np.ndarray]:
        """The clearances the default :meth:`under_length` computes U12's share of a crossing
        piece (one end below the terrain) from, at its ends ``points`` (``(m, 3)``), and a bound of
        each one's distance from ``exact``, the exact clearance there (tolerance applied, clamped
        to ``>= 0`` where ``excluded``): ``(values, gaps)``. The signs must be those of ``exact``.
        The default is ``exact`` itself, gaps 0; a terrain whose compiled ``under_length`` takes
        approximate values of a sure sign there (:class:`.SineTerrain`) returns those, so that its
        ``terms()`` and ``total()`` agree, and the error bound of ``L_under`` adds
        ``max(gaps) / (|g0| + |g1|)`` of each such piece (``g0, g1`` the exact values)."""
        return exact, np.zeros(exact.shape[0])

    def compiled_under_length(self) -> tuple[str, tuple] | None:
        """The compiled pass that computes the totals-only :meth:`under_length` (``with_error``
        false) of this terrain, for the cost model's one compiled call of an evaluation
        (:mod:`metaswarm_ucav.call_kernel`): ``(kind, arguments)``, ``kind`` one of
        :data:`metaswarm_ucav.call_kernel.ENTRIES` and ``arguments`` what that pass takes besides
        the segments; ``None`` (the default, and a subclass that overrides ``under_length``) or
        another kind: the cost model calls :meth:`under_length` itself."""
        return None

    def under_length(self, starts: np.ndarray, ends: np.ndarray, step: float, *,
                     exclude_start: np.ndarray | None = None, exclude_end: np.ndarray | None = None,
                     tolerance: float = 1e-9, with_error: bool = True,
                     vectors: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray | None]:
        """Length of each straight segment ``starts[j] → ends[j]`` (``(k, 3)`` each) below the
        terrain, and a bound of its error (``None`` when ``with_error`` is false).

        ``vectors``: the caller's ``(ends − starts, their lengths)``, ``(k, 3)`` and ``(k,)``, when
        it has them already (the cost model does), computed as
        ``sqrt(einsum("kc,kc->k", D, D))``; a terrain may use them instead of computing them again.

        ``step`` is the base sampling resolution; ``exclude_start[j]`` / ``exclude_end[j]``
        (boolean ``(k,)``) exclude that end of segment ``j`` itself (S and T of Eq. 11: its
        clearance counts as ``>= 0``). ``tolerance`` is the depth below which a dip counts as
        touching (U12, U13).

        The default is the certified clearance of U12 (:func:`.certified.certified_under_length`):
        ``L_under > 0`` if and only if a point of the segment was found more than ``tolerance``
        below the terrain, ``L_under = 0`` certifies that no point dips deeper than
        ``tolerance``, whatever ``step``, and the error bound encloses the exact length of
        ``{g < 0}``. Raises :class:`~metaswarm.base.errors.ConfigError` for a non-finite length or
        one that needs more than :data:`.certified.MAX_SEGMENT_SAMPLES` samples (:func:`.certified.check_sampling`).
        """
        return certified_under_length(self, starts, ends, step, exclude_start=exclude_start, exclude_end=exclude_end,
                                      tolerance=tolerance, with_error=with_error)
