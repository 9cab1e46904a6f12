"""Reading a gridded terrain: the heights of a GeoTIFF, ``.npy`` or ``.npz`` file
(:func:`read_heights`), the bundled SPSO elevation model (:func:`bundled_elevation_path`), and an
:class:`~.grid.ElevationGrid` from a file, cached (:func:`load_grid`)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from metaswarm.base.errors import ConfigError, LimitError
from metaswarm.base.limits import check_memory, format_bytes, max_input_bytes

from .grid import ElevationGrid
from .grid_kernel import Interpolation


#: TIFF tag in which GDAL writes a band's no-data value (as text)
GDAL_NODATA_TAG = 42113
#: what :func:`read_heights` does with no-data cells (NaN, or the file's GDAL_NODATA value):
#: ``"refuse"`` (the default) names the file and how many cells; ``"lowest"`` fills them with the
#: lowest valid height; a number fills them with that height
NoData = "str | float"


def _nodata_tag(path: Path) -> float | None:
    import tifffile

    with tifffile.TiffFile(path) as tif:
        page = tif.pages[0]
        check_memory(float(np.prod(page.shape)) * 8.0, f"terrain grid {path} ({'x'.join(map(str, page.shape))} cells)")
        tag = page.tags.get(GDAL_NODATA_TAG)
        if tag is None:
            return None
        text = str(tag.value).strip().strip("\x00")
    try:
        return float(text)
    except ValueError:
        raise ConfigError(f"terrain grid {path}: its GDAL_NODATA tag {text[:40]!r} is not a number") from None


def read_heights(path: str | Path, *, nodata: "str | float" = "refuse") -> np.ndarray:
    """The band of a GeoTIFF (``.tif``/``.tiff``, via ``tifffile``), a ``.npy`` array, or the
    only array (or the one named ``heights``) of a ``.npz`` archive, as float64 ``(rows, cols)``.

    Only a 2-D grid is a terrain (a 3-D array of one band is taken as that band; more bands are
    refused). The file obeys ``METASWARM_MAX_INPUT_MB`` and its decoded grid
    ``METASWARM_MAX_MEMORY_MB`` (:mod:`metaswarm.base.limits`). No-data cells, NaN or the file's
    ``GDAL_NODATA`` value, are refused unless ``nodata`` says how to fill them (``"lowest"``: the
    lowest valid height; a number: that height).

    Raises :class:`ConfigError` naming the file and what is wrong.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.is_file():
        raise ConfigError(f"terrain grid {path}: no such file")
    if not (nodata == "refuse" or nodata == "lowest" or (isinstance(nodata, (int, float)) and not isinstance(nodata, bool)
                                                         and np.isfinite(nodata))):
        raise ConfigError(f"terrain grid {path}: nodata = {nodata!r} is invalid: 'refuse', 'lowest' or a height")
    cap = max_input_bytes()
    size = path.stat().st_size
    if size > cap:
        raise LimitError(f"terrain grid {path}: {format_bytes(size)}, larger than the {format_bytes(cap)} limit of "
                         f"input files; set METASWARM_MAX_INPUT_MB to allow more")
    marker = None
    try:
        if suffix in (".tif", ".tiff"):
            import logging

            import tifffile

            log = logging.getLogger("tifffile")      # GDAL tags it cannot parse are no error here
            level = log.level
            log.setLevel(logging.ERROR)
            try:
                marker = _nodata_tag(path)
                H = tifffile.imread(path)
            finally:
                log.setLevel(level)
        elif suffix == ".npy":
            H = np.load(path, allow_pickle=False, mmap_mode="r")
            check_memory(float(H.size) * 8.0, f"terrain grid {path} ({'x'.join(map(str, H.shape))} cells)")
            H = np.array(H)
        elif suffix == ".npz":
            with np.load(path, allow_pickle=False) as archive:
                names = list(archive.files)
                expanded = sum(info.file_size for info in archive.zip.infolist())
                if expanded > cap:
                    raise LimitError(f"terrain grid {path}: its arrays expand to {format_bytes(expanded)}, over the "
                                     f"{format_bytes(cap)} limit of input files; set METASWARM_MAX_INPUT_MB to allow more")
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
    if H.ndim == 3 and 1 in (H.shape[0], H.shape[-1]):
        H = H.reshape(H.shape[1:] if H.shape[0] == 1 else H.shape[:-1])  # one band
    if H.ndim != 2 or H.dtype.kind not in "iuf":
        what = f"{H.shape[0] if H.shape[0] <= 4 else H.shape[-1]} bands" if H.ndim == 3 else f"shape {H.shape}"
        raise ConfigError(f"terrain grid {path}: expected a 2-D grid of heights (one band), got {H.dtype} of {what}")
    if min(H.shape) < 2:
        raise ConfigError(f"terrain grid {path}: a grid needs at least 2 x 2 cells, got {H.shape[0]} x {H.shape[1]}")
    H = H.astype(float)
    missing = ~np.isfinite(H)
    if marker is not None:
        missing |= H == marker
    count = int(missing.sum())
    if count:
        if count == H.size:
            raise ConfigError(f"terrain grid {path}: every cell is no-data")
        if nodata == "refuse":
            what = "NaN/inf" if marker is None else f"NaN/inf or the GDAL_NODATA value {marker:g}"
            raise ConfigError(f"terrain grid {path}: {count:,} of {H.size:,} cells are no-data ({what}); fill them "
                              f"with nodata = \"lowest\" or nodata = <a height> (in the scenario's [terrain] table)")
        H[missing] = H[~missing].min() if nodata == "lowest" else float(nodata)
    return H


