"""Terrains of the UCAV cost model: the interface, the certified clearance, Eq. (1) and gridded terrain.

Modules (each imports only those above it in this list, and nothing of the rest of the package):

- :mod:`.certified`: the certified clearance of U12 (:func:`~.certified.certified_under_length`),
  which proves each piece of a segment clear of a terrain with a curvature bound or finds a
  point below it; the default of :meth:`.Terrain.under_length`.
- :mod:`.interface`: :class:`Terrain`, what a terrain must provide (heights, the curvature
  bound of U12) and the defaults built on it (range over the map rectangle, clearance,
  ``under_length``); :func:`grid_axis` (U13).
- :mod:`.sine_kernel`: the compiled (numba) single pass of the certified clearance on Eq. (1).
- :mod:`.sine_fast`: Eq. (1) in float64 by a polynomial sine the compiler vectorises, with a
  bound of its error (:func:`~.sine_fast.float64_error_bound`).
- :mod:`.sine_coarse`: the coarse-to-fine form of the single pass in one compiled call per batch
  (every fourth sample, by :mod:`.sine_fast`, decides the intervals it can certify clear or
  below; the single pass's loop runs over the others), the same bits.
- :mod:`.sine`: :class:`SineTerrain`, the terrain of Eq. (1), with :func:`height` (double
  precision), :func:`height_f32` and :func:`fast_error_bound` (single precision and its bound).
- :mod:`.grid_crossings`: the crossings of a (sub-)segment with the lines of a grid and their
  merge into pieces, one at a time (compiled), in the order of the vectorised formulation.
- :mod:`.grid_quadratic`: the share of a cell piece below a gridded terrain (the measure where
  its clearance quadratic is negative, compiled), with the certificate that spares its roots.
- :mod:`.grid_walk`: the compiled (numba) exact length of segments under a gridded terrain, one
  walk of each segment through the block levels and cells for a whole batch; what
  :meth:`ElevationGrid.under_length` runs.
- :mod:`.grid_kernel`: the grid's interpolation (:func:`grid_height`), its block bounds and the
  vectorised formulation of the exact length under it (:func:`segment_under_length`), the
  reference the compiled walk is tested against bit for bit.
- :mod:`.grid`: :class:`ElevationGrid` (heights, origin, cell size, interpolation) and
  :class:`GridTerrain` (a grid as a :class:`Terrain`).
- :mod:`.grid_io`: reading grids from GeoTIFF, ``.npy`` and ``.npz`` files (:func:`read_heights`,
  :func:`load_grid`) and the bundled SPSO elevation model (:func:`bundled_elevation_path`).

Everything public is importable from here (``from metaswarm_ucav.terrain import SineTerrain``).
"""

from __future__ import annotations

from .certified import (  # noqa: F401
    MAX_SEGMENT_SAMPLES, _interpolation_error, _Layout, _negative_fraction, _share_sum, check_sampling)
from .grid import ElevationGrid, GridTerrain
from .grid_io import bundled_elevation_path, load_grid, read_heights
from .grid_kernel import BLOCK, LEVELS, Interpolation, block_bounds, cell_coefficients, grid_height, segment_under_length
from .interface import Terrain, grid_axis
from .sine import _EPS32, _F32, _FLOAT32_REACH, SineTerrain, fast_error_bound, height, height_f32  # noqa: F401

__all__ = [
    "BLOCK", "ElevationGrid", "GridTerrain", "Interpolation", "LEVELS", "MAX_SEGMENT_SAMPLES", "SineTerrain", "Terrain",
    "block_bounds", "bundled_elevation_path", "cell_coefficients", "check_sampling", "fast_error_bound", "grid_axis", "grid_height", "height",
    "height_f32", "load_grid", "read_heights", "segment_under_length",
]
