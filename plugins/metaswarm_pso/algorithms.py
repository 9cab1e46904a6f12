"""The algorithms ``pso``, ``pp-pso`` and ``spso``, compositions of the PSO operators (and predator-prey).

::

    pso    = pso_update → bound → EVALUATE → personal_best
    pp-pso = pso_update → bound → EVALUATE → personal_best
             → predator_prey → bound → EVALUATE → personal_best

``pp-pso`` is PSO with PPPIO's predator-prey step (Eqs. 21–22) after every move: nothing but
a different composition of registered operators, the same one ``examples/pp-pso.toml``
assembles in a run file. ``spso`` is composed of SPSO's operators (:mod:`metaswarm_pso.spso`).
"""

from __future__ import annotations

from metaswarm import EVALUATE, Optimizer, Pipeline
from metaswarm.blocks.swarm import configured
from metaswarm.core.initialization import UniformInit
from metaswarm_predator_prey import PredatorPrey, PreySelection

from .operators import PersonalBest, PsoUpdate
from .params import PpPsoParams, PsoParams
from .spso import MirrorVelocity, RedrawIfNoneFinite, SpsoParams, SpsoUpdate

__all__ = ["PpPsoParams", "PsoParams", "build_pp_pso", "build_pso", "build_spso"]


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


def build_spso(p: SpsoParams) -> Optimizer:
    """SPSO: ``spso_update → mirror_velocity → EVALUATE → personal_best``; ``Np`` FEs per iteration."""
    init = Pipeline(UniformInit(population_size=p.population_size, velocity_scale=0.0), EVALUATE,
                    *[Pipeline(RedrawIfNoneFinite(), EVALUATE) for _ in range(p.init_rounds)])
    (update,) = configured(p, SpsoUpdate)
    return Optimizer(
        Pipeline(update, MirrorVelocity(), EVALUATE, PersonalBest()),
        init=init, population_size=p.population_size, planned_iterations=p.planned_iterations,
    )
