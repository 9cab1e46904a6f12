"""PIO operators: thin wrappers that hold validated hyperparameters and call the kernels.

Each operator draws its random numbers from ``ctx.rng`` and returns new arrays; it never
modifies the state. Registered names: ``map_compass``, ``landmark_halving``,
``parallel_landmark``, ``predator_prey``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.initialization import VelocityOperator
from metaswarm.params import Params

from .kernels import (
    halved, landmark_count, landmark_move, landmark_weight, map_compass, predator_prey, weighted_center,
)


class MapCompassParams(Params):
    R: float = Field(0.2, gt=0, description="map and compass factor R of Eq. 16")


class MapCompass(VelocityOperator):
    """Map and compass operator of PIO (paper Eqs. 16–17), see :func:`~metaswarm_pio.kernels.map_compass`.

    ``V ← V·e^(−R·t) + rand·(X_g − X)``, ``X ← X + V`` with ``X_g = state.best_x`` (A1),
    ``t = state.iteration`` and one ``rand`` per pigeon (A3). Sets ``X`` and ``V``; a run
    whose initialisation made no velocities starts from ``V = 0``.
    """

    name = "map_compass"
    description = "PIO map and compass: V = V*exp(-R t) + rand*(X_g - X), X = X + V (Eqs. 16-17)"
    Params = MapCompassParams
    def step(self, state, ctx):
        X = state.X
        r = ctx.rng.random((X.shape[0], 1))
        X_new, V_new = map_compass(X, state.V, state.global_best(), state.iteration, self.params.R, r)
        return {"X": X_new, "V": V_new}


class LandmarkHalving(Operator):
    """Landmark operator of basic PIO (paper Eqs. 18–20).

    Sort the pigeons by cost and keep the best ``ceil(n/2)`` (at least 1; Eq. 18), with their
    costs and their per-pigeon fields (``V``, personal bests) in the same order; move every
    kept pigeon towards the fitness-weighted centre of the kept ones,
    ``X ← X + rand·(X_c − X)`` (Eqs. 19–20; A4 weights, A6 denominator, A3 one ``rand``
    per pigeon). The population halves at every call: 150 → 75 → 38 → … → 1.
    """

    name = "landmark_halving"
    description = "basic PIO landmark: keep the better half, move towards their weighted centre (Eqs. 18-20)"
    provides = ("X", "costs")
    resizes_population = True

    def step(self, state, ctx):
        X, costs = state.X, state.costs
        keep = np.argsort(costs, kind="stable")[: halved(X.shape[0])]
        X_kept, costs_kept = X[keep], costs[keep]
        x_c = weighted_center(X_kept, costs_kept)
        r = ctx.rng.random((keep.shape[0], 1))
        out = {"X": landmark_move(X_kept, x_c, r), "costs": costs_kept}
        for field in ctx.per_individual:
            if field not in out and field in state:
                out[field] = getattr(state, field)[keep]
        return out


class ParallelLandmarkParams(Params):
    c: float = Field(0.5, gt=0, lt=1, description="share c of the pigeons that give the centre X_c (Eq. 23)")
    s: float = Field(0.2, gt=0, lt=1, description="start s of the landmark weight omega = s + (1 - s) t/Nc (Eq. 25)")


class ParallelLandmark(Operator):
    """Landmark operator of PPPIO, run at every iteration (paper Eqs. 23–26).

    The best ``c·n`` pigeons (Eq. 23, rounded up, see
    :func:`~metaswarm_pio.kernels.landmark_count`) give the fitness-weighted centre ``X_c``
    (Eq. 24); every pigeon moves ``X ← X + rand·ω·(X_c − X)`` (Eq. 26) with
    ``ω = s + (1 − s)·t/Nc`` (Eq. 25, A9), ``Nc = ctx.planned_iterations`` (A17). The
    population size does not change.
    """

    name = "parallel_landmark"
    description = "PPPIO landmark: all pigeons move towards the centre of the best c*Np, weight omega(t) (Eqs. 23-26)"
    Params = ParallelLandmarkParams

    def step(self, state, ctx):
        X, costs = state.X, state.costs
        n = X.shape[0]
        best = np.argsort(costs)[: landmark_count(self.params.c, n)]
        x_c = weighted_center(X[best], costs[best])
        omega = landmark_weight(self.params.s, ctx.progress(state.iteration))
        r = ctx.rng.random((n, 1))
        return {"X": landmark_move(X, x_c, r, omega)}


class PredatorPreyParams(Params):
    rho: float = Field(0.05, gt=0, description="hunting rate rho of Eqs. 21-22 (A14), in the units of 'coordinates'")
    worst_becomes_predator: bool = Field(
        True, description="the worst pigeon takes the predator's position (else it stays where it is)"
    )
    coordinates: Literal["normalised", "raw"] = Field(
        "normalised",
        description="distances of Eq. 22 in the box normalised to [0, 1] per dimension (A10) or in the problem's units",
    )


class PredatorPrey(Operator):
    """Predator-prey step of PPPIO (paper Eqs. 21–22), see :func:`~metaswarm_pio.kernels.predator_prey`.

    In coordinates normalised to [0, 1] per dimension (A10): predator
    ``p = z_worst + ρ·(1 − t/Nc)·u``, ``u ~ U(−1, 1)^d`` (A11); every other pigeon moves
    away from it per dimension, ``z ← z + sign(z − p)·ρ·e^(−|z − p|)`` (A12); the prey always
    move (A13). ``ρ`` defaults to 0.05 (A14). Composes with any swarm: ``pp-pso`` puts it
    after PSO's move.

    ``coordinates = "raw"`` reads Eq. 22 in the problem's own units instead: then
    ``e^(−|δ|)`` makes the push local (only pigeons within a few units of the predator move
    much), while in the normalised box every ``|δ| <= 1`` or so and every prey is pushed by
    ``0.37·ρ`` to ``ρ`` of the box width in every dimension, at every iteration.
    """

    name = "predator_prey"
    description = "PPPIO predator-prey: a predator near the worst pigeon chases the others away (Eqs. 21-22)"
    Params = PredatorPreyParams

    def step(self, state, ctx):
        u = 2.0 * ctx.rng.random(ctx.lower.shape[0]) - 1.0
        p = self.params
        scale = ctx.span if p.coordinates == "normalised" else np.ones_like(ctx.span)
        tau = ctx.progress(state.iteration)
        return {"X": predator_prey(state.X, state.costs, scale, p.rho, tau, u, p.worst_becomes_predator)}


OPERATORS = (MapCompass, LandmarkHalving, ParallelLandmark, PredatorPrey)
