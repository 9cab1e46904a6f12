"""Particle swarm optimisation as a metaswarm plugin.

Operators: ``pso_update``, ``personal_best``. Algorithms: ``pso`` (global best, constriction
form, spec A15) and ``pp-pso`` (PSO with PPPIO's predator-prey step), compositions of
registered operators.
"""

from __future__ import annotations

from metaswarm import AlgorithmEntry, hookimpl

from .algorithms import PpPsoParams, PsoParams, build_pp_pso, build_pso
from .operators import OPERATORS, PersonalBest, PsoUpdate, PsoUpdateParams

__all__ = ["PersonalBest", "PpPsoParams", "PsoParams", "PsoUpdate", "PsoUpdateParams", "build_pp_pso", "build_pso"]


@hookimpl
def metaswarm_operators():
    return list(OPERATORS)


@hookimpl
def metaswarm_algorithms():
    return [
        AlgorithmEntry("pso", build_pso, PsoParams, "particle swarm optimisation, global best, constriction form"),
        AlgorithmEntry(
            "pp-pso", build_pp_pso, PpPsoParams,
            "PSO with PPPIO's predator-prey step after every move (a composition of registered operators)",
        ),
    ]
