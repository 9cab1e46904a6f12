"""Gridded terrain: a height grid with an origin and a cell size (:class:`ElevationGrid`), and the
grid as the cost model's terrain (:class:`GridTerrain`). Files are read by :mod:`.grid_io`; the
exact length under the terrain is described and formulated in numpy by :mod:`.grid_kernel`
(:func:`~.grid_kernel.segment_under_length`) and computed by its compiled walk, :mod:`.grid_walk`
(:func:`~.grid_walk.under_lengths`, the same lengths bit for bit, one call per batch).

Heights ``H[row, col]`` sit on the grid nodes ``(x, y) = (x_0 + col·c_x, y_0 + row·c_y)`` (rows
are ``y``, columns ``x``, as in the SPSO benchmark's elevation model). Between the nodes the
terrain is read in one of two ways (SPSO reading S1):

- ``"bilinear"`` (default): inside the cell ``[i, i+1] × [j, j+1]`` (local coordinates
  ``f_x, f_y ∈ [0, 1]``) ``h = h00 + (h10 − h00) f_x + (h01 − h00) f_y + (h00 − h10 − h01 + h11) f_x f_y``;
- ``"nearest"``: the height of the nearest node (the SPSO authors' ``H(round(y), round(x))``);
  ties (a coordinate exactly half-way) go up, as MATLAB's ``round`` does for positive values.

Outside the grid the height is that of the nearest point of its edge (coordinates clamped).
"""

from __future__ import annotations

import math

import numpy as np

from metaswarm.base.errors import ConfigError

from .grid_kernel import Interpolation, block_bounds, cell_coefficients, grid_height, segment_under_length, walk_bounds
from .interface import Terrain, runs_own


