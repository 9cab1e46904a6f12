"""The hyperparameter models under the core's name: :mod:`metaswarm.base.params` is where they live
(``Params``, ``NoParams``, ``validate_params``); plugins written against ``metaswarm.core.params``
keep working."""

from metaswarm.base.params import NoParams, Params, validate_params

__all__ = ["NoParams", "Params", "validate_params"]
