"""Gridded terrain: a height grid with an origin and a cell size, read from a GeoTIFF, ``.npy`` or ``.npz``.

Heights ``H[row, col]`` sit on the grid nodes ``(x, y) = (x_0 + col·c_x, y_0 + row·c_y)`` (rows
are ``y``, columns ``x``, as in the SPSO benchmark's elevation model). Between the nodes the
terrain is read in one of two ways (SPSO reading S1):

- ``"bilinear"`` (default): inside the cell ``[i, i+1] × [j, j+1]`` (local coordinates
  ``f_x, f_y ∈ [0, 1]``) ``h = h00 + (h10 − h00) f_x + (h01 − h00) f_y + (h00 − h10 − h01 + h11) f_x f_y``;
- ``"nearest"``: the height of the nearest node (the SPSO authors' ``H(round(y), round(x))``);
  ties (a coordinate exactly half-way) go up, as MATLAB's ``round`` does for positive values.

Outside the grid the height is that of the nearest point of its edge (coordinates clamped).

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
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Literal

import numpy as np

from metaswarm.base.errors import ConfigError

from .terrain import Terrain

Interpolation = Literal["bilinear", "nearest"]

#: Block sizes (in cells) of the coarse passes of :func:`segment_under_length`, coarsest first.
LEVELS = (16, 4)
BLOCK = LEVELS[0]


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
        self._coefficients = cell_coefficients(H) if interpolation == "bilinear" else None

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
    def under_length(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """Exact length of each segment ``A[k] → B[k]`` (arrays ``(k, 3)``) that lies strictly below the terrain."""
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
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
    """An :class:`ElevationGrid` as the UCAV cost model's :class:`~.terrain.Terrain`.

    :meth:`under_length` is exact (module docstring) with error 0, so the verdict ``L_under > 0``
    is certified whatever the ``step``: the step is not used. A dip counts only where it is deeper
    than ``tolerance`` (U12, U13), so a path that starts on the ground at S, raised there by U2,
    is not "under" because of rounding; ``exclude_start``/``exclude_end`` change nothing (a single
    point has no length). :attr:`curvature_bound` is ``inf``: a bilinear surface
    has kinks along the cell edges (and a nearest-node one has steps), so no bound exists; the
    exact computation does not need one. ``Z_min``/``Z_max`` (:meth:`height_range`) are the
    extremes over the grid nodes in the map rectangle and along its edges: a bilinear (or
    nearest) surface takes its extremes over a cell at its nodes.
    """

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
                     tolerance: float = 1e-9, with_error: bool = True):
        starts = np.asarray(starts, dtype=float)
        ends = np.asarray(ends, dtype=float)
        if tolerance:
            starts = starts + [0.0, 0.0, tolerance]
            ends = ends + [0.0, 0.0, tolerance]
        under = self.grid.under_length(starts, ends)
        return under, (np.zeros(under.shape[0]) if with_error else None)


# ---------------------------------------------------------------------------------- loading
def read_heights(path: str | Path) -> np.ndarray:
    """The first band of a GeoTIFF (``.tif``/``.tiff``, via ``tifffile``), a ``.npy`` array, or the
    only array (or the one named ``heights``) of a ``.npz`` archive, as float64 ``(rows, cols)``.

    Raises :class:`ConfigError` naming the file and what is wrong.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.is_file():
        raise ConfigError(f"terrain grid {path}: no such file")
    try:
        if suffix in (".tif", ".tiff"):
            import logging

            import tifffile

            log = logging.getLogger("tifffile")      # GDAL tags it cannot parse are no error here
            level = log.level
            log.setLevel(logging.ERROR)
            try:
                H = tifffile.imread(path)
            finally:
                log.setLevel(level)
        elif suffix == ".npy":
            H = np.load(path, allow_pickle=False)
        elif suffix == ".npz":
            with np.load(path, allow_pickle=False) as archive:
                names = list(archive.files)
                if "heights" in names:
                    H = archive["heights"]
                elif len(names) == 1:
                    H = archive[names[0]]
                else:
                    raise ConfigError(f"terrain grid {path}: the archive holds {len(names)} arrays "
                                      f"({', '.join(names)}); name the heights 'heights'")
        else:
            raise ConfigError(f"terrain grid {path}: unknown format '{suffix}'; use .tif, .tiff, .npy or .npz")
    except ConfigError:
        raise
    except Exception as exc:  # unreadable or damaged file
        raise ConfigError(f"terrain grid {path}: cannot be read ({type(exc).__name__}: {exc})") from None
    H = np.asarray(H)
    if H.ndim == 3 and H.shape[-1] in (1, 2, 3, 4) and H.shape[0] > 4:
        H = H[..., 0]            # samples last: keep the first band
    elif H.ndim == 3:
        H = H[0]
    if H.ndim != 2 or H.dtype.kind not in "iuf":
        raise ConfigError(f"terrain grid {path}: expected a 2-D array of numbers, got {H.dtype} of shape {H.shape}")
    return H.astype(float)


def bundled_elevation_path() -> Path:
    """The SPSO benchmark's elevation model shipped with the project (``data/ChrismasTerrain.tif``,
    its licence in ``data/LICENSE.txt`` beside it)."""
    return Path(__file__).resolve().parent / "data" / "ChrismasTerrain.tif"


def load_grid(path: str | Path, *, origin=(0.0, 0.0), cell_size=1.0, vertical_scale: float = 1.0,
              floor: float | None = None, interpolation: Interpolation = "bilinear") -> ElevationGrid:
    """An :class:`ElevationGrid` from a file (:func:`read_heights`): heights times ``vertical_scale``,
    raised to ``floor`` where below it (the SPSO model sets negative heights to 0: ``floor = 0``).
    Grids are cached by file, modification time and arguments."""
    path = Path(path)
    try:
        stamp = path.stat().st_mtime_ns
    except OSError:
        stamp = None
    cs = tuple(np.broadcast_to(np.asarray(cell_size, dtype=float), (2,)).tolist())
    return _load_grid(str(path.resolve()), stamp, tuple(map(float, origin)), cs, float(vertical_scale),
                      None if floor is None else float(floor), interpolation)


@lru_cache(maxsize=8)
def _load_grid(path, stamp, origin, cell_size, vertical_scale, floor, interpolation) -> ElevationGrid:
    H = read_heights(path)
    if floor is not None:
        H = np.maximum(H, floor)
    if not (np.isfinite(vertical_scale) and vertical_scale > 0):
        raise ConfigError(f"terrain grid {path}: vertical_scale must be > 0, got {vertical_scale!r}")
    try:
        return ElevationGrid(H * vertical_scale, origin, cell_size, interpolation)
    except ConfigError as exc:
        raise ConfigError(f"{exc} (file {path})") from None


# ---------------------------------------------------------------------------------- kernels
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
