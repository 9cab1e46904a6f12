"""What plugins register: algorithm, problem and command entries (operators register as classes)."""

from __future__ import annotations

import argparse
import ast
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from metaswarm.base.errors import PluginError
from metaswarm.base.params import NoParams, validate_params
from metaswarm.registry.manifest import module_source


def _function_docstring(module: str, function: str) -> tuple[bool, str | None]:
    """Whether ``module``'s source defines the function ``function`` at its top level, and its
    docstring (``None`` if it has none), read without importing the module."""
    path = module_source(module)
    try:
        tree = ast.parse(path.read_bytes(), filename=str(path)) if path is not None else None
    except (OSError, SyntaxError, ValueError):
        return False, None
    for node in tree.body if tree is not None else ():
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name == function:
            return True, ast.get_docstring(node, clean=False)
    return False, None


class DeferredBuild:
    # A builder named by its module and function and imported on the first build, so that a plugin's
    # entry-point module can register its algorithms without importing the engine and the operators'
    # compositions ('metaswarm describe' reads only the parameter model). ``__doc__`` is the builder's
    # docstring, read from the module's source without importing it (describe cites its spec items).

    def __init__(self, module: str, function: str):
        self.module, self.function = module, function
        self._built: Callable[[Any], Any] | None = None
        self._source_doc: tuple[bool, str | None] | None = None

    def resolve(self) -> Callable[[Any], Any]:
        """The builder itself (its module imported on the first call)."""
        if self._built is None:
            try:
                built = getattr(importlib.import_module(self.module), self.function)
            except (ImportError, AttributeError) as exc:
                raise PluginError(f"the builder {self.module}.{self.function} cannot be loaded: "
                                  f"{type(exc).__name__}: {exc}") from exc
            if not callable(built):
                raise PluginError(f"the builder {self.module}.{self.function} is not a function")
            self._built = built
        return self._built

    def __call__(self, params: Any) -> Any:
        return self.resolve()(params)

    @property
    def __doc__(self) -> str | None:  # type: ignore[override]
        if self._built is None and self._source_doc is None:
            self._source_doc = _function_docstring(self.module, self.function)
        if self._built is not None or not self._source_doc[0]:  # no readable source (a .pyc only): import it
            return self.resolve().__doc__
        return self._source_doc[1]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DeferredBuild):
            return NotImplemented
        return (self.module, self.function) == (other.module, other.function)

    def __hash__(self) -> int:
        return hash((self.module, self.function))

    def __repr__(self) -> str:
        return f"DeferredBuild({self.module!r}, {self.function!r})"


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
    ``build`` may be a :class:`DeferredBuild` (module and function name): the module is then
    imported on the first build, and ``metaswarm describe`` needs only ``params``.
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
