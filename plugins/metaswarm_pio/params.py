"""The hyperparameters of ``pio`` and ``pppio``: what ``metaswarm describe`` shows, importable
without the engine (the builders, :mod:`metaswarm_pio.algorithms`, are imported on the first build).
"""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import Field

from metaswarm.blocks.swarm import VelocitySwarmParams

from metaswarm_predator_prey.operators import PredatorPreyParams

from .operators import LandmarkHalvingParams, MapCompassParams, ParallelLandmarkParams

#: The first readings of the paper (spec A2, A3): scalar ``rand`` per pigeon, clipping.
LITERAL = {"boundary": "clip", "rand": "per_individual"}


class PioParams(MapCompassParams, LandmarkHalvingParams, VelocitySwarmParams):
    """Basic PIO: ``Np = 150``, ``R = 0.2``, ``Nc1 : Nc2 = 150 : 50`` of ``Nc = 200`` (A7, A18)."""

    reading_sets: ClassVar[dict[str, dict[str, Any]]] = {"default": {}, "literal": LITERAL}

    map_compass_share: float = Field(
        0.75, gt=0, lt=1, description="share of the planned iterations Nc spent in the map and compass phase (A18)"
    )


class PppioParams(MapCompassParams, ParallelLandmarkParams, PredatorPreyParams, VelocitySwarmParams):
    """PPPIO: ``Np = 150``, ``R = 0.2``, ``c = 0.5``, ``s = 0.2``, ``ρ = 0.05``, ``Nc = 200`` (A8, A14)."""

    reading_sets: ClassVar[dict[str, dict[str, Any]]] = {"default": {}, "literal": LITERAL}