class ElevationGrid:
    """A height grid ``H[row = y, col = x]`` with ``origin = (x_0, y_0)`` (the node ``H[0, 0]``),
    ``cell_size = (c_x, c_y)`` and an interpolation (module docstring).

    Immutable; two grids are equal when their heights, geometry and interpolation are.
    """

    def __init__(self, heights, origin=(0.0, 0.0), cell_size=1.0, interpolation: Interpolation = "bilinear"):
        H = np.array(heights, dtype=float)
        if H.ndim != 2 or H.shape[0] < 2 or H.shape[1] < 2:
            raise ConfigError(f"terrain grid: expected a 2-D array of at least 2 × 2 heights, got shape {H.shape}")
        if not np.all(np.isfinite(H)):
            raise ConfigError("terrain grid: every height must be a finite number (no NaN or no-data cells)")
        cs = np.broadcast_to(np.asarray(cell_size, dtype=float), (2,))
        if not (np.all(np.isfinite(cs)) and np.all(cs > 0)):
            raise ConfigError(f"terrain grid: cell_size must be > 0, got {tuple(cs.tolist())}")
        org = np.asarray(origin, dtype=float)
        if org.shape != (2,) or not np.all(np.isfinite(org)):
            raise ConfigError(f"terrain grid: origin must be a finite (x, y) pair, got {origin!r}")
        if interpolation not in ("bilinear", "nearest"):
            raise ConfigError(f"terrain grid: interpolation must be 'bilinear' or 'nearest', got {interpolation!r}")
        H.flags.writeable = False
        self.heights = H
        self.origin = (float(org[0]), float(org[1]))
        self.cell_size = (float(cs[0]), float(cs[1]))
        self.interpolation: Interpolation = interpolation
        ny, nx = H.shape
        self.x_range = (self.origin[0], self.origin[0] + (nx - 1) * self.cell_size[0])
        self.y_range = (self.origin[1], self.origin[1] + (ny - 1) * self.cell_size[1])
        self.min_height = float(H.min())
        self.max_height = float(H.max())
        self._blocks = block_bounds(H)
        self._coefficients: np.ndarray | None = None            # of the vectorised formulation, when first asked
        #: the arguments of :func:`.grid_walk.under_lengths` after the segments and the altitude shift
        self.walk_arguments = (H, interpolation == "nearest", self.max_height, *self.origin, *self.cell_size,
                               *walk_bounds(self._blocks))

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, columns)`` = ``(n_y, n_x)``."""
        return self.heights.shape

    def with_interpolation(self, interpolation: Interpolation) -> "ElevationGrid":
        """The same heights read the other way (S1)."""
        return ElevationGrid(self.heights, self.origin, self.cell_size, interpolation)

    # ------------------------------------------------------------------ heights
    def height(self, x, y) -> np.ndarray:
        """Terrain height at ``(x, y)`` (any broadcastable shapes)."""
        u, v = self._local(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return grid_height(self.heights, u, v, self.interpolation)

    def _local(self, x, y):
        return (x - self.origin[0]) / self.cell_size[0], (y - self.origin[1]) / self.cell_size[1]

    # ------------------------------------------------------------------ segments
    def under_length(self, A: np.ndarray, B: np.ndarray, z_shift: float = 0.0) -> np.ndarray:
        """Exact length of each segment ``A[k] → B[k]`` (arrays ``(k, 3)``, altitudes raised by
        ``z_shift``) that lies strictly below the terrain: one call of the compiled
        :func:`.grid_walk.under_lengths`, the lengths of :meth:`reference_under_length` bit for bit."""
        A = np.ascontiguousarray(A, dtype=float)
        B = np.ascontiguousarray(B, dtype=float)
        if A.ndim != 2 or A.shape[1:] != (3,) or B.shape != A.shape:
            raise ValueError(f"terrain grid: segment ends must be two (k, 3) arrays, got {A.shape} and {B.shape}")
        return _grid_walk().under_lengths(A, B, float(z_shift), *self.walk_arguments)

    def reference_under_length(self, A: np.ndarray, B: np.ndarray, z_shift: float = 0.0) -> np.ndarray:
        """:meth:`under_length` by the vectorised numpy formulation,
        :func:`.grid_kernel.segment_under_length` (altitudes raised by ``z_shift`` first, as
        ``A + [0, 0, z_shift]``, when it is not 0)."""
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        if z_shift:
            A = A + [0.0, 0.0, z_shift]
            B = B + [0.0, 0.0, z_shift]
        if self._coefficients is None and self.interpolation == "bilinear":
            self._coefficients = cell_coefficients(self.heights)
        return segment_under_length(self.heights, self.origin, self.cell_size, A, B, self.interpolation,
                                    self._blocks, self._coefficients)

    def path_under_length(self, W: np.ndarray) -> np.ndarray:
        """Exact ``L_under`` of every polyline of a batch ``W (n, p, 3)``."""
        W = np.asarray(W, dtype=float)
        n, p, _ = W.shape
        if p < 2 or n == 0:
            return np.zeros(n)
        per = self.under_length(W[:, :-1].reshape(-1, 3), W[:, 1:].reshape(-1, 3))
        return per.reshape(n, p - 1).sum(axis=1)

    # ------------------------------------------------------------------ misc
    def __eq__(self, other: object) -> bool:
        return (isinstance(other, ElevationGrid) and self.origin == other.origin and self.cell_size == other.cell_size
                and self.interpolation == other.interpolation and np.array_equal(self.heights, other.heights))

    def __hash__(self) -> int:
        return hash((self.shape, self.origin, self.cell_size, self.interpolation, self.min_height, self.max_height))

    def __repr__(self) -> str:
        return (f"ElevationGrid({self.shape[0]}×{self.shape[1]}, origin={self.origin}, cell_size={self.cell_size}, "
                f"{self.interpolation}, heights {self.min_height:g}–{self.max_height:g})")


class GridTerrain(Terrain):
    """An :class:`ElevationGrid` as the UCAV cost model's :class:`~.interface.Terrain`.

    :meth:`under_length` is exact (:mod:`.grid_kernel`) with error 0, so the verdict ``L_under > 0``
    is certified whatever the ``step``: the step is not used. A dip counts only where it is deeper
    than ``tolerance`` (U12, U13), so a path that starts on the ground at S, raised there by U2,
    is not "under" because of rounding; ``exclude_start``/``exclude_end`` change nothing (a single
    point has no length). :attr:`curvature_bound` is ``inf``: a bilinear surface
    has kinks along the cell edges (and a nearest-node one has steps), so no bound exists; the
    exact computation does not need one. ``Z_min``/``Z_max`` (:meth:`height_range`) are the
    extremes over the grid nodes in the map rectangle and along its edges: a bilinear (or
    nearest) surface takes its extremes over a cell at its nodes.
    """

    #: exact cell by cell: the work follows the cells a segment crosses, not ``length / step``
    samples_segments = False

    def __init__(self, grid: ElevationGrid):
        self.grid = grid

    def __repr__(self) -> str:
        return f"GridTerrain({self.grid!r})"

    def __eq__(self, other) -> bool:
        return isinstance(other, GridTerrain) and self.grid == other.grid

    def __hash__(self) -> int:
        return hash((GridTerrain, self.grid))

    def height(self, x, y) -> np.ndarray:
        return self.grid.height(x, y)

    @property
    def curvature_bound(self) -> float:
        return math.inf

    def height_range(self, x_range, y_range, grid_step: float) -> tuple[float, float]:
        """Exact extremes over the rectangle: the nodes inside it and, along its edges, the
        corners and the crossings with the grid lines (between those the surface is linear along
        an edge, nearest: constant). ``grid_step`` is not needed."""
        g = self.grid
        cols = np.arange(g.shape[1]) * g.cell_size[0] + g.origin[0]
        rows = np.arange(g.shape[0]) * g.cell_size[1] + g.origin[1]
        (x0, x1), (y0, y1) = (float(x_range[0]), float(x_range[1])), (float(y_range[0]), float(y_range[1]))
        ci = np.flatnonzero((cols >= x0) & (cols <= x1))
        ri = np.flatnonzero((rows >= y0) & (rows <= y1))
        values = []
        if ci.size and ri.size:
            values.append(g.heights[ri[0]:ri[-1] + 1, ci[0]:ci[-1] + 1].ravel())
        half_x = cols[:-1] + 0.5 * g.cell_size[0] if g.interpolation == "nearest" else cols
        half_y = rows[:-1] + 0.5 * g.cell_size[1] if g.interpolation == "nearest" else rows
        xs = np.concatenate([[x0, x1], half_x[(half_x > x0) & (half_x < x1)]])
        ys = np.concatenate([[y0, y1], half_y[(half_y > y0) & (half_y < y1)]])
        for y in (y0, y1):
            values.append(g.height(xs, np.full_like(xs, y)))
        for x in (x0, x1):
            values.append(g.height(np.full_like(ys, x), ys))
        allv = np.concatenate(values)
        return float(allv.min()), float(allv.max())

    def under_length(self, starts, ends, step, *, exclude_start=None, exclude_end=None,
                     tolerance: float = 1e-9, with_error: bool = True, vectors=None):
        under = self.grid.under_length(starts, ends, tolerance)
        return under, (np.zeros(under.shape[0]) if with_error else None)

    def compiled_under_length(self) -> tuple[str, tuple] | None:
        """``("walk", arguments)``: the compiled walk (:func:`.grid_walk.under_lengths`) and its
        arguments besides the segments and the altitude shift, when :meth:`under_length` is this
        class's and the grid's lengths those of :meth:`ElevationGrid.under_length` (neither
        overridden nor replaced: :func:`.interface.runs_own`), else ``None``
        (:meth:`.Terrain.compiled_under_length`)."""
        if not (runs_own(self, _OWN_LENGTHS) and runs_own(self.grid, _WALKED_LENGTHS)):
            return None
        return "walk", self.grid.walk_arguments


#: the methods the one compiled call stands in for (:func:`.interface.runs_own`)
_OWN_LENGTHS = {"under_length": GridTerrain.__dict__["under_length"]}
_WALKED_LENGTHS = {"under_length": ElevationGrid.__dict__["under_length"]}

_walk: list = []


def _grid_walk():
    """:mod:`.grid_walk`, imported on first use (numba loads only when a length is computed; then a
    list look-up per call instead of an import statement)."""
    if not _walk:
        from . import grid_walk

        _walk.append(grid_walk)
    return _walk[0]

