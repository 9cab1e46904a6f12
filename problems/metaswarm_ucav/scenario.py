"""Scenario model: terrain, start and target, danger zones, UCAV limits and the path encoding.

A scenario is a pydantic model; every constant of the problem definition is a field with the
default of the spec (``docs/ucav.md`` documents the schema with an example). It loads from
TOML or JSON (:func:`load_scenario`); the three bundled cases ship as TOML files in
``scenarios/`` (:func:`bundled_scenario`).

Derived constants (the raised endpoints of U2, ``L_ST``, ``Z_min``/``Z_max`` of U7, the maximum
length of U6, the heading of Eq. (15)) are computed once per scenario and cached.
"""

from __future__ import annotations

import math
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from metaswarm.base.errors import ConfigError, config_error
from metaswarm.base.io import read_mapping
from metaswarm.base.limits import MAX_MAGNITUDE

from .terrain import SineTerrain, Terrain
from .truth import Truth

BUNDLED = ("case1", "case2", "case3")
#: Bundled scenarios over gridded terrain (real elevation data), beside the paper's cases.
BUNDLED_GRID = ("spso-terrain",)

_STRICT = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

Point2 = tuple[float, float]
Point3 = tuple[float, float, float]


class Zone(BaseModel):
    """A danger zone: a vertical cylinder of infinite height (U3) moving at constant velocity.

    Its center at time ``t`` is ``center + velocity·t``; ``velocity = (0, 0)`` is a fixed zone.
    """

    model_config = _STRICT
    center: Point2 = Field(description="(X, Y) of the center at time 0")
    radius: float = Field(gt=0, description="radius r")
    velocity: Point2 = Field((0.0, 0.0), description="(Vx, Vy), map units per time unit")

    def center_at(self, t) -> np.ndarray:
        """Center position(s) at time(s) ``t``: shape ``(2,)`` or ``(len(t), 2)``."""
        t = np.asarray(t, dtype=float)
        return np.asarray(self.center) + np.multiply.outer(t, np.asarray(self.velocity))


class TerrainSettings(BaseModel):
    """Terrain of Eq. (1), or a height grid (``grid``), the map rectangle and the altitude limits (U1, U7)."""

    model_config = _STRICT
    a: float = Field(0.2, description="constant a of Eq. (1) (U1)")
    b: float = Field(0.1, ge=0, description="constant b of Eq. (1) (U1); >= 0, so that the terrain's curvature is bounded (U12)")
    grid: Path | None = Field(None, description="height grid (.tif, .npy, .npz) instead of Eq. (1); relative to the scenario file")
    cell_size: float = Field(1.0, gt=0, description="grid: map units per cell")
    origin: Point2 = Field((0.0, 0.0), description="grid: (x, y) of the node H[0, 0] (rows are y, columns x)")
    vertical_scale: float = Field(1.0, gt=0, description="grid: heights are multiplied by it")
    interpolation: Literal["bilinear", "nearest"] = Field("bilinear", description="grid: height between the nodes")
    nodata: str | float = Field(
        "refuse", description="grid: no-data cells (NaN/inf, GDAL_NODATA) refused (\"refuse\"), or filled with "
                              "the lowest height (\"lowest\") or with the given height")
    x_range: Point2 = Field((0.0, 100.0), description="map rectangle, x")
    y_range: Point2 = Field((0.0, 110.0), description="map rectangle, y")
    grid_step: float = Field(1.0, gt=0, description="grid for Z_min/Z_max (U7)")
    altitude_margin: float = Field(0.5, ge=0, description="Z_min = grid min − margin, Z_max = grid max + margin (U7)")
    clearance_tolerance: float = Field(1e-9, gt=0, le=1e-3,
                                       description="a dip below the terrain shallower than this counts as touching (U12)")

    @field_validator("nodata")
    @classmethod
    def _nodata(cls, v):
        if isinstance(v, str) and v not in ("refuse", "lowest"):
            raise ValueError(f"must be \"refuse\", \"lowest\" or a height, got {v!r}")
        return v

    @field_validator("x_range", "y_range")
    @classmethod
    def _ordered(cls, v: Point2) -> Point2:
        if not v[0] < v[1]:
            raise ValueError(f"must be (low, high) with low < high, got {v}")
        return v


