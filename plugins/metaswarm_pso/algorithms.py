"""The algorithms ``pso`` and ``pp-pso``, compositions of the PSO operators (and predator-prey).

::

    pso    = pso_update → bound → EVALUATE → personal_best
    pp-pso = pso_update → bound → EVALUATE → personal_best
             → predator_prey → bound → EVALUATE → personal_best

``pp-pso`` is PSO with PPPIO's predator-prey step (Eqs. 21–22) after every move: nothing but
a different composition of registered operators, the same one ``examples/pp-pso.toml``
assembles in a run file.
"""

from __future__ import annotations

from metaswarm import EVALUATE, Optimizer, Pipeline
from metaswarm.blocks.swarm import VelocitySwarmParams, configured
from metaswarm_predator_prey import PredatorPrey, PredatorPreyParams, PreySelection

from .operators import PersonalBest, PsoUpdate, PsoUpdateParams


class PsoParams(PsoUpdateParams, VelocitySwarmParams):
    """Global-best PSO (A15): ``w = 0.7298``, ``c1 = c2 = 1.49618``, clamp ``0.2·(ub − lb)``; ``Np = 150``.

    Boundary handling as for every algorithm (A2 revised: random re-initialisation);
    ``readings = "literal"`` clips.
    """


class PpPsoParams(PsoUpdateParams, PredatorPreyParams, VelocitySwarmParams):
    """PSO with predator-prey: the PSO defaults and ``ρ = 0.05`` (A14)."""


def build_pso(p: PsoParams) -> Optimizer:
    """Global-best PSO, constriction form (A15); ``Np`` FEs per iteration."""
    (update,) = configured(p, PsoUpdate)
    return Optimizer(
        Pipeline(update, p.bound(), EVALUATE, PersonalBest()),
        init=p.initialization(), population_size=p.population_size, planned_iterations=p.planned_iterations,
    )


def build_pp_pso(p: PpPsoParams) -> Optimizer:
    """PSO followed by predator-prey at every iteration; ``2·Np`` FEs per iteration."""
    bound = p.bound()
    best = PersonalBest()
    update, predator = configured(p, PsoUpdate, PredatorPrey)
    accept = (PreySelection(),) if p.acceptance == "greedy" else ()
    return Optimizer(
        Pipeline(
            update, bound, EVALUATE, best,
            predator, bound, EVALUATE, *accept, best,
        ),
        init=p.initialization(), population_size=p.population_size, planned_iterations=p.planned_iterations,
    )
