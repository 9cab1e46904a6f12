"""Reading a gridded terrain: the heights of a GeoTIFF, ``.npy`` or ``.npz`` file
(:func:`read_heights`), the bundled SPSO elevation model (:func:`bundled_elevation_path`), and an
:class:`~.grid.ElevationGrid` from a file, cached (:func:`load_grid`)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from metaswarm.base.errors import ConfigError

from .grid import ElevationGrid
from .grid_kernel import Interpolation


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
    """The SPSO benchmark's elevation model shipped with the project (``data/ChrismasTerrain.tif`` of the
    package, its licence in ``data/LICENSE.txt`` beside it)."""
    return Path(__file__).resolve().parent.parent / "data" / "ChrismasTerrain.tif"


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

