"""DE operators: ``de_trial`` (rand/1 mutation and binomial crossover) and ``de_selection``."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.base.params import Params
from metaswarm.blocks.selection import GreedySelection, GreedySelectionParams, Ties, with_parent

from .kernels import de_trial, donor_indices, donor_scales


class DeTrialParams(Params):
    F: float = Field(0.5, gt=0, le=2, description="differential weight F of v = x_r1 + F (x_r2 - x_r3) (A16)")
    CR: float = Field(0.9, ge=0, le=1, description="crossover rate CR of the binomial crossover (A16)")


class DeTrial(Operator):
    """DE/rand/1/bin trial vectors (spec A16), see :func:`~metaswarm_de.kernels.de_trial`.

    Replaces ``X`` by the trials and keeps the parents in ``parent_X``, ``parent_cost`` (and on a
    constrained run ``parent_violation``) for :class:`DeSelection`. Draws ``r1, r2, r3`` (distinct, ``≠ i``; see
    :func:`~metaswarm_de.kernels.donor_scales` for ``n < 4``) and the forced component from
    one ``(4, n)`` uniform draw, then the ``(n, d)`` crossover draws.
    """

    name = "de_trial"
    description = "DE/rand/1/bin: mutation x_r1 + F (x_r2 - x_r3), binomial crossover; keeps the parents (A16)"
    Params = DeTrialParams
    provides = ("X", "parent_X", "parent_cost", "parent_violation")
    per_individual = ("parent_X", "parent_cost", "parent_violation")

    def step(self, state, ctx):
        X = state.X
        n, d = X.shape
        scale = np.array((*donor_scales(n), d))[:, None]
        k = (ctx.rng.random((4, n)) * scale).astype(np.intp)
        np.minimum(k, scale - 1, out=k)  # u·m rounds up to m for u within 2^-53 of 1
        r1, r2, r3 = donor_indices(k[:3])
        u = ctx.rng.random((n, d))
        trial = de_trial(X, r1, r2, r3, self.params.F, self.params.CR, u, k[3])
        return with_parent({"X": trial}, state)


class DeSelectionParams(GreedySelectionParams):
    ties: Ties = Field("take_new", description="A16: a trial that costs no more than its parent replaces it")


class DeSelection(GreedySelection):
    """Greedy one-to-one selection between each trial and its parent (A16): the one greedy selection
    (:class:`~metaswarm.blocks.selection.GreedySelection`) with ties going to the trial, so the trial
    survives where the run's comparison rule finds it at least as good (``f(trial) <= f(parent)``
    without constraints, C9).

    Put it after the ``EVALUATE`` that follows :class:`DeTrial`.
    """

    name = "de_selection"
    description = "DE greedy one-to-one selection: keep the trial if it costs no more than its parent (A16)"
    Params = DeSelectionParams


OPERATORS = (DeTrial, DeSelection)
