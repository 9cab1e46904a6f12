"""Initialisation operators: where a run's first population comes from."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from metaswarm.base.params import Params
from metaswarm.core.operator import Operator


class UniformInitParams(Params):
    population_size: int = Field(50, ge=1, description="number of individuals Np")
    velocity_scale: float | None = Field(
        0.1, ge=0, description="initial velocities uniform in ±scale·(ub − lb); None: no velocities"
    )


class UniformInit(Operator):
    """Positions uniform in the box; velocities uniform in ``±velocity_scale·(ub − lb)`` (spec A5).

    Sets ``X`` (Np × d) and, unless ``velocity_scale`` is ``None``, ``V``.
    """

    name = "uniform_init"
    description = "uniform random positions in the box and small random velocities (A5)"
    #: its population_size is the algorithm's Np, on purpose
    swarm_parameters = ("population_size",)
    Params = UniformInitParams
    provides = ("X", "V", "costs")
    per_individual = ("X", "V")
    resizes_population = True

    def step(self, state, ctx):
        n, d = self.params.population_size, ctx.dimension
        X = ctx.lower + ctx.rng.random((n, d)) * ctx.span
        out = {"X": X, "costs": np.full(n, np.inf)}  # not evaluated yet
        if self.params.velocity_scale is not None:
            half = self.params.velocity_scale * ctx.span
            out["V"] = (2.0 * ctx.rng.random((n, d)) - 1.0) * half
        return out


class VelocityOperator(Operator):
    """Base of operators that move positions with velocities ``V`` (PIO's map and compass, PSO).

    ``V`` comes from the initialisation (spec A5); a run whose initialisation made none starts
    from ``V = 0``.
    """

    requires = ("V",)
    provides = ("X", "V")
    setup_provides = ("V",)
    per_individual = ("V",)

    def setup(self, state, ctx):
        if "V" not in state:
            return {"V": np.zeros_like(state.X)}
        return None
