"""Hyperparameter models and their one validation.

Every parameter model (an operator's, an algorithm's, a problem's, a run kind's) inherits
:class:`Params`, and every set of values a user gives is checked by :func:`validate_params`:
the same rules and the same messages wherever the values come from (Python, a TOML file, the
command line).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError

from metaswarm.base.errors import config_error
from metaswarm.base.validation import check_plain_data, reject_bools


class Params(BaseModel):
    """Base of hyperparameter models: unknown fields, NaN and inf are rejected; values are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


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
