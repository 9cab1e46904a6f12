"""What plugins register: algorithm, problem and command entries (operators register as classes)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from metaswarm.base.params import NoParams, validate_params


@dataclass(frozen=True)
class _BuiltEntry:
    """A named thing built from validated parameters: ``build(params_model) -> object``."""

    name: str
    build: Callable[[Any], Any]
    params: type[BaseModel] = NoParams
    description: str = ""
    kind = "entry"

    def validate(self, values: dict[str, Any]) -> BaseModel:
        """The validated ``params`` model; a :class:`ConfigError` names field, value and range."""
        return validate_params(self.params, values, f"{self.kind} '{self.name}'")

    def create(self, **values: Any):
        """Validate ``values`` and build; the object carries ``name`` and its ``params`` as plain data."""
        model = self.validate(values)
        obj = self.build(model)
        obj.name = self.name
        obj.params = model.model_dump(mode="json")
        return obj


@dataclass(frozen=True)
class AlgorithmEntry(_BuiltEntry):
    """A named algorithm: ``build(params)`` returns an :class:`~metaswarm.core.optimizer.Optimizer`.

    ``params`` is a pydantic model of the hyperparameters with defaults and allowed ranges.
    """

    kind = "algorithm"


@dataclass(frozen=True)
class ProblemEntry(_BuiltEntry):
    """A named problem: ``build(params)`` returns a :class:`~metaswarm.core.problem.Problem`."""

    #: Parameter sets the conformance suite builds and checks (the defaults, unless a parameter is required).
    examples: tuple[dict[str, Any], ...] = ({},)
    kind = "problem"


@dataclass(frozen=True)
class Command:
    """A ``metaswarm`` subcommand.

    ``configure(parser)`` adds the arguments; ``run(args)`` does the work and returns the exit
    code. Raise :class:`~metaswarm.base.errors.MetaswarmError` for bad input: the CLI prints its
    message on one line and exits with code 2.
    """

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
    description: str = ""


@dataclass(frozen=True)
class RunKind:
    """A kind of run besides optimisation, for experiment specs (``[run] kind = NAME``).

    ``execute(spec, params, problem, registry)`` does one run of the
    :class:`~metaswarm.tools.config.RunSpec` ``spec`` (problem, algorithm, seed) with the validated
    ``params`` model, on the problem already built from ``spec.problem``, and returns ``(result,
    metrics)``: a :class:`~metaswarm.core.result.Result` (its ``best_cost`` is what the report compares
    unless the section names a metric) and a mapping of plain numbers. It must be deterministic
    for a seed so that resumed and parallel experiments agree.
    """

    name: str
    params: type[BaseModel]
    execute: Callable[..., Any]
    description: str = ""

    def validate(self, values: dict[str, Any]) -> BaseModel:
        """The validated ``params`` model, by the same rules as every other parameter model."""
        return validate_params(self.params, values, f"run kind '{self.name}'")


@dataclass(frozen=True)
class ExperimentEntry:
    """A bundled experiment: ``path`` is its spec file (TOML), run by ``metaswarm reproduce NAME``."""

    name: str
    path: Any  # pathlib.Path or importlib.resources Traversable
    description: str = ""
