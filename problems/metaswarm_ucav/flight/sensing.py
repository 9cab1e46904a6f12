"""What a flight's UCAV sees of the zones (:func:`observe`), and the zones as a plan assumed them later.

At take-off the planner knows the scenario's model; later it sees each existing zone's current
center and estimates its velocity from the last observed displacement (the estimator of
:mod:`.simulate`), within its ``sensing_range`` and with ``position_noise``.
"""

from __future__ import annotations

import math

import numpy as np

from ..scenario import Scenario, Zone
from ..truth import World


def observe(world: World, t: float, window: float, prior: Scenario | None = None, *, position=None,
            sensing_range: float | None = None, noise: float = 0.0, seed: int = 0) -> list[Zone]:
    """The zones the planner sees at ``t``: existing zones at their true centers, velocities by
    the estimator (see the module docstring); ``prior`` at ``t = 0``.

    After take-off, with ``sensing_range`` only the zones whose edge lies within that horizontal
    distance of ``position`` are seen; with ``noise`` each observed center (now, and where the
    estimator looked ``w`` earlier) is off by ``N(0, noise²)`` per coordinate, drawn from ``seed``,
    the time and the zone (so a flight stays deterministic)."""
    c_now = world.centers(t)[0]
    exists = world.exists(t)[0]

    def seen_center(i: int, when: float) -> np.ndarray:
        c = world.centers(when)[0, i]
        if noise > 0:
            rng = np.random.default_rng([int(seed), int(round(when * 1e6)), int(i), 7919])
            c = c + rng.normal(0.0, noise, 2)
        return c

    zones = []
    for i in np.flatnonzero(exists):
        prior_zone = t == 0 and prior is not None and i < len(prior.zones)
        if (sensing_range is not None and position is not None and not prior_zone
                and math.hypot(*(c_now[i] - np.asarray(position)[:2])) - world.radius[i] > sensing_range):
            continue
        if prior_zone:
            v = prior.zones[i].velocity
        else:
            t0 = max(t - window, world.appears[i])
            c_i = seen_center(i, t)
            if t - t0 > 0:
                v = tuple(((c_i - seen_center(i, t0)) / (t - t0)).tolist())
            else:
                v = (0.0, 0.0)
            if noise > 0:
                zones.append(Zone.model_construct(center=tuple(c_i.tolist()), radius=float(world.radius[i]),
                                                  velocity=tuple(float(c) for c in v)))
                continue
        zones.append(Zone.model_construct(center=tuple(c_now[i].tolist()), radius=float(world.radius[i]),
                                          velocity=tuple(float(c) for c in v)))
    return zones


def _propagated(zones: list[Zone], dt: float) -> list[Zone]:
    """The zones as a plan assumed them ``dt`` after it was made."""
    return [Zone.model_construct(center=tuple((np.asarray(z.center) + dt * np.asarray(z.velocity)).tolist()),
                                 radius=z.radius, velocity=z.velocity) for z in zones]


def with_margin(zones: list[Zone], margin: float) -> list[Zone]:
    """The zones as the planner models them with a safety ``margin``: each radius ``+ margin``
    (centers and velocities unchanged); ``zones`` themselves when ``margin = 0``."""
    if margin == 0:
        return zones
    return [Zone.model_construct(center=z.center, radius=float(z.radius) + float(margin), velocity=z.velocity)
            for z in zones]
