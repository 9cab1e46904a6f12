"""Hyperparameter models and their one validation.

Every parameter model (an operator's, an algorithm's, a problem's, a run kind's) inherits
:class:`Params`, and every set of values a user gives is checked by :func:`validate_params`:
the same rules and the same messages wherever the values come from (Python, a TOML file, the
command line).
"""

from __future__ import annotations

from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError

from metaswarm.base.errors import config_error
from metaswarm.base.validation import check_plain_data, reject_bools


class Params(BaseModel):
    """Base of hyperparameter models: unknown fields, NaN and inf are rejected; values are frozen.

    The validators are built on first use (``defer_build``), so that listing and describing the
    registered names builds none of the models it does not validate."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, defer_build=True)


class NoParams(Params):
    """The parameters of something that takes none."""


def validate_params(model: type[BaseModel], values: Any, owner: str) -> BaseModel:
    """``model(**values)``, or a :class:`~metaswarm.base.errors.ConfigError` naming ``owner``, the
    field, the value and what is allowed.

    Beyond pydantic's own checks: ``true``/``false`` is refused for a number (pydantic reads
    ``true`` as 1), and a value that validates to NaN, inf or data nested too deep is refused
    (e.g. the string ``"nan"`` read as a float).
    """
    if not isinstance(values, dict):
        values = dict(values)
    reject_bools(model, values, owner)
    try:
        validated = model(**values)
    except ValidationError as exc:
        raise config_error(owner, exc, model.model_fields) from None
    check_plain_data(validated.model_dump(), owner)
    return validated


class Configured:
    """Base of objects built from validated hyperparameters (operators, constraint-handling methods).

    Subclasses set ``name`` (registry name), ``description`` (one line) and ``Params`` (a
    :class:`Params` model of the hyperparameters with their defaults and allowed ranges).
    ``Subclass(**hyperparameters)`` validates them once, here, through :func:`validate_params`, and
    keeps the validated model as ``self.params``; two objects of one class with equal ``params``
    are equal and hash alike, and the ``repr`` shows the values.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type[BaseModel]] = NoParams
    #: What an error message calls it: ``operator 'pso_velocity': ...``.
    configured_as: ClassVar[str] = "object"

    def __init__(self, **params: Any):
        self.params = validate_params(self.Params, params, f"{self.configured_as} '{self.name or type(self).__name__}'")

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.params.model_dump().items())
        return f"{type(self).__name__}({args})"

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self.params == other.params  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((type(self), tuple(self.params.model_dump().items())))
