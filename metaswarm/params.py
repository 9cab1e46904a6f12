"""Building blocks for hyperparameter models shared by algorithm plugins.

An algorithm's parameter model inherits the ``Params`` models of its operators (so every
range is declared once) and :class:`SwarmParams`; :func:`configured` then builds each
operator from the algorithm's validated values.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from .operator import Operator

#: Names of the boundary handlers (spec A2); see :mod:`metaswarm.boundary`.
Boundary = Literal["clip", "reflect", "random_reinit"]


class Params(BaseModel):
    """Base of hyperparameter models: unknown fields, NaN and inf are rejected; values are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class SwarmParams(Params):
    """What every population-based algorithm takes: ``Np``, the planned length ``Nc``, boundary handling.

    The default population is the paper's ``Np = 150`` (spec A7, A8), used for every algorithm
    of the comparison.
    """

    population_size: int = Field(150, ge=2, description="population size Np")
    planned_iterations: int = Field(
        200, ge=1,
        description="Nc, the planned length, used when the termination has no iteration or FE budget (A17)",
    )
    boundary: Boundary = Field("clip", description="boundary handling after every move (A2)")


def configured(operator_cls: type[Operator], params: BaseModel) -> Operator:
    """``operator_cls`` with its hyperparameters taken from an algorithm's ``params``.

    The algorithm's model inherits the operator's ``Params``, so every field is there with the
    same default and range.
    """
    return operator_cls(**{name: getattr(params, name) for name in operator_cls.Params.model_fields})
