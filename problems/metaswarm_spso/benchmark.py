"""The SPSO benchmark (Phung & Ha 2021): their scenario, their cost, both representations.

Facts and readings: ``docs/spso.md`` and the spec's items S1–S3.

**Scenario** (:class:`SpsoScenario`, defaults = their scenario 1): the elevation model
``metaswarm_ucav/data/ChrismasTerrain.tif`` (``H[row = y, col = x]``, node ``(1, 1)`` first, negative heights
set to 0), six cylindrical threats ``(x, y, R)``, start ``(200, 100, 150)`` and end
``(800, 800, 150)``, altitudes **above the ground**, ``n = 10`` interior nodes, altitude band
``[z_min, z_max] = [100, 200]`` above ground.

**Cost** (:class:`SpsoCost`) ``F = 5·J1 + 1·J2 + 10·J3 + 1·J4`` over the path
``S, w_1 … w_n, T`` with absolute altitudes ``z_abs = z + H(x, y)``:

- ``J1``: 3D length of the polyline in absolute altitudes;
- ``J2``: per segment and threat, with ``d`` the horizontal point-to-segment distance of the
  threat's centre: ``0`` if ``d > R + size + danger``, ``inf`` if ``d < R + size``, else
  ``R + size + danger − d`` (``size = 1``, ``danger = 10``);
- ``J3``: per interior node, ``inf`` if ``z < 0`` (above ground), else ``|z − (z_max + z_min)/2|``;
- ``J4``: per interior connection, ``|ψ|`` if the horizontal turning angle ``|ψ| > 45°`` plus
  ``|Δθ|`` if the change of climb angle ``|Δθ| > 45°`` (degrees); a zero-length horizontal
  projection is skipped over to the nearest non-zero one (backwards for the first segment,
  forwards for the second), as their code does.

``H`` is read bilinearly by default; their nearest-node reading is ``interpolation = "nearest"``
(S1). Their check against the terrain is at the nodes only (J3); the segments between nodes can
cut through the terrain. :meth:`SpsoCost.under_length` measures that exactly on the bilinear
terrain (S2, :mod:`metaswarm_ucav.terrain.grid`); with ``terrain_check = True`` a path that cuts the
terrain costs ``inf`` like their other collisions; off by default, so that the cost is theirs.

**Representations** (:class:`SpsoProblem`):

- ``"cartesian"``: ``x = [x_1 … x_n, y_1 … y_n, z_1 … z_n]``, bounds the map and the band;
- ``"spherical"`` (their contribution): ``x = [r_1 … r_n, ψ_1 … ψ_n, φ_1 … φ_n]``; node ``k`` is
  ``x_k = x_{k−1} + r cosψ sinφ``, ``y_k = y_{k−1} + r cosψ cosφ``, ``z_k = z_{k−1} + r sinψ``,
  each coordinate clipped to its bounds after each step; ``r ∈ [0, 2·|S − T|/n]``,
  ``ψ ∈ [−π/4, π/4]``, ``φ ∈ [φ_0 − π/4, φ_0 + π/4]``. S3: their ``φ_0 = atan2(dy, dx)``
  (``heading = "theirs"``, default) with their ``sin``/``cos`` order points the middle of the
  ``φ`` range 90° − φ_0 from the x axis (40.6° here; the direction of T is 49.4°, inside the
  range, so decoded paths still head towards T); ``heading = "target"`` uses
  ``φ_0 = atan2(dx, dy)``, which puts T's direction in the middle. The decoding and its inverse
  are :func:`spherical_nodes` and :func:`spherical_vector` (also the ``encoding = "spherical"``
  of ``metaswarm fly``, ``metaswarm_ucav.flight.encoding``).
"""

from __future__ import annotations

import math
from functools import cached_property
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from metaswarm import ConfigError, Problem
from metaswarm_ucav.terrain import ElevationGrid, Interpolation, bundled_elevation_path, load_grid

_STRICT = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

#: Their six threats ``(x, y, R)`` (their z is unused by the cost).
THREATS = ((400.0, 500.0, 80.0), (600.0, 200.0, 70.0), (500.0, 350.0, 80.0),
           (350.0, 200.0, 70.0), (700.0, 550.0, 70.0), (650.0, 750.0, 80.0))

TERM_KEYS = ("total", "J1", "J2", "J3", "J4", "L_under", "cuts_terrain", "finite")


def bundled_terrain_path() -> Path:
    """The SPSO elevation model shipped with the project (``metaswarm_ucav/data/ChrismasTerrain.tif``,
    its licence beside it)."""
    return bundled_elevation_path()


