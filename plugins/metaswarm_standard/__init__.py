"""Standard operators and the baseline algorithm, registered as a plugin like any other.

Operators: ``uniform_init`` (A5), boundary handling ``clip`` (A2), ``reflect`` and
``random_reinit``, and ``uniform_sample``. Algorithm: ``random_search``. Constraint-handling
methods: ``penalty`` (C5), ``feasibility`` (C6), ``epsilon`` (C7), ``stochastic_ranking`` (C8).
"""

from __future__ import annotations

from pydantic import Field

from metaswarm.base.params import Params
from metaswarm import AlgorithmEntry, Clip, Operator, RandomReinit, Reflect, UniformInit
from metaswarm import hookimpl
from metaswarm.blocks.selection import GreedySelection
from metaswarm.constraints.methods import BUILTIN_METHODS
from metaswarm.registry.entries import DeferredBuild


class UniformSample(Operator):
    """Replace every position by a fresh uniform draw in the box (random search's whole step)."""

    name = "uniform_sample"
    description = "replace every position by a fresh uniform draw in the box"

    def step(self, state, ctx):
        return {"X": ctx.lower + ctx.rng.random(state.X.shape) * ctx.span}


class RandomSearchParams(Params):
    population_size: int = Field(50, ge=1, description="points drawn per iteration")


def __getattr__(name: str):
    # the builder composes the engine's pipelines: imported on first use, not with the plugin
    if name == "build_random_search":
        from .algorithms import build_random_search

        return build_random_search
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@hookimpl
def metaswarm_operators():
    return [UniformInit, Clip, Reflect, RandomReinit, UniformSample, GreedySelection]


@hookimpl
def metaswarm_algorithms():
    return [
        AlgorithmEntry(
            "random_search", DeferredBuild("metaswarm_standard.algorithms", "build_random_search"), RandomSearchParams,
            "baseline: uniform random sampling of the box",
        )
    ]


@hookimpl
def metaswarm_constraint_methods():
    return list(BUILTIN_METHODS)

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "operators": {
        'uniform_init': 'uniform random positions in the box and small random velocities (A5)',
        'clip': 'clip positions to the bounds (A2)',
        'reflect': 'mirror positions that left the box back into it',
        'random_reinit': 'redraw components that left the box uniformly inside it (A2, default boundary handling)',
        'uniform_sample': 'replace every position by a fresh uniform draw in the box',
        'greedy_selection': "keep the better of each new row and its parent, by the run's comparison rule (ties: a parameter)",
    },
    "algorithms": {
        'random_search': 'baseline: uniform random sampling of the box',
    },
    "constraint_methods": {
        'penalty': "static penalty: rank by f + P·[v > 0] + v (C5), the paper's form",
        'feasibility': "Deb's feasibility rules (C6): feasible first, then by cost; infeasible rows by violation",
        'epsilon': 'ε-constrained comparison (C7): by cost within a violation level ε(t) that shrinks to 0',
        'stochastic_ranking': 'stochastic ranking (C8): bubble-sort-like sweeps comparing by cost with probability P_f',
    },
}
