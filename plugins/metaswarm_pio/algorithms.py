"""The algorithms ``pio`` and ``pppio``, each a composition of the PIO operators.

::

    pio   = phase 1 (share 3/4 of Nc): map_compass → bound → EVALUATE
            phase 2 (the rest):        landmark_halving → bound → EVALUATE
    pppio = map_compass → bound → EVALUATE → parallel_landmark → bound → EVALUATE
            → predator_prey → bound → EVALUATE

``bound`` is the boundary operator chosen by ``boundary`` (``clip`` by default, A2).
"""

from __future__ import annotations

from pydantic import Field

from metaswarm import EVALUATE, Optimizer, Phase, Pipeline, Schedule, boundary_operator
from metaswarm.params import SwarmParams, configured

from .operators import (
    LandmarkHalving, MapCompass, MapCompassParams, ParallelLandmark, ParallelLandmarkParams, PredatorPrey,
    PredatorPreyParams,
)

class PioParams(MapCompassParams, SwarmParams):
    """Basic PIO: ``Np = 150``, ``R = 0.2``, ``Nc1 : Nc2 = 150 : 50`` of ``Nc = 200`` (A7, A18)."""

    map_compass_share: float = Field(
        0.75, gt=0, lt=1, description="share of the planned iterations Nc spent in the map and compass phase (A18)"
    )


class PppioParams(MapCompassParams, ParallelLandmarkParams, PredatorPreyParams, SwarmParams):
    """PPPIO: ``Np = 150``, ``R = 0.2``, ``c = 0.5``, ``s = 0.2``, ``ρ = 0.05``, ``Nc = 200`` (A8, A14)."""


def build_pio(p: PioParams) -> Optimizer:
    """Basic PIO (Duan & Qiao 2014; paper Section 3): map and compass, then landmark.

    The planned length ``Nc`` is split ``map_compass_share : rest`` (A18; 150 : 50 of 200).
    The landmark phase halves the population at every iteration, so it spends ``ceil(Np/2)``,
    ``ceil(Np/4)``, …, 1, 1, … FEs per iteration.
    """
    bound = boundary_operator(p.boundary)
    map_and_compass = Pipeline(configured(MapCompass, p), bound, EVALUATE)
    landmark = Pipeline(LandmarkHalving(), bound, EVALUATE)
    return Optimizer(
        Schedule([Phase(map_and_compass, share=p.map_compass_share), Phase(landmark, share=1.0 - p.map_compass_share)]),
        population_size=p.population_size, planned_iterations=p.planned_iterations,
    )


def build_pppio(p: PppioParams) -> Optimizer:
    """PPPIO (paper Section 4): map and compass, parallel landmark and predator-prey at every iteration.

    Every iteration evaluates the whole population three times: ``3·Np`` FEs.
    """
    bound = boundary_operator(p.boundary)
    return Optimizer(
        Pipeline(
            configured(MapCompass, p), bound, EVALUATE,
            configured(ParallelLandmark, p), bound, EVALUATE,
            configured(PredatorPrey, p), bound, EVALUATE,
        ),
        population_size=p.population_size, planned_iterations=p.planned_iterations,
    )
