"""PSO operators: ``pso_update`` (velocity and position) and ``personal_best``."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.constraints.rule import row_violation
from metaswarm.core.initialization import VelocityOperator
from metaswarm.base.params import Params

from .kernels import improved_bests, pso_velocity


class PsoUpdateParams(Params):
    w: float = Field(0.7298, ge=0, lt=1, description="inertia weight w (constriction form, A15)")
    c1: float = Field(1.49618, ge=0, description="cognitive coefficient c1 (pull towards the personal best)")
    c2: float = Field(1.49618, ge=0, description="social coefficient c2 (pull towards the global best X_g)")
    vmax: float = Field(0.2, gt=0, description="velocity clamp as a share of the box width: |V| <= vmax*(ub - lb) (A15)")
    w_end: float | None = Field(
        None, ge=0, lt=1,
        description="if set, the inertia falls linearly from w at t = 0 to w_end at t = Nc (A17); default: constant w",
    )


class PsoUpdate(VelocityOperator):
    """Global-best PSO move, constriction form (spec A15), see :func:`~metaswarm_pso.kernels.pso_velocity`.

    ``V ← w·V + c1·r1∘(P_i − X) + c2·r2∘(X_g − X)``, clamped to ``±vmax·(ub − lb)``;
    ``X ← X + V``. ``r1``, ``r2`` are drawn per component; ``P_i`` is ``state.pbest_X``
    (kept by :class:`PersonalBest`), ``X_g`` is ``state.best_x`` (A1). With ``w_end``, the
    inertia is ``w + (w_end − w)·t/Nc``, ``Nc = ctx.planned_iterations`` (A17).
    """

    name = "pso_update"
    description = "PSO velocity (inertia, personal and global pull, clamp) and position update (A15)"
    Params = PsoUpdateParams
    requires = ("V", "pbest_X")

    def inertia(self, t: int, ctx) -> float:
        """The inertia weight at iteration ``t``: ``w``, or linear from ``w`` to ``w_end`` (A17)."""
        p = self.params
        return p.w if p.w_end is None else p.w + (p.w_end - p.w) * ctx.progress(t)

    def step(self, state, ctx):
        p = self.params
        X = state.X
        w = self.inertia(state.iteration, ctx)
        r1 = ctx.rng.random(X.shape)
        r2 = ctx.rng.random(X.shape)
        V = pso_velocity(X, state.V, state.pbest_X, state.global_best(), w, p.c1, p.c2, r1, r2, p.vmax * ctx.span)
        return {"X": X + V, "V": V}


class PersonalBest(Operator):
    """Personal bests ``P_i`` with their costs: ``pbest_X`` (n, d), ``pbest_cost`` (n,), and on a
    constrained run their violations ``pbest_violation`` (n,).

    ``setup`` starts them at the evaluated initial population; ``step`` replaces ``P_i`` by
    ``X_i`` where the latest evaluation found it strictly better by the run's comparison rule
    (greedy; C9: under feasibility rules an infeasible row never replaces a feasible best). Put
    it after every ``EVALUATE`` of a swarm that uses personal bests.
    """

    name = "personal_best"
    description = "keep each particle's best position and cost (put after every evaluation)"
    provides = ("pbest_X", "pbest_cost", "pbest_violation")
    setup_provides = ("pbest_X", "pbest_cost", "pbest_violation")
    per_individual = ("pbest_X", "pbest_cost", "pbest_violation")
    deterministic = True
    compares_rows = True

    def setup(self, state, ctx):
        out = {"pbest_X": state.X.copy(), "pbest_cost": state.costs.copy()}
        violation = row_violation(state)
        if violation is not None:
            out["pbest_violation"] = violation.copy()
        return out

    def step(self, state, ctx):
        violation = row_violation(state)
        pbest_violation = getattr(state, "pbest_violation", None)
        better = ctx.rule.better(state.costs, violation, state.pbest_cost, pbest_violation)
        P, P_cost = improved_bests(state.X, state.costs, state.pbest_X, state.pbest_cost, better)
        out = {"pbest_X": P, "pbest_cost": P_cost}
        if violation is not None:
            out["pbest_violation"] = np.where(better, violation, pbest_violation)
        return out


OPERATORS = (PsoUpdate, PersonalBest)
