"""DE operators: ``de_trial`` (rand/1 mutation and binomial crossover) and ``de_selection``."""

from __future__ import annotations

import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.base.params import Params
from metaswarm.constraints.rule import row_violation

from .kernels import de_select, de_trial, donor_indices, donor_scales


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
        return with_parent_violation({"X": trial, "parent_X": X, "parent_cost": state.costs}, state)


def with_parent_violation(out: dict, state) -> dict:
    """``out`` with ``parent_violation``, the violations of the parents, on a constrained run (C9)."""
    violation = row_violation(state)
    if violation is not None:
        out["parent_violation"] = violation
    return out


def survivors(state, take):
    """The state fields of a one-to-one selection that keeps the trial where ``take``: ``X``,
    ``costs`` and, on a constrained run, ``violation``."""
    X, costs = de_select(state.X, state.costs, state.parent_X, state.parent_cost, take)
    out = {"X": X, "costs": costs}
    violation = row_violation(state)
    if violation is not None:
        out["violation"] = np.where(take, violation, state.parent_violation)
    return out


class DeSelection(Operator):
    """Greedy one-to-one selection between each trial and its parent (A16); sets ``X`` and ``costs``
    (and ``violation`` on a constrained run). The trial survives where the run's comparison rule
    finds it at least as good as its parent (C9; ``f(trial) <= f(parent)`` without constraints).

    Put it after the ``EVALUATE`` that follows :class:`DeTrial`.
    """

    name = "de_selection"
    description = "DE greedy one-to-one selection: keep the trial if it costs no more than its parent (A16)"
    requires = ("parent_X", "parent_cost")
    provides = ("X", "costs", "violation")
    deterministic = True
    compares_rows = True

    def step(self, state, ctx):
        take = ctx.rule.at_least_as_good(state.costs, row_violation(state), state.parent_cost,
                                         getattr(state, "parent_violation", None))
        return survivors(state, take)


OPERATORS = (DeTrial, DeSelection)
