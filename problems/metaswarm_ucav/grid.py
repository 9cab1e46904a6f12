"""The gridded terrain under its former module name: everything here is defined in
:mod:`metaswarm_ucav.terrain` (:mod:`~metaswarm_ucav.terrain.grid`, ``grid_io`` and
``grid_kernel``) and re-exported for importers that still name ``metaswarm_ucav.grid``
(``metaswarm_spso.benchmark``); new code imports from :mod:`metaswarm_ucav.terrain`."""

from __future__ import annotations

from .terrain import (BLOCK, LEVELS, ElevationGrid, GridTerrain, Interpolation, Terrain, block_bounds,
                      bundled_elevation_path, cell_coefficients, grid_height, load_grid, read_heights,
                      segment_under_length)

__all__ = [
    "BLOCK", "ElevationGrid", "GridTerrain", "Interpolation", "LEVELS", "Terrain", "block_bounds",
    "bundled_elevation_path", "cell_coefficients", "grid_height", "load_grid", "read_heights",
    "segment_under_length",
]
