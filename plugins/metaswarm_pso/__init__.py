"""Particle swarm optimisation as a metaswarm plugin.

Operators: ``pso_update``, ``personal_best``, and SPSO's ``spso_update``, ``mirror_velocity``,
``redraw_if_none_finite``. Algorithms: ``pso`` (global best, constriction form, spec A15),
``pp-pso`` (PSO with PPPIO's predator-prey step) and ``spso`` (Phung & Ha 2021; PSO with their
damping, clamp, velocity mirroring and initialisation), compositions of registered operators.
"""

from __future__ import annotations

from metaswarm import AlgorithmEntry, hookimpl
from metaswarm.registry.entries import DeferredBuild

from .operators import OPERATORS, PersonalBest, PsoUpdate, PsoUpdateParams
from .params import PpPsoParams, PsoParams
from .spso import OPERATORS as SPSO_OPERATORS
from .spso import SpsoParams

#: The plugins this one builds on (entry-point names): pp-pso composes the predator-prey operators.
METASWARM_REQUIRES = ("predator-prey",)

__all__ = ["PersonalBest", "PpPsoParams", "PsoParams", "PsoUpdate", "PsoUpdateParams"]


def __getattr__(name: str):
    # the builders compose the engine's pipelines: imported on first use, not with the plugin
    # (so not in __all__)
    if name in ("build_pso", "build_pp_pso", "build_spso"):
        from . import algorithms

        return getattr(algorithms, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@hookimpl
def metaswarm_operators():
    return [*OPERATORS, *SPSO_OPERATORS]


@hookimpl
def metaswarm_algorithms():
    return [
        AlgorithmEntry("pso", DeferredBuild("metaswarm_pso.algorithms", "build_pso"), PsoParams,
                       "particle swarm optimisation, global best, constriction form"),
        AlgorithmEntry(
            "pp-pso", DeferredBuild("metaswarm_pso.algorithms", "build_pp_pso"), PpPsoParams,
            "PSO with PPPIO's predator-prey step after every move (a composition of registered operators)",
        ),
        AlgorithmEntry("spso", DeferredBuild("metaswarm_pso.algorithms", "build_spso"), SpsoParams,
                       "SPSO (Phung & Ha 2021): PSO with damped inertia, velocity mirroring, redrawn initialisation"),
    ]

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "operators": {
        'pso_update': 'PSO velocity (inertia, personal and global pull, clamp) and position update (A15)',
        'personal_best': "keep each particle's best position and cost (put after every evaluation)",
        'spso_update': 'PSO velocity and position update with damped inertia w·w_damp^(t-1) (SPSO)',
        'mirror_velocity': 'reverse the velocity of components that left the box, then clip them (SPSO)',
        'redraw_if_none_finite': 'redraw the whole population uniformly when no cost is finite (SPSO initialisation)',
    },
    "algorithms": {
        'pso': 'particle swarm optimisation, global best, constriction form',
        'pp-pso': "PSO with PPPIO's predator-prey step after every move (a composition of registered operators)",
        'spso': 'SPSO (Phung & Ha 2021): PSO with damped inertia, velocity mirroring, redrawn initialisation',
    },
}
