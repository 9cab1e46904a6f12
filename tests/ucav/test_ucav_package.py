"""The layout of ``metaswarm_ucav``: what may import what (the package docstring), and the names
importable from ``metaswarm_ucav.terrain`` and from the gridded terrain's former module."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import metaswarm_ucav

PACKAGE = Path(metaswarm_ucav.__file__).resolve().parent


def imported_modules(path: Path) -> set[str]:
    """Absolute names of the ``metaswarm_ucav`` modules that ``path`` imports (anywhere in it)."""
    parts = ["metaswarm_ucav", *path.relative_to(PACKAGE).with_suffix("").parts]
    if parts[-1] == "__init__":
        parts.pop()
    package = parts if path.name == "__init__.py" else parts[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            name = ".".join(base + ([node.module] if node.module else []))
            found |= {name} | {f"{name}.{alias.name}" for alias in node.names}
        elif isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
    return {name for name in found if name.split(".")[0] == "metaswarm_ucav"}


def test_the_import_reader_resolves_relative_imports():
    names = imported_modules(PACKAGE / "output" / "report.py")
    assert "metaswarm_ucav.cost" in names and "metaswarm_ucav.output.figures" in names


def test_the_terrain_imports_nothing_of_the_rest_of_the_package():
    for path in sorted((PACKAGE / "terrain").glob("*.py")):
        outside = {n for n in imported_modules(path) if not n.startswith("metaswarm_ucav.terrain")}
        assert not outside, f"{path.name} imports {sorted(outside)}"


def test_only_the_output_the_flight_and_the_plugin_hooks_import_the_output():
    allowed = {PACKAGE / "__init__.py"} | set((PACKAGE / "output").glob("*.py")) | set((PACKAGE / "flight").glob("*.py"))
    checked = 0
    for path in sorted(PACKAGE.rglob("*.py")):
        if path in allowed:
            continue
        checked += 1
        output = {n for n in imported_modules(path) if n.startswith("metaswarm_ucav.output")}
        assert not output, f"{path.relative_to(PACKAGE)} imports {sorted(output)}"
    assert checked >= 15


#: Every name ``from metaswarm_ucav.terrain import …`` gave when the terrain was one module, and
#: the gridded terrain's public names.
TERRAIN_NAMES = ["Terrain", "SineTerrain", "height", "height_f32", "fast_error_bound", "grid_axis", "_Layout",
                 "_share_sum", "_negative_fraction", "_interpolation_error", "_FLOAT32_REACH", "_F32", "_EPS32"]
GRID_NAMES = ["ElevationGrid", "GridTerrain", "Interpolation", "LEVELS", "BLOCK", "read_heights",
              "bundled_elevation_path", "load_grid", "grid_height", "cell_coefficients", "block_bounds",
              "segment_under_length"]


@pytest.mark.parametrize("module, names", [("metaswarm_ucav.terrain", TERRAIN_NAMES + GRID_NAMES)])
def test_the_former_names_still_import(module, names):
    imported = importlib.import_module(module)
    missing = [name for name in names if not hasattr(imported, name)]
    assert not missing


def test_the_grid_lives_in_the_terrain_subpackage():
    from metaswarm_ucav import terrain

    assert terrain.ElevationGrid is terrain.grid.ElevationGrid
    assert terrain.load_grid is terrain.grid_io.load_grid
    assert terrain.bundled_elevation_path().is_file()
