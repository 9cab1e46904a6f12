"""Greedy one-to-one selection: each new row against the row it came from, through the run's
comparison rule (spec C9), with a tie rule.

DE's selection (A16: the trial survives if it is no worse, ties go to the trial) and the prey's
greedy acceptance (A13: a move is kept only if strictly better, ties keep the pigeon where it
was) are this one operator with the two tie rules; JADE's selection takes the same decision.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from metaswarm.base.params import Params
from metaswarm.constraints.rule import row_violation
from metaswarm.core.operator import Operator

Ties = Literal["keep_parent", "take_new"]


def greedy_take(state, ctx, ties: Ties) -> np.ndarray:
    """Where the new row (``X``, ``costs``) replaces its parent (``parent_X``, ``parent_cost``):
    strictly better (``ties = "keep_parent"``) or at least as good (``"take_new"``), by ``ctx.rule``.
    A row not evaluated (cost ``inf``) never replaces a finite parent, so no row gets worse."""
    compare = ctx.rule.better if ties == "keep_parent" else ctx.rule.at_least_as_good
    return compare(state.costs, row_violation(state), state.parent_cost, getattr(state, "parent_violation", None))


def survivors(state, take: np.ndarray) -> dict:
    """``X`` and ``costs`` (and ``violation`` on a constrained run) of the rows kept where ``take``."""
    out = {"X": np.where(take[:, None], state.X, state.parent_X), "costs": np.where(take, state.costs, state.parent_cost)}
    violation = row_violation(state)
    if violation is not None:
        out["violation"] = np.where(take, violation, state.parent_violation)
    return out


def with_parent(out: dict, state) -> dict:
    """``out`` (a move's fields) with the rows it came from: ``parent_X``, ``parent_cost`` and, on a
    constrained run, ``parent_violation`` — what a later :class:`GreedySelection` reads."""
    out = {**out, "parent_X": state.X, "parent_cost": state.costs}
    violation = row_violation(state)
    if violation is not None:
        out["parent_violation"] = violation
    return out


class GreedySelectionParams(Params):
    ties: Ties = Field("keep_parent", description="a tie keeps the parent (strictly better to replace) or takes the new row")


class GreedySelection(Operator):
    """Keep, row by row, the better of each new row and its parent (``parent_X``, ``parent_cost``,
    set by the move before the evaluation, see :func:`with_parent`), by the run's comparison rule.

    Put it after the ``EVALUATE`` that follows the move.
    """

    name = "greedy_selection"
    description = "keep the better of each new row and its parent, by the run's comparison rule (ties: a parameter)"
    Params = GreedySelectionParams
    requires = ("parent_X", "parent_cost")
    provides = ("X", "costs", "violation")
    deterministic = True
    compares_rows = True

    def step(self, state, ctx):
        return survivors(state, greedy_take(state, ctx, self.params.ties))


OPERATORS = (GreedySelection,)
