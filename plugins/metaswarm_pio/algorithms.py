"""The algorithms ``pio`` and ``pppio``, each a composition of the PIO operators.

::

    pio   = phase 1 (share 3/4 of Nc): map_compass → bound → EVALUATE
            phase 2 (the rest):        landmark_halving → bound → EVALUATE
    pppio = map_compass → bound → EVALUATE → parallel_landmark → bound → EVALUATE
            → predator_prey → bound → EVALUATE [→ prey_selection, with greedy acceptance]

``bound`` is the boundary operator chosen by ``boundary`` and ``boundary_velocity``
(random re-initialisation, velocities kept, by default: A2 revised). ``readings = "literal"``
selects the first readings: one ``rand`` per pigeon and clipping (A2, A3).
"""

from __future__ import annotations

from metaswarm import EVALUATE, Optimizer, Phase, Pipeline, Schedule
from metaswarm.blocks.swarm import configured

from metaswarm_predator_prey import PredatorPrey, PreySelection

from .operators import LandmarkHalving, MapCompass, ParallelLandmark
from .params import LITERAL, PioParams, PppioParams

__all__ = ["LITERAL", "PioParams", "PppioParams", "build_pio", "build_pppio"]


def build_pio(p: PioParams) -> Optimizer:
    """Basic PIO (Duan & Qiao 2014; paper Section 3): map and compass, then landmark.

    The planned length ``Nc`` is split ``map_compass_share : rest`` (A18; 150 : 50 of 200).
    The landmark phase halves the population at every iteration, so it spends ``ceil(Np/2)``,
    ``ceil(Np/4)``, …, 1, 1, … FEs per iteration. One ``rand`` reading serves Eqs. 16 and 20.
    """
    bound = p.bound()
    map_compass, landmark = configured(p, MapCompass, LandmarkHalving, shared=("rand",))
    return Optimizer(
        Schedule([Phase(Pipeline(map_compass, bound, EVALUATE), share=p.map_compass_share),
                  Phase(Pipeline(landmark, bound, EVALUATE), share=1.0 - p.map_compass_share)]),
        init=p.initialization(), population_size=p.population_size, planned_iterations=p.planned_iterations,
    )


def build_pppio(p: PppioParams) -> Optimizer:
    """PPPIO (paper Section 4): map and compass, parallel landmark and predator-prey at every iteration.

    Every iteration evaluates the whole population three times: ``3·Np`` FEs. One ``rand``
    reading serves Eqs. 16 and 26.
    """
    bound = p.bound()
    map_compass, landmark, predator = configured(p, MapCompass, ParallelLandmark, PredatorPrey, shared=("rand",))
    accept = (PreySelection(),) if p.acceptance == "greedy" else ()
    return Optimizer(
        Pipeline(
            map_compass, bound, EVALUATE,
            landmark, bound, EVALUATE,
            predator, bound, EVALUATE, *accept,
        ),
        init=p.initialization(), population_size=p.population_size, planned_iterations=p.planned_iterations,
    )
