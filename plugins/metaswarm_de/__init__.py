"""Differential evolution as a metaswarm plugin.

Operators: ``de_trial`` (rand/1 mutation, binomial crossover), ``de_selection`` (greedy
one-to-one); ``jade_trial``, ``jade_selection``. Algorithms: ``de`` (DE/rand/1/bin, spec A16),
a composition of the first two, and ``jade`` (adaptive DE, :mod:`metaswarm_de.jade`).

::

    de = de_trial → bound → EVALUATE → de_selection
"""

from __future__ import annotations

from pydantic import Field

from metaswarm import AlgorithmEntry, hookimpl
from metaswarm.blocks.swarm import SwarmParams
from metaswarm.registry.entries import DeferredBuild

from .jade import JADE_OPERATORS, JadeParams
from .operators import OPERATORS, DeSelection, DeTrial, DeTrialParams

__all__ = ["DeParams", "JadeParams", "DeSelection", "DeTrial", "DeTrialParams"]


class DeParams(DeTrialParams, SwarmParams):
    """DE/rand/1/bin (A16): ``F = 0.5``, ``CR = 0.9``; ``Np = 150`` (at least 4).

    Boundary handling as for every algorithm (A2 revised: random re-initialisation, as scipy's
    differential evolution does); ``readings = "literal"`` clips.
    """

    population_size: int = Field(150, ge=4, description="population size Np (DE/rand/1 needs at least 4)")


def __getattr__(name: str):
    # the builders compose the engine's pipelines: imported on first use, not with the plugin
    # (so not in __all__)
    if name in ("build_de", "build_jade"):
        from . import algorithms

        return getattr(algorithms, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@hookimpl
def metaswarm_operators():
    return list(OPERATORS) + list(JADE_OPERATORS)


@hookimpl
def metaswarm_algorithms():
    return [AlgorithmEntry("de", DeferredBuild("metaswarm_de.algorithms", "build_de"), DeParams,
                           "differential evolution, DE/rand/1/bin"),
            AlgorithmEntry("jade", DeferredBuild("metaswarm_de.algorithms", "build_jade"), JadeParams,
                           "JADE, adaptive DE/current-to-pbest/1 with archive (Zhang & Sanderson 2009)")]

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "operators": {
        'de_trial': 'DE/rand/1/bin: mutation x_r1 + F (x_r2 - x_r3), binomial crossover; keeps the parents (A16)',
        'de_selection': 'DE greedy one-to-one selection: keep the trial if it costs no more than its parent (A16)',
        'jade_trial': 'JADE: DE/current-to-pbest/1/bin, F ~ Cauchy(mu_F, 0.1), CR ~ N(mu_CR, 0.1) (Zhang & Sanderson 2009)',
        'jade_selection': 'JADE: greedy selection, mu_CR/mu_F moved to the means of the successful values, archive update',
    },
    "algorithms": {
        'de': 'differential evolution, DE/rand/1/bin',
        'jade': 'JADE, adaptive DE/current-to-pbest/1 with archive (Zhang & Sanderson 2009)',
    },
}
