"""The predator-prey operators: the move (Eqs. 21–22, readings A10–A14, A19f–A19h) and its greedy
acceptance (A13, A19g)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.base.params import Params
from metaswarm.blocks.selection import GreedySelection, with_parent
from metaswarm.constraints.rule import row_violation

from .kernel import predator_prey


class PredatorPreyParams(Params):
    rho: float = Field(
        0.05, gt=0, description="rho of Eq. 21: the predator's offset from the worst pigeon (A14), in 'coordinates' units"
    )
    rho_push: float = Field(0.05, gt=0, description="rho of Eq. 22: how far the prey are pushed (A14, A19h)")
    push_decay: bool = Field(False, description="the push of Eq. 22 shrinks with (1 - t/Nc), as the offset does (A19h)")
    worst_becomes_predator: bool = Field(
        True, description="the worst pigeon takes the predator's position (else it stays where it is)"
    )
    coordinates: Literal["normalised", "raw"] = Field(
        "normalised",
        description="distances of Eq. 22 in the box normalised to [0, 1] per dimension (A10, A19f) or in the problem's units",
    )
    distance: Literal["per_dimension", "euclidean"] = Field(
        "per_dimension", description="Eq. 22 per dimension (A12, A19f) or by Euclidean distance along a unit direction"
    )
    acceptance: Literal["always", "greedy"] = Field(
        "always",
        description="the prey always move (A13, A19g) or keep a move only if it improves (needs prey_selection after evaluate)",
    )


class PredatorPrey(Operator):
    """Predator-prey step of PPPIO (paper Eqs. 21–22), see :func:`~metaswarm_predator_prey.kernel.predator_prey`.

    In coordinates normalised to [0, 1] per dimension (A10): predator
    ``p = z_worst + ρ·(1 − t/Nc)·u``, ``u ~ U(−1, 1)^d`` (A11); every other pigeon moves
    away from it per dimension, ``z ← z + sign(z − p)·ρ'·e^(−|z − p|)`` (A12); the prey always
    move (A13). ``ρ = ρ' = 0.05`` (A14). Composes with any swarm: ``pp-pso`` puts it after
    PSO's move.

    The readings of A19f–A19h, each a parameter: ``rho`` (Eq. 21) and ``rho_push`` (``ρ'``, Eq. 22)
    apart, ``push_decay`` (``ρ'·(1 − t/Nc)``), ``distance = "euclidean"``, ``acceptance =
    "greedy"`` (the state keeps the positions before the move in ``parent_X``,
    ``parent_cost``; put ``prey_selection`` after the evaluation), and ``coordinates =
    "raw"``: Eq. 22 in the problem's own units. Then ``e^(−|δ|)`` makes the push local (only
    pigeons within a few units of the predator move much), while in the normalised box every
    ``|δ| <= 1`` or so and every prey is pushed by ``0.37·ρ'`` to ``ρ'`` of the box width in
    every dimension, at every iteration.
    """

    name = "predator_prey"
    description = "PPPIO predator-prey: a predator near the worst pigeon chases the others away (Eqs. 21-22)"
    Params = PredatorPreyParams
    provides = ("X", "parent_X", "parent_cost", "parent_violation")
    per_individual = ("parent_X", "parent_cost", "parent_violation")
    compares_rows = True

    def step(self, state, ctx):
        u = 2.0 * ctx.rng.random(ctx.lower.shape[0]) - 1.0
        p = self.params
        scale = ctx.span if p.coordinates == "normalised" else np.ones_like(ctx.span)
        fading = 1.0 - ctx.progress(state.iteration)
        violation = row_violation(state)
        X_new = predator_prey(
            state.X, state.costs, scale, u, p.rho, p.rho_push, offset_decay=fading,
            push_decay=fading if p.push_decay else 1.0, worst_becomes_predator=p.worst_becomes_predator,
            euclidean=p.distance == "euclidean", worst=ctx.rule.worst(state.costs, violation),
        )
        if p.acceptance == "greedy":
            return with_parent({"X": X_new}, state)
        return {"X": X_new}


class PreySelection(GreedySelection):
    """Greedy acceptance of the predator-prey move (A13, A19g): after the evaluation, each pigeon
    keeps its new position only if it is strictly better than the one before the move, by the
    run's comparison rule (it costs less, without constraints; C9). The one greedy selection
    (:class:`~metaswarm.blocks.selection.GreedySelection`) with ties keeping the pigeon where it was."""

    name = "prey_selection"
    description = "greedy acceptance after predator_prey: keep a move only if it improved the pigeon (A13)"


OPERATORS = (PredatorPrey, PreySelection)