class SpsoScenario(BaseModel):
    """The SPSO benchmark scenario; defaults are their scenario 1 (``CreateModel.m``)."""

    model_config = _STRICT
    terrain: Path | None = Field(None, description="elevation file (.tif, .npy, .npz); default: the bundled model")
    cell_size: float = Field(1.0, gt=0, description="map units per cell")
    origin: tuple[float, float] = Field((1.0, 1.0), description="(x, y) of the node H[0, 0] (theirs: 1-based indices)")
    threats: tuple[tuple[float, float, float], ...] = Field(THREATS, description="threat cylinders (x, y, R)")
    start: tuple[float, float, float] = Field((200.0, 100.0, 150.0), description="S, z above ground")
    end: tuple[float, float, float] = Field((800.0, 800.0, 150.0), description="T, z above ground")
    nodes: int = Field(10, ge=1, le=200, description="n, interior path nodes")
    z_band: tuple[float, float] = Field((100.0, 200.0), description="[z_min, z_max] above ground")
    weights: tuple[float, float, float, float] = Field((5.0, 1.0, 10.0, 1.0), description="b1..b4 of J1..J4")
    drone_size: float = Field(1.0, ge=0, description="added to every threat radius")
    danger_distance: float = Field(10.0, ge=0, description="width of the danger band around a threat (J2)")
    turning_max: float = Field(45.0, ge=0, le=180, description="turning angle above which J4 counts it, degrees")
    climb_max: float = Field(45.0, ge=0, le=180, description="climb-angle change above which J4 counts it, degrees")

    @cached_property
    def grid(self) -> ElevationGrid:
        path = self.terrain if self.terrain is not None else bundled_terrain_path()
        return load_grid(path, origin=self.origin, cell_size=self.cell_size, floor=0.0)