class UcavSettings(BaseModel):
    """The vehicle: constant speed (U4), minimum turn radius (U5), range as a length factor (U6)."""

    model_config = _STRICT
    speed: float = Field(1.0, gt=0, description="constant speed (U4)")
    min_turn_radius: float = Field(4.0, ge=0, description="smallest fillet radius a connection may need (U5)")
    max_length_factor: float = Field(1.5, ge=1, description="max_length = factor · L_ST (U6)")


class Scenario(BaseModel):
    """A UCAV path-planning scenario. Field defaults are those of the spec (and of ``case1``
    except for its zones)."""

    model_config = _STRICT
    name: str = Field("custom", description="short name, used in figures and file names")
    description: str = ""
    start: Point3 = Field((10.0, 16.0, 0.0), description="S; an altitude below the terrain is raised to it (U2)")
    target: Point3 = Field((55.0, 100.0, 0.0), description="T; raised like S (U2)")
    terrain: TerrainSettings = TerrainSettings()
    zones: tuple[Zone, ...] = Field((), description="danger zones")
    ucav: UcavSettings = UcavSettings()
    penalty: float = Field(5.0, gt=3, description="penalty constant P; must exceed 3, the worst feasible cost")
    waypoints: int = Field(10, ge=1, le=1000, description="D, interior waypoints of the decision vector")
    lateral_range: float = Field(30.0, gt=0, description="bounds of the lateral offsets y'_k (U9)")
    truth: Truth | None = Field(None, description="how the zones really move in a flight (metaswarm fly); None: as modelled")

    @model_validator(mode="after")
    def _geometry(self) -> "Scenario":
        t = self.terrain
        sizes = [("start", self.start), ("target", self.target), ("terrain.x_range", t.x_range),
                 ("terrain.y_range", t.y_range), ("terrain.altitude_margin", (t.altitude_margin,)),
                 ("terrain.origin", t.origin), ("terrain.cell_size", (t.cell_size,)),
                 ("terrain.a", (t.a,)), ("terrain.b", (t.b,)), ("terrain.vertical_scale", (t.vertical_scale,)),
                 ("lateral_range", (self.lateral_range,))]
        for i, zone in enumerate(self.zones, start=1):
            sizes += [(f"zone {i} center", zone.center), (f"zone {i} radius", (zone.radius,)),
                      (f"zone {i} velocity", zone.velocity)]
        for label, values in sizes:
            if any(abs(v) > MAX_MAGNITUDE for v in values):
                shown = tuple(values) if len(values) > 1 else values[0]
                raise ValueError(f"{label} = {shown}: values beyond ±{MAX_MAGNITUDE:g} are not supported")
        (xs, ys, _), (xt, yt, _) = self.start, self.target
        if xs == xt and ys == yt:
            raise ValueError(
                f"start {self.start} and target {self.target} coincide horizontally; the path needs a direction S'T'"
            )
        for label, (x, y, _) in (("start", self.start), ("target", self.target)):
            for i, zone in enumerate(self.zones, start=1):
                dist = math.hypot(x - zone.center[0], y - zone.center[1])
                if dist < zone.radius:
                    raise ValueError(
                        f"{label} ({x:g}, {y:g}) is inside zone {i} at time 0 "
                        f"(distance {dist:.4g} < radius {zone.radius:g})"
                    )
        z_min, z_max = self.z_limits
        if not (abs(z_min) <= MAX_MAGNITUDE and abs(z_max) <= MAX_MAGNITUDE):
            raise ValueError(f"the terrain's heights over the map rectangle give Z_min = {z_min:g} and Z_max = "
                             f"{z_max:g}: altitudes beyond ±{MAX_MAGNITUDE:g} (or not numbers) are not supported")
        if not z_min < z_max:
            raise ValueError(f"Z_min = Z_max = {z_min:g}: the terrain is flat over the map rectangle and "
                             f"altitude_margin = {t.altitude_margin:g} does not separate them")
        return self

    # ------------------------------------------------------------------ derived constants
    # (cached values are floats and tuples, so that pydantic's equality keeps working)
    @property
    def start_point(self) -> np.ndarray:
        """S with its altitude raised to the terrain when below it (U2)."""
        return np.array(self._endpoints[0])

    @property
    def target_point(self) -> np.ndarray:
        """T with its altitude raised to the terrain when below it (U2)."""
        return np.array(self._endpoints[1])

    @cached_property
    def _endpoints(self) -> tuple[Point3, Point3]:
        def raised(p: Point3) -> Point3:
            ground = float(self.terrain_model.height(p[0], p[1]))
            return (float(p[0]), float(p[1]), max(float(p[2]), ground))

        return raised(self.start), raised(self.target)

    @cached_property
    def terrain_model(self) -> Terrain:
        """The :class:`~.terrain.Terrain` the ``[terrain]`` table describes: Eq. (1) (U1), or the
        height grid of ``grid`` (:class:`~.terrain.GridTerrain`)."""
        t = self.terrain
        if t.grid is None:
            return SineTerrain(t.a, t.b)
        from .terrain import GridTerrain, load_grid

        return GridTerrain(load_grid(t.grid, origin=t.origin, cell_size=t.cell_size,
                                     vertical_scale=t.vertical_scale, interpolation=t.interpolation,
                                     nodata=t.nodata, covers=(t.x_range, t.y_range)))

    @cached_property
    def straight_length(self) -> float:
        """``L_ST``: 3D distance from S to T after U2."""
        return float(np.linalg.norm(self.target_point - self.start_point))

    @cached_property
    def z_limits(self) -> tuple[float, float]:
        """``(Z_min, Z_max)`` of U7."""
        t = self.terrain
        low, high = self.terrain_model.height_range(t.x_range, t.y_range, t.grid_step)
        return low - t.altitude_margin, high + t.altitude_margin

    @cached_property
    def max_length(self) -> float:
        """Range of the UCAV: ``max_length_factor · L_ST`` (U6)."""
        return self.ucav.max_length_factor * self.straight_length

    @cached_property
    def heading(self) -> float:
        """``θ = atan2(y_T − y_S, x_T − x_S)`` of Eq. (15)."""
        return math.atan2(self.target[1] - self.start[1], self.target[0] - self.start[0])

    @cached_property
    def horizontal_length(self) -> float:
        """``L' = |S'T'|``, the horizontal distance from S to T."""
        return math.hypot(self.target[0] - self.start[0], self.target[1] - self.start[1])

    @property
    def zone_arrays(self) -> np.ndarray:
        """Zones as a ``(5, n_zones)`` array of rows ``X, Y, r, Vx, Vy``."""
        rows = [[z.center[0], z.center[1], z.radius, z.velocity[0], z.velocity[1]] for z in self.zones]
        return np.array(rows, dtype=float).reshape(-1, 5).T.copy()

    def with_overrides(self, **values: Any) -> "Scenario":
        """A validated copy with some top-level fields replaced (e.g. ``waypoints=12``)."""
        values = {k: v for k, v in values.items() if v is not None}
        if not values:
            return self
        return scenario_from_mapping({**self.model_dump(), **values}, f"scenario {self.name}")


