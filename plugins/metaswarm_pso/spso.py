"""SPSO (Phung & Ha 2021) as a composition of operators: PSO with their damping, clamp, velocity
mirroring and initialisation.

::

    init = uniform_init (V = 0) → EVALUATE → [redraw_if_none_finite → EVALUATE] × init_rounds
    spso = spso_update → mirror_velocity → EVALUATE → personal_best

SPSO is PSO run on the spherical vector of the problem (``spso`` with
``representation = "spherical"``, :mod:`metaswarm_spso`); the operators here know no problem.
Their settings (``SPSO_MAIN.m``): ``w = 1`` damped by ``0.98`` per iteration, ``c1 = c2 = 1.5``,
``r1``, ``r2`` drawn per component, velocity clamp ``±0.5·(ub − lb)``, ``Np = 500``,
``MaxIt = 200``. The builder is :func:`metaswarm_pso.algorithms.build_spso`. Docs: ``docs/spso.md``.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.base.params import Params

from .operators import PsoUpdate


class SpsoUpdateParams(Params):
    w: float = Field(1.0, ge=0, le=2, description="initial inertia weight w (theirs: 1)")
    w_damp: float = Field(0.98, gt=0, le=1, description="inertia damping: w_t = w·w_damp^(t−1) (theirs: 0.98)")
    c1: float = Field(1.5, ge=0, description="cognitive coefficient c1 (theirs: 1.5)")
    c2: float = Field(1.5, ge=0, description="social coefficient c2 (theirs: 1.5)")
    vmax: float = Field(0.5, gt=0, description="velocity clamp as a share of the box width (theirs: 0.5)")


class SpsoUpdate(PsoUpdate):
    """PSO move with geometrically damped inertia (SPSO): ``w_t = w·w_damp^(t−1)`` at iteration ``t``,
    ``V ← clamp(w_t·V + c1·r1∘(P_i − X) + c2·r2∘(X_g − X), ±vmax·(ub − lb))``, ``X ← X + V``:
    :class:`~metaswarm_pso.operators.PsoUpdate` with SPSO's inertia schedule."""

    name = "spso_update"
    description = "PSO velocity and position update with damped inertia w·w_damp^(t-1) (SPSO)"
    Params = SpsoUpdateParams

    def inertia(self, t: int, ctx) -> float:
        return self.params.w * self.params.w_damp ** max(t - 1, 0)


def mirror_velocity_kernel(X, V, lower, upper):
    """SPSO's "velocity mirroring": a component beyond a bound has its velocity reversed, then its
    position clipped. Returns ``(X, V)``."""
    out = (X < lower) | (X > upper)
    return np.minimum(np.maximum(X, lower), upper), np.where(out, -V, V)


class MirrorVelocity(Operator):
    """Boundary handling of SPSO (:func:`mirror_velocity_kernel`); put it after a velocity move."""

    name = "mirror_velocity"
    deterministic = True
    description = "reverse the velocity of components that left the box, then clip them (SPSO)"
    requires = ("V",)
    provides = ("X", "V")
    per_individual = ("V",)
    keeps_in_bounds = True

    def step(self, state, ctx):
        X, V = mirror_velocity_kernel(state.X, state.V, ctx.lower, ctx.upper)
        return {"X": X, "V": V}


class RedrawIfNoneFinite(Operator):
    """SPSO's initialisation: if no individual of the evaluated population has a finite cost, the
    whole population is drawn again uniformly in the box (velocities 0); otherwise nothing changes.
    Follow it with ``EVALUATE``. A full uniform draw is made every call, so the random stream
    does not depend on whether it is used."""

    name = "redraw_if_none_finite"
    description = "redraw the whole population uniformly when no cost is finite (SPSO initialisation)"
    provides = ("X", "V")
    per_individual = ("V",)

    def step(self, state, ctx):
        fresh = ctx.lower + ctx.rng.random(state.X.shape) * ctx.span
        if np.isfinite(state.costs).any():
            return {"X": state.X}
        return {"X": fresh, "V": np.zeros_like(state.X)}


class SpsoParams(SpsoUpdateParams):
    """SPSO's settings (``SPSO_MAIN.m``): ``Np = 500``, ``MaxIt = 200``, ``w = 1`` damped by 0.98,
    ``c1 = c2 = 1.5``, clamp ``0.5·(ub − lb)``, velocity mirroring; up to ``init_rounds`` redraws."""

    population_size: int = Field(500, ge=2, description="population size Np (theirs: 500)")
    planned_iterations: int = Field(200, ge=1, description="Nc, the planned length (theirs: MaxIt = 200)")
    init_rounds: int = Field(
        3, ge=0, le=20,
        description="redraws of an initial population without a finite cost (theirs: until one is; each round "
                    "is one population evaluation, counted)",
    )


OPERATORS = (SpsoUpdate, MirrorVelocity, RedrawIfNoneFinite)