def check_covers(grid: ElevationGrid, x_range, y_range, where: str = "terrain grid") -> None:
    """Refuse a grid that does not cover the map rectangle ``x_range`` × ``y_range``."""
    (x0, x1), (y0, y1) = grid.x_range, grid.y_range
    if not (x0 <= x_range[0] and x_range[1] <= x1 and y0 <= y_range[0] and y_range[1] <= y1):
        raise ConfigError(f"{where}: the grid spans x {x0:g}..{x1:g}, y {y0:g}..{y1:g}, which does not cover the map "
                          f"x {x_range[0]:g}..{x_range[1]:g}, y {y_range[0]:g}..{y_range[1]:g}; check origin and "
                          f"cell_size")


def bundled_elevation_path() -> Path:
    """The SPSO benchmark's elevation model shipped with the project (``data/ChrismasTerrain.tif`` of the
    package, its licence in ``data/LICENSE.txt`` beside it)."""
    return Path(__file__).resolve().parent.parent / "data" / "ChrismasTerrain.tif"


def load_grid(path: str | Path, *, origin=(0.0, 0.0), cell_size=1.0, vertical_scale: float = 1.0,
              floor: float | None = None, interpolation: Interpolation = "bilinear", nodata: "str | float" = "refuse",
              covers=None) -> ElevationGrid:
    """An :class:`ElevationGrid` from a file (:func:`read_heights`, with its ``nodata``): heights
    times ``vertical_scale``, raised to ``floor`` where below it (the SPSO model sets negative
    heights to 0: ``floor = 0``). ``covers``: the map rectangle ``(x_range, y_range)`` the grid
    must cover (:func:`check_covers`). Grids are cached by file, modification time and arguments."""
    path = Path(path)
    try:
        stamp = path.stat().st_mtime_ns
    except OSError:
        stamp = None
    cs = tuple(np.broadcast_to(np.asarray(cell_size, dtype=float), (2,)).tolist())
    grid = _load_grid(str(path.resolve()), stamp, tuple(map(float, origin)), cs, float(vertical_scale),
                      None if floor is None else float(floor), interpolation, nodata)
    if covers is not None:
        check_covers(grid, covers[0], covers[1], f"terrain grid {path}")
    return grid


@lru_cache(maxsize=8)
def _load_grid(path, stamp, origin, cell_size, vertical_scale, floor, interpolation, nodata="refuse") -> ElevationGrid:
    H = read_heights(path, nodata=nodata)
    if floor is not None:
        H = np.maximum(H, floor)
    if not (np.isfinite(vertical_scale) and vertical_scale > 0):
        raise ConfigError(f"terrain grid {path}: vertical_scale must be > 0, got {vertical_scale!r}")
    try:
        return ElevationGrid(H * vertical_scale, origin, cell_size, interpolation)
    except ConfigError as exc:
        raise ConfigError(f"{exc} (file {path})") from None

