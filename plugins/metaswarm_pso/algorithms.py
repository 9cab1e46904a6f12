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

from metaswarm import EVALUATE, Optimizer, Pipeline, boundary_operator
from metaswarm.params import SwarmParams, configured
from metaswarm_pio import PredatorPrey, PredatorPreyParams

from .operators import PersonalBest, PsoUpdate, PsoUpdateParams


class PsoParams(PsoUpdateParams, SwarmParams):
    """Global-best PSO (A15): ``w = 0.7298``, ``c1 = c2 = 1.49618``, clamp ``0.2·(ub − lb)``; ``Np = 150``."""


class PpPsoParams(PsoUpdateParams, PredatorPreyParams, SwarmParams):
    """PSO with predator-prey: the PSO defaults and ``ρ = 0.05`` (A14)."""


def _pso_steps(p: PsoUpdateParams, bound, best: PersonalBest) -> Pipeline:
    return Pipeline(configured(PsoUpdate, p), bound, EVALUATE, best)


def build_pso(p: PsoParams) -> Optimizer:
    """Global-best PSO, constriction form (A15); ``Np`` FEs per iteration."""
    bound = boundary_operator(p.boundary)
    return Optimizer(
        _pso_steps(p, bound, PersonalBest()),
        population_size=p.population_size, planned_iterations=p.planned_iterations,
    )


def build_pp_pso(p: PpPsoParams) -> Optimizer:
    """PSO followed by predator-prey at every iteration; ``2·Np`` FEs per iteration."""
    bound = boundary_operator(p.boundary)
    best = PersonalBest()
    return Optimizer(
        Pipeline(
            _pso_steps(p, bound, best),
            configured(PredatorPrey, p), bound, EVALUATE, best,
        ),
        population_size=p.population_size, planned_iterations=p.planned_iterations,
    )