class SpsoCost:
    """``F = Σ b_i J_i`` of a batch of paths ``W (n, p, 3)``, ``z`` above ground (module docstring)."""

    def __init__(self, scenario: SpsoScenario, interpolation: Interpolation = "bilinear", terrain_check: bool = False):
        self.scenario = scenario
        grid = scenario.grid
        self.grid = grid if grid.interpolation == interpolation else grid.with_interpolation(interpolation)
        self.bilinear = grid if grid.interpolation == "bilinear" else grid.with_interpolation("bilinear")
        self.terrain_check = bool(terrain_check)
        t = np.array(scenario.threats, dtype=float).reshape(-1, 3)
        self._tx, self._ty, self._tr = t[:, 0], t[:, 1], t[:, 2]
        self.z_mid = 0.5 * (scenario.z_band[0] + scenario.z_band[1])

    def absolute(self, W: np.ndarray) -> np.ndarray:
        """``W`` with absolute altitudes ``z + H(x, y)`` (on the cost's terrain reading, S1)."""
        A = np.array(W, dtype=float)
        A[..., 2] += self.grid.height(A[..., 0], A[..., 1])
        return A

    def terms(self, W: np.ndarray, *, with_terrain: bool | None = None) -> dict[str, np.ndarray]:
        """Every term of every path; ``L_under`` (S2, exact on the bilinear terrain) when asked for or checked."""
        s = self.scenario
        W = np.asarray(W, dtype=float)
        A = self.absolute(W)
        D = np.diff(A, axis=1)
        J1 = np.sqrt((D * D).sum(axis=2)).sum(axis=1)
        J2 = self._threat_cost(W)
        z = W[:, 1:-1, 2]
        J3 = np.where((z < 0).any(axis=1), np.inf, np.abs(z - self.z_mid).sum(axis=1))
        J4 = self._smoothness(A)
        b1, b2, b3, b4 = s.weights
        with np.errstate(invalid="ignore"):
            total = b1 * J1 + b2 * J2 + b3 * J3 + b4 * J4
        total = np.where(np.isnan(total), np.inf, total)
        out = {"total": total, "J1": J1, "J2": J2, "J3": J3, "J4": J4, "finite": np.isfinite(total)}
        if with_terrain or (with_terrain is None and self.terrain_check):
            # S2: the straight segments between nodes, in absolute altitudes of the bilinear terrain
            B = np.array(W, dtype=float)
            B[..., 2] += self.bilinear.height(B[..., 0], B[..., 1])
            under = self.bilinear.path_under_length(B)
            out["L_under"] = under
            out["cuts_terrain"] = under > 0
            if self.terrain_check:
                out["total"] = np.where(under > 0, np.inf, total)
                out["finite"] = np.isfinite(out["total"])
        return out

    def total(self, W: np.ndarray) -> np.ndarray:
        return self.terms(W)["total"]

    def _threat_cost(self, W: np.ndarray) -> np.ndarray:
        """``J2``: horizontal point-to-segment distances of every threat centre to every segment."""
        s = self.scenario
        P0 = W[:, :-1, None, :2]                                  # (n, m, 1, 2)
        d = W[:, 1:, None, :2] - P0
        c = np.stack([self._tx, self._ty], axis=1)                # (T, 2)
        rel = c - P0                                              # (n, m, T, 2)
        dd = (d * d).sum(axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(dd > 0, (rel * d).sum(axis=-1) / dd, 0.0)
        t = np.clip(t, 0.0, 1.0)
        off = rel - t[..., None] * d
        dist = np.sqrt((off * off).sum(axis=-1))
        inner = self._tr + s.drone_size
        outer = inner + s.danger_distance
        cost = np.where(dist > outer, 0.0, outer - dist)
        cost = np.where(dist < inner, np.inf, cost)
        return cost.sum(axis=(1, 2))

    def _smoothness(self, A: np.ndarray) -> np.ndarray:
        """``J4`` over the interior connections, with zero-length projections skipped (their code)."""
        s = self.scenario
        n, p, _ = A.shape
        m = p - 1
        if m < 2:
            return np.zeros(n)
        proj = np.diff(A[..., :2], axis=1)                        # (n, m, 2)
        nonzero = (proj != 0).any(axis=2)
        idx = np.arange(m)
        back = np.maximum.accumulate(np.where(nonzero, idx, -1), axis=1)          # last non-zero ≤ i
        back = np.where(back < 0, 0, back)
        fwd = np.flip(np.minimum.accumulate(np.flip(np.where(nonzero, idx, m), axis=1), axis=1), axis=1)
        fwd = np.where(fwd >= m, m - 1, fwd)                      # first non-zero ≥ i
        rows = np.arange(n)[:, None]
        s1 = proj[rows, back[:, :-1]]                             # first segment of connection i
        s2 = proj[rows, fwd[:, 1:]]                               # second segment
        dz = np.diff(A[..., 2], axis=1)
        climb1 = np.degrees(np.arctan2(dz[:, :-1], np.hypot(s1[..., 0], s1[..., 1])))
        climb2 = np.degrees(np.arctan2(dz[:, 1:], np.hypot(s2[..., 0], s2[..., 1])))
        cross = s1[..., 0] * s2[..., 1] - s1[..., 1] * s2[..., 0]
        dot = (s1 * s2).sum(axis=-1)
        turn = np.abs(np.degrees(np.arctan2(np.abs(cross), dot)))
        dclimb = np.abs(climb2 - climb1)
        return (np.where(turn > s.turning_max, turn, 0.0) + np.where(dclimb > s.climb_max, dclimb, 0.0)).sum(axis=1)


def spherical_nodes(X: np.ndarray, start, lower, upper) -> np.ndarray:
    """The nodes ``(k, n, 3)`` of a batch of spherical vectors ``X (k, 3n) = [r_1 … r_n, ψ_1 … ψ_n,
    φ_1 … φ_n]`` from ``start``: ``x_k = x_{k−1} + r cosψ sinφ``, ``y_k = y_{k−1} + r cosψ cosφ``,
    ``z_k = z_{k−1} + r sinψ`` (their ``sin``/``cos`` order), each coordinate clipped to
    ``[lower, upper]`` after each step."""
    X = np.asarray(X, dtype=float)
    k, n = X.shape[0], X.shape[1] // 3
    r, psi, phi = X[:, :n], X[:, n:2 * n], X[:, 2 * n:]
    step = np.stack([r * np.cos(psi) * np.sin(phi), r * np.cos(psi) * np.cos(phi), r * np.sin(psi)], axis=2)
    nodes = np.empty((k, n, 3))
    pos = np.broadcast_to(np.asarray(start, dtype=float), (k, 3))
    for j in range(n):   # sequential in the nodes (each clipped after its step), vectorised over paths
        pos = np.clip(pos + step[:, j], lower, upper)
        nodes[:, j] = pos
    return nodes


def spherical_vector(nodes, start, lower, upper) -> np.ndarray:
    """The spherical vector ``[r…, ψ…, φ…]`` of the nodes ``(n, 3)`` reached from ``start`` (the
    inverse of :func:`spherical_nodes` within the bounds): per step ``r`` its length, ``ψ`` its
    elevation, ``φ = atan2(dx, dy)`` moved by whole turns to the nearest of the middle of the
    ``φ`` bounds, each clipped to ``[lower, upper] (3n,)``; a step of length 0 keeps ``ψ`` and ``φ``
    at the middle of their bounds."""
    P = np.asarray(nodes, dtype=float).reshape(-1, 3)
    n = P.shape[0]
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    D = np.diff(np.concatenate([np.asarray(start, dtype=float)[None], P]), axis=0)
    r = np.linalg.norm(D, axis=1)
    mid_psi = 0.5 * (lower[n:2 * n] + upper[n:2 * n])
    mid_phi = 0.5 * (lower[2 * n:] + upper[2 * n:])
    moving = r > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        psi = np.where(moving, np.arcsin(np.clip(D[:, 2] / r, -1.0, 1.0)), mid_psi)
    phi = np.where(moving, np.arctan2(D[:, 0], D[:, 1]), mid_phi)
    phi = phi + 2 * np.pi * np.round((mid_phi - phi) / (2 * np.pi))
    return np.clip(np.concatenate([r, psi, phi]), lower, upper)


class SpsoProblem(Problem):
    """Minimise the SPSO cost over the Cartesian or the spherical vector (module docstring)."""

    def __init__(self, scenario: SpsoScenario | None = None, *, representation: Literal["cartesian", "spherical"] = "spherical",
                 interpolation: Interpolation = "bilinear", terrain_check: bool = False,
                 heading: Literal["theirs", "target"] = "theirs", name: str | None = None):
        scenario = scenario if scenario is not None else SpsoScenario()
        self.scenario = scenario
        self.representation = representation
        self.heading = heading
        self.cost = SpsoCost(scenario, interpolation, terrain_check)
        grid = self.cost.grid
        self.map_lower = np.array([grid.x_range[0], grid.y_range[0], scenario.z_band[0]])
        self.map_upper = np.array([grid.x_range[1], grid.y_range[1], scenario.z_band[1]])
        for label, pt in (("start", scenario.start), ("end", scenario.end)):
            if not (grid.x_range[0] <= pt[0] <= grid.x_range[1] and grid.y_range[0] <= pt[1] <= grid.y_range[1]):
                raise ConfigError(f"SPSO scenario: {label} {pt} lies outside the map {grid.x_range} × {grid.y_range}")
        n = scenario.nodes
        S, T = np.array(scenario.start), np.array(scenario.end)
        if representation == "cartesian":
            lower, upper = np.repeat(self.map_lower, n), np.repeat(self.map_upper, n)
        elif representation == "spherical":
            dx, dy = T[0] - S[0], T[1] - S[1]
            self.phi0 = math.atan2(dy, dx) if heading == "theirs" else math.atan2(dx, dy)
            r_max = 2.0 * float(np.linalg.norm(S - T)) / n
            q = math.pi / 4
            lower = np.concatenate([np.zeros(n), np.full(n, -q), np.full(n, self.phi0 - q)])
            upper = np.concatenate([np.full(n, r_max), np.full(n, q), np.full(n, self.phi0 + q)])
        else:
            raise ConfigError(f"representation must be 'cartesian' or 'spherical', got {representation!r}")
        super().__init__(lower, upper, name=name or f"spso-{representation}",
                         description=f"SPSO benchmark (Phung & Ha 2021), {representation} vector, n = {n}")

    # ------------------------------------------------------------------ encoding
    def polylines(self, X: np.ndarray) -> np.ndarray:
        """Paths ``(k, n + 2, 3)`` (S, the n nodes, T; z above ground) of a batch ``X (k, 3n)``."""
        X = np.asarray(X, dtype=float)
        k, n = X.shape[0], self.scenario.nodes
        W = np.empty((k, n + 2, 3))
        W[:, 0] = self.scenario.start
        W[:, -1] = self.scenario.end
        if self.representation == "cartesian":
            W[:, 1:-1] = X.reshape(k, 3, n).transpose(0, 2, 1)
            return W
        W[:, 1:-1] = spherical_nodes(X, self.scenario.start, self.map_lower, self.map_upper)
        return W

    def decode(self, x) -> np.ndarray:
        """The path ``(n + 2, 3)`` of one decision vector (z above ground)."""
        return self.polylines(np.asarray(x, dtype=float).reshape(1, -1))[0]

    # ------------------------------------------------------------------ cost
    def evaluate(self, X: np.ndarray) -> np.ndarray:
        return self.cost.total(self.polylines(X))

    def terms(self, X) -> dict[str, np.ndarray]:
        """Every term of each row of ``X``, with the exact terrain check (S2)."""
        return self.cost.terms(self.polylines(np.atleast_2d(np.asarray(X, dtype=float))), with_terrain=True)