def scenario_from_mapping(data: dict[str, Any], source: str = "scenario") -> Scenario:
    """Validate a mapping into a :class:`Scenario`; a :class:`ConfigError` names the bad field
    (or, for the checks across fields, says what is wrong)."""
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        whole = [e for e in exc.errors() if not e.get("loc")]
        if not whole:
            raise config_error(source, exc) from None
        message = "; ".join(f"{source}: {e['msg'].removeprefix('Value error, ')}" for e in whole)
        raise ConfigError(message) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario from a TOML (``.toml``) or JSON file; a relative ``[terrain] grid`` is
    taken relative to the file."""
    path = Path(path)
    data = read_mapping(path)
    terrain = data.get("terrain") if isinstance(data, dict) else None
    if isinstance(terrain, dict) and isinstance(terrain.get("grid"), str) and not Path(terrain["grid"]).is_absolute():
        data = {**data, "terrain": {**terrain, "grid": str((path.parent / terrain["grid"]).resolve())}}
    return scenario_from_mapping(data, f"scenario {path}")


@lru_cache(maxsize=None)
def bundled_scenario(name: str) -> Scenario:
    """One of the bundled scenarios: ``case1`` (every zone moves), ``case2`` (one fixed), ``case3``
    (all fixed), or ``spso-terrain`` (the SPSO elevation model, moving zones)."""
    if name not in BUNDLED + BUNDLED_GRID:
        raise ConfigError(f"unknown bundled scenario '{name}'; known: {', '.join(BUNDLED + BUNDLED_GRID)}")
    with resources.as_file(resources.files(__package__) / "scenarios" / f"{name}.toml") as path:
        return load_scenario(path)
