"""The true world of a flight: how the danger zones really move, which may differ from the plan's model.

A scenario's zones move at constant velocity (U3); that is what a planner assumes. A
:class:`Truth` says what actually happens during a flight:

- per scenario zone (:class:`ZoneTruth`, ``zone`` counts from 1): velocity changes at given times
  (a turn, a speed-up) and seeded velocity noise;
- pop-up zones (:class:`PopUpZone`) that do not exist before ``appears_at`` and then move like
  the others.

Velocity noise: time is cut into intervals of ``noise_interval``; in each, a zone's velocity is
its scheduled velocity plus a draw of ``N(0, noise²)`` per component, from a generator seeded
by ``seed`` and the zone's index. The true center is the integral of the true velocity, so every
zone moves piecewise linearly and a truth is deterministic.

A truth loads from TOML/JSON (:func:`load_truth`) or stands in a scenario file as a ``[truth]``
table; :func:`truth_from_mapping` validates either. ``docs/flight.md`` documents the schema.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from metaswarm.base.errors import ConfigError, config_error
from metaswarm.base.io import read_mapping
from metaswarm.base.limits import MAX_MAGNITUDE, check_memory

_STRICT = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

Point2 = tuple[float, float]


class VelocityChange(BaseModel):
    """From ``time`` on, the zone's scheduled velocity is ``velocity``."""

    model_config = _STRICT
    time: float = Field(ge=0, description="time of the change")
    velocity: Point2 = Field(description="(Vx, Vy) from then on")


def _ordered_changes(changes: tuple[VelocityChange, ...]) -> tuple[VelocityChange, ...]:
    times = [c.time for c in changes]
    if any(b <= a for a, b in zip(times, times[1:])):
        raise ValueError(f"changes must be in increasing order of time, got times {times}")
    return changes


class ZoneTruth(BaseModel):
    """How scenario zone ``zone`` (1-based) really moves."""

    model_config = _STRICT
    zone: int = Field(ge=1, description="index of the scenario zone, from 1")
    changes: tuple[VelocityChange, ...] = Field((), description="velocity changes, in time order")
    noise: float = Field(0.0, ge=0, description="std of the velocity noise per component")

    @field_validator("changes")
    @classmethod
    def _ordered(cls, v: tuple[VelocityChange, ...]) -> tuple[VelocityChange, ...]:
        return _ordered_changes(v)


class PopUpZone(BaseModel):
    """A danger zone that appears at ``appears_at`` (centered at ``center`` then) and moves from there."""

    model_config = _STRICT
    appears_at: float = Field(ge=0, description="time at which the zone appears")
    center: Point2 = Field(description="(X, Y) of the center when it appears")
    radius: float = Field(gt=0, description="radius r")
    velocity: Point2 = Field((0.0, 0.0), description="(Vx, Vy) from its appearance on")
    changes: tuple[VelocityChange, ...] = Field((), description="later velocity changes, in time order")
    noise: float = Field(0.0, ge=0, description="std of the velocity noise per component")

    @field_validator("changes")
    @classmethod
    def _ordered(cls, v: tuple[VelocityChange, ...]) -> tuple[VelocityChange, ...]:
        return _ordered_changes(v)


class Truth(BaseModel):
    """The true zone motion of a flight (see the module docstring)."""

    model_config = _STRICT
    name: str = Field("truth", description="short name, used in reports")
    description: str = ""
    zones: tuple[ZoneTruth, ...] = Field((), description="true motion of scenario zones (others move as modelled)")
    popups: tuple[PopUpZone, ...] = Field((), description="zones that appear during the flight")
    noise_interval: float = Field(1.0, gt=0, description="length of the intervals of constant velocity noise")
    seed: int = Field(0, ge=0, description="seed of the velocity noise")

    @field_validator("zones")
    @classmethod
    def _distinct(cls, v: tuple[ZoneTruth, ...]) -> tuple[ZoneTruth, ...]:
        seen = [z.zone for z in v]
        if len(set(seen)) != len(seen):
            raise ValueError(f"each zone may appear once, got zone indices {seen}")
        return v

    @model_validator(mode="after")
    def _sizes(self) -> "Truth":
        """Times, positions, velocities and noise beyond ±:data:`~metaswarm.base.limits.MAX_MAGNITUDE`
        are refused, as a scenario's are."""
        def walk(value, where):
            if isinstance(value, dict):
                for key, item in value.items():
                    walk(item, f"{where}.{key}" if where else key)
            elif isinstance(value, (list, tuple)):
                for i, item in enumerate(value):
                    walk(item, f"{where}.{i}")
            elif isinstance(value, (int, float)) and not isinstance(value, bool) and where != "seed":
                if abs(value) > MAX_MAGNITUDE:
                    raise ValueError(f"{where} = {value:g}: values beyond ±{MAX_MAGNITUDE:g} are not supported")

        walk(self.model_dump(include={"zones", "popups", "noise_interval"}), "")
        return self


