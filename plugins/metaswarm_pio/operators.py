"""PIO operators: thin wrappers that hold validated hyperparameters and call the kernels.

Each operator draws its random numbers from ``ctx.rng`` and returns new arrays; it never
modifies the state. Registered names: ``map_compass``, ``landmark_halving``,
``parallel_landmark`` (``predator_prey`` and ``prey_selection`` are the plugin
:mod:`metaswarm_predator_prey`, shared with PSO). Every reading of spec A19a–A19i that
belongs to an operator is one of its parameters, with the default in the first place of its
``Literal``; the operator computes schedules (decays, ω) and passes them to the kernels.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.constraints.rule import row_violation
from metaswarm.core.initialization import VelocityOperator
from metaswarm.base.params import Params

from .kernels import (
    halved, landmark_count, landmark_move, landmark_weight, map_compass,
    printed_landmark_weight, velocity_decay, weighted_center,
)

#: Shape of each ``rand`` of Eqs. 16, 20 and 26 (A3 revised, A19a).
RandShape = Literal["per_component", "per_individual"]


def draw_rand(ctx, n: int, shape: str) -> np.ndarray:
    """The ``rand`` of Eqs. 16, 20, 26: ``(n, d)`` per component (A3) or ``(n, 1)`` per pigeon."""
    return ctx.rng.random((n, ctx.dimension) if shape == "per_component" else (n, 1))


def ranked_center(X: np.ndarray, costs: np.ndarray, violation: np.ndarray | None, rule) -> np.ndarray:
    """The landmark centre ``X_c`` (Eqs. 19, 24) of rows the run's comparison rule ranked best (C9).

    The fitness weights ``1/(f + ε)`` (A4) compare rows by cost, so they apply to the rows the
    rule compares by cost (:meth:`~metaswarm.constraints.ComparisonRule.compares_by_cost`: all
    rows without constraints or under ``penalty``; the feasible ones under ``feasibility``; those
    within ``ε(t)`` under ``epsilon``): if some of ``X`` are such rows, the centre is theirs; if
    none is, the rule ranks by violation, and the centre weighs each row by ``1/(v + ε)``.
    """
    if violation is None:  # an unconstrained run: its rule compares every row by cost (C9, row_violation)
        return weighted_center(X, costs)
    by_cost = rule.compares_by_cost(costs, violation)
    if by_cost.all():
        return weighted_center(X, costs)
    if by_cost.any():
        return weighted_center(X[by_cost], costs[by_cost])
    return weighted_center(X, violation)


class RandParams(Params):
    rand: RandShape = Field(
        "per_component",
        description="rand of Eqs. 16, 20, 26: one per component (A3) or one per pigeon (Duan & Qiao's code)",
    )


class MapCompassParams(RandParams):
    R: float = Field(0.2, gt=0, description="map and compass factor R of Eq. 16")
    decay: Literal["iteration", "step", "progress"] = Field(
        "iteration",
        description="velocity factor of Eq. 16 (A19d): exp(-R t) as printed, exp(-R) per step, or exp(-R t/Nc)",
    )


class MapCompass(VelocityOperator):
    """Map and compass operator of PIO (paper Eqs. 16–17), see :func:`~metaswarm_pio.kernels.map_compass`.

    ``V ← V·e^(−R·t) + rand·(X_g − X)``, ``X ← X + V`` with ``X_g = state.best_x`` (A1),
    ``t = state.iteration``. ``rand`` is drawn per component (A3) or per pigeon
    (``rand = "per_individual"``); the velocity factor follows ``decay`` (A19d, see
    :func:`~metaswarm_pio.kernels.velocity_decay`). Sets ``X`` and ``V``; a run whose
    initialisation made no velocities starts from ``V = 0``.
    """

    name = "map_compass"
    description = "PIO map and compass: V = V*exp(-R t) + rand*(X_g - X), X = X + V (Eqs. 16-17)"
    Params = MapCompassParams

    def step(self, state, ctx):
        X, p, t = state.X, self.params, state.iteration
        r = draw_rand(ctx, X.shape[0], p.rand)
        decay = velocity_decay(p.R, t, ctx.progress(t) if p.decay == "progress" else 0.0, p.decay)
        x_g = state.best_x  # state.global_best(), without its call once a best exists
        X_new, V_new = map_compass(X, state.V, x_g if x_g is not None else state.global_best(), decay, r)
        return {"X": X_new, "V": V_new}


class LandmarkHalvingParams(RandParams):
    pass


class LandmarkHalving(Operator):
    """Landmark operator of basic PIO (paper Eqs. 18–20).

    Sort the pigeons by the run's comparison rule (by cost without constraints; C9) and keep
    the best ``ceil(n/2)`` (at least 1; Eq. 18), with their costs and their per-pigeon fields
    (``V``, personal bests, violations) in the same order; move every kept pigeon towards the
    fitness-weighted centre of the kept ones (see :func:`ranked_center`),
    ``X ← X + rand·(X_c − X)`` (Eqs. 19–20; A4 weights, A6 denominator, A3 ``rand`` per
    component or, with ``rand = "per_individual"``, per pigeon). The population halves at
    every call: 150 → 75 → 38 → … → 1.
    """

    name = "landmark_halving"
    description = "basic PIO landmark: keep the better half, move towards their weighted centre (Eqs. 18-20)"
    Params = LandmarkHalvingParams
    provides = ("X", "costs")
    resizes_population = True
    compares_rows = True

    def step(self, state, ctx):
        X, costs = state.X, state.costs
        violation = row_violation(state)
        keep = ctx.rule.order(costs, violation, stable=True)[: halved(X.shape[0])]
        X_kept, costs_kept = X[keep], costs[keep]
        x_c = ranked_center(X_kept, costs_kept, None if violation is None else violation[keep], ctx.rule)
        r = draw_rand(ctx, keep.shape[0], self.params.rand)
        out = {"X": landmark_move(X_kept, x_c, r), "costs": costs_kept}
        fields = state.__dict__  # the state's fields, without a call of SwarmState.__contains__ per name
        for field in ctx.per_individual:
            if field not in out and field in fields:
                out[field] = fields[field][keep]
        return out


class ParallelLandmarkParams(RandParams):
    c: float = Field(0.5, gt=0, lt=1, description="share c of the pigeons that give the centre X_c (Eq. 23)")
    s: float = Field(0.2, gt=0, lt=1, description="start s of the landmark weight omega = s + (1 - s) t/Nc (Eq. 25)")
    omega: Literal["from_s", "printed"] = Field(
        "from_s", description="omega of Eq. 25: s + (1 - s) t/Nc (A9) or, as printed, (s + (1 - s) t)/Nc (A19e)"
    )


class ParallelLandmark(Operator):
    """Landmark operator of PPPIO, run at every iteration (paper Eqs. 23–26).

    The best ``c·n`` pigeons by the run's comparison rule (Eq. 23, rounded up, see
    :func:`~metaswarm_pio.kernels.landmark_count`; C9) give the fitness-weighted centre ``X_c``
    (Eq. 24, :func:`ranked_center`); every pigeon moves ``X ← X + rand·ω·(X_c − X)`` (Eq. 26) with
    ``ω = s + (1 − s)·t/Nc`` (Eq. 25, A9; ``omega = "printed"``: ``(s + (1 − s)·t)/Nc``,
    A19e), ``Nc = ctx.planned_iterations`` (A17); ``rand`` per component (A3) or per pigeon.
    The population size does not change.
    """

    name = "parallel_landmark"
    description = "PPPIO landmark: all pigeons move towards the centre of the best c*Np, weight omega(t) (Eqs. 23-26)"
    Params = ParallelLandmarkParams
    compares_rows = True

    def step(self, state, ctx):
        X, costs = state.X, state.costs
        n = X.shape[0]
        violation = row_violation(state)
        best = ctx.rule.order(costs, violation, stable=False)[: landmark_count(self.params.c, n)]
        x_c = ranked_center(X[best], costs[best], None if violation is None else violation[best], ctx.rule)
        p, t = self.params, state.iteration
        if p.omega == "from_s":
            omega = landmark_weight(p.s, ctx.progress(t))
        else:
            omega = printed_landmark_weight(p.s, min(t, ctx.planned_iterations), ctx.planned_iterations)
        r = draw_rand(ctx, n, p.rand)
        return {"X": landmark_move(X, x_c, r, omega)}


OPERATORS = (MapCompass, LandmarkHalving, ParallelLandmark)