def truth_from_mapping(data: Any, source: str = "truth") -> Truth:
    """Validate a mapping into a :class:`Truth`; a :class:`ConfigError` names the bad field."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a table, got {type(data).__name__}")
    try:
        return Truth.model_validate(data)
    except ValidationError as exc:
        raise config_error(source, exc) from None


def load_truth(path: str | Path) -> Truth:
    """Read a truth from a TOML or JSON file (a whole file, or the ``[truth]`` table of a scenario file)."""
    path = Path(path)
    data = read_mapping(path)
    if "truth" in data and isinstance(data["truth"], dict) and "zones" not in data:
        data = data["truth"]
    return truth_from_mapping(data, f"truth {path}")


class World:
    """The true zones of a scenario under a truth: centers at any time, and which zones exist.

    Zones are numbered as the scenario's, then the pop-ups in order. ``centers(t)`` gives an
    array ``(len(t), n, 2)``, ``exists(t)`` a boolean ``(len(t), n)`` (a scenario zone always
    exists; a pop-up from ``appears_at`` on). ``horizon`` bounds the noise draws: past it a
    zone keeps its last velocity.
    """

    def __init__(self, scenario, truth: Truth | None = None, horizon: float | None = None):
        truth = truth if truth is not None else Truth()
        n = len(scenario.zones)
        for zt in truth.zones:
            if zt.zone > n:
                raise ConfigError(f"truth '{truth.name}': zone {zt.zone} does not exist; the scenario "
                                  f"'{scenario.name}' has {n} zone{'s' if n != 1 else ''}")
        if horizon is None:
            horizon = 4.0 * scenario.max_length / scenario.ucav.speed
        self.truth = truth
        self.horizon = float(horizon)
        by_index = {zt.zone - 1: zt for zt in truth.zones}
        self.radius = np.array([z.radius for z in scenario.zones] + [p.radius for p in truth.popups], dtype=float)
        self.appears = np.array([0.0] * n + [p.appears_at for p in truth.popups], dtype=float)
        self._tracks = []
        for i, zone in enumerate(scenario.zones):
            zt = by_index.get(i)
            self._tracks.append(self._track(i, 0.0, zone.center, zone.velocity,
                                            zt.changes if zt else (), zt.noise if zt else 0.0))
        for j, p in enumerate(truth.popups):
            self._tracks.append(self._track(n + j, p.appears_at, p.center, p.velocity, p.changes, p.noise))

    @property
    def zone_count(self) -> int:
        return self.radius.shape[0]

    def _track(self, index, t0, center, velocity, changes, noise):
        """Breakpoint times ``T (k,)``, positions there ``P (k, 2)`` and velocities after them ``V (k, 2)``."""
        times = {float(t0)} | {float(c.time) for c in changes if c.time > t0}
        if noise > 0:
            step = self.truth.noise_interval
            count = max(self.horizon - t0, 0.0) / step + 1
            # the breakpoints, their set, positions, velocities and noise: some 100 bytes each
            check_memory(100.0 * count, f"truth '{self.truth.name}': the velocity noise of zone {index + 1} "
                                        f"(noise_interval = {step:g} over a horizon of {self.horizon:g}: "
                                        f"{count:,.0f} intervals)")
            times |= set(np.arange(np.ceil(t0 / step) * step, self.horizon, step).tolist())
        T = np.array(sorted(times))
        scheduled = np.tile(np.asarray(velocity, dtype=float), (T.size, 1))
        for c in changes:
            scheduled[T >= c.time] = c.velocity
        if noise > 0:
            rng = np.random.default_rng([self.truth.seed, index])
            scheduled = scheduled + rng.normal(0.0, noise, scheduled.shape)
        P = np.empty_like(scheduled)
        P[0] = center
        if T.size > 1:
            P[1:] = center + np.cumsum(scheduled[:-1] * np.diff(T)[:, None], axis=0)
        return T, P, scheduled

    def centers(self, t) -> np.ndarray:
        """True centers ``(len(t), n, 2)`` at times ``t`` (a pop-up before it appears: where it will appear)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, self.zone_count, 2))
        for i, (T, P, V) in enumerate(self._tracks):
            k = np.clip(np.searchsorted(T, t, side="right") - 1, 0, None)
            dt = np.maximum(t - T[k], 0.0)
            out[:, i] = P[k] + V[k] * dt[:, None]
        return out

    def exists(self, t) -> np.ndarray:
        """Which zones exist at times ``t``: ``(len(t), n)``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return t[:, None] >= self.appears[None, :]

    def inside(self, t, xy) -> np.ndarray:
        """Whether points ``xy (len(t), 2)`` at times ``t`` are inside an existing zone (U3, U10)."""
        c = self.centers(t)
        d2 = ((np.asarray(xy, dtype=float)[:, None, :] - c) ** 2).sum(axis=2)
        return ((d2 < self.radius[None, :] ** 2) & self.exists(t)).any(axis=1)
