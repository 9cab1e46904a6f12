"""Configuration models (pydantic): problems, algorithms (named or composed), terminations, runs.

A run file (TOML or JSON)::

    seed = 1

    [problem]
    name = "sphere"
    dim = 10                 # any other key is a parameter of the problem

    [algorithm]              # a named algorithm ...
    name = "pso"
    population_size = 30     # ... any other key is one of its hyperparameters

    [termination]
    evaluations = 20000

A constrained problem's rows compare by the method named at the top level (spec C5–C9; default
``feasibility``)::

    constraint_handling = "epsilon"
    constraint_params = { cp = 5.0 }

A composed algorithm lists registered operators instead of a name::

    [algorithm]
    label = "pp-pso"
    population_size = 50
    [[algorithm.phases]]
    steps = ["pso_update", "clip", "evaluate", "personal_best",
             { operator = "predator_prey", rho = 0.05 }, "clip", "evaluate", "personal_best"]

A step is an operator name (default hyperparameters), ``"evaluate"``, or a table with
``operator`` and the hyperparameters. Phases take ``share`` (of the planned iterations) or
``iterations``; the last may take neither. Errors name the field, the value and what is allowed.
"""

from __future__ import annotations

import json
from pathlib import Path
from collections.abc import Iterable
from typing import Any, Union

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_serializer, model_validator

from metaswarm.base.errors import ConfigError, config_error, shorten
from metaswarm.base.io import read_mapping
from metaswarm.base.validation import check_plain_data, no_bool_numbers
from metaswarm.core.pipeline import EVALUATE, Phase, Pipeline, Schedule
from metaswarm.core.termination import Termination, termination as make_termination


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    _no_bool_numbers = field_validator("*", mode="before")(classmethod(no_bool_numbers))


def _split_params(data: Any, fixed: set[str]) -> Any:
    """Move every key but the ``fixed`` ones into ``params`` (inline parameters in files)."""
    if not isinstance(data, dict):
        return data
    out = {k: v for k, v in data.items() if k in fixed}
    given = data.get("params")
    if given is not None and not isinstance(given, dict):
        raise ValueError(f"params must be a table of parameters, not {type(given).__name__} {shorten(repr(given), 60)}")
    params = dict(given or {})
    params.update({k: v for k, v in data.items() if k not in fixed and k != "params"})
    out["params"] = params
    return out


class _NamedSpec(_Model):
    """A registered name and its parameters; in files the parameters may stand inline."""

    name: str
    params: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _inline(cls, data):
        return _split_params(data, {"name"})


class ProblemSpec(_NamedSpec):
    """A registered problem and its parameters: ``{name = "sphere", dim = 10}``."""

    def build(self, registry=None):
        """The registered problem, or for a ``"module:function"`` name your own (see
        :func:`~metaswarm.core.problem.problem_from_reference`)."""
        if ":" in self.name:
            from metaswarm.core.problem import problem_from_reference

            return problem_from_reference(self.name, self.params)
        from metaswarm.registry import get_registry

        return (registry or get_registry()).make_problem(self.name, **self.params)

    @property
    def label(self) -> str:
        if not self.params:
            return self.name
        return self.name + "(" + ", ".join(f"{k}={v}" for k, v in sorted(self.params.items())) + ")"


class AlgorithmSpec(_NamedSpec):
    """A registered algorithm and its hyperparameters: ``{name = "pso", population_size = 30}``."""

    @property
    def label(self) -> str:
        return self.name

    def build(self, registry=None):
        from metaswarm.registry import get_registry

        return (registry or get_registry()).make_algorithm(self.name, **self.params)


class StepSpec(_Model):
    """One pipeline step: an operator name with hyperparameters, or ``evaluate``."""

    operator: str
    params: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _coerce(cls, data):
        if isinstance(data, str):
            return {"operator": data, "params": {}}
        return _split_params(data, {"operator"})

    def build(self, registry):
        if self.operator == "evaluate":
            if self.params:
                raise ConfigError("step 'evaluate' takes no parameters")
            return EVALUATE
        return registry.make_operator(self.operator, **self.params)


class PhaseSpec(_Model):
    steps: list[StepSpec] = Field(min_length=1)
    share: float | None = Field(None, gt=0, le=1)
    iterations: int | None = Field(None, ge=1)


class ComposedAlgorithmSpec(_Model):
    """An algorithm assembled from registered operators (no Python needed)."""

    label: str = "composed"
    population_size: int = Field(50, ge=1)
    planned_iterations: int = Field(200, ge=1)
    init: list[StepSpec] | None = None
    phases: list[PhaseSpec] = Field(min_length=1)

    @model_validator(mode="before")
    @classmethod
    def _single_phase(cls, data):
        if isinstance(data, dict) and "steps" in data:
            if "phases" in data:
                raise ValueError("give either 'steps' (one phase) or 'phases', not both")
            data = dict(data)
            data["phases"] = [{"steps": data.pop("steps")}]
        return data

    @property
    def name(self) -> str:
        return self.label

    def build(self, registry=None):
        from metaswarm.core.optimizer import Optimizer
        from metaswarm.registry import get_registry

        registry = registry or get_registry()
        phases = [
            Phase(Pipeline(*(s.build(registry) for s in ph.steps)), share=ph.share, iterations=ph.iterations)
            for ph in self.phases
        ]
        schedule = Schedule(phases)
        schedule.phase_ends(self.planned_iterations)  # raises if a non-final phase has no length
        init = None
        if self.init is not None:
            init = Pipeline(*(s.build(registry) for s in self.init))
        try:  # the engine refuses what cannot run (e.g. a phase that never evaluates)
            return Optimizer(
                schedule, init=init, population_size=self.population_size,
                planned_iterations=self.planned_iterations, name=self.label,
                params=self.model_dump(mode="json", exclude={"label"}),
            )
        except ConfigError as exc:
            raise ConfigError(f"algorithm '{shorten(self.label, 80)}': {exc}") from None


AnyAlgorithmSpec = Union[AlgorithmSpec, ComposedAlgorithmSpec]


def algorithm_spec(data: Any) -> AnyAlgorithmSpec:
    """Parse a named (``name = …``) or composed (``phases``/``steps``) algorithm spec."""
    if isinstance(data, (AlgorithmSpec, ComposedAlgorithmSpec)):
        return data
    if isinstance(data, str):
        data = {"name": data}
    if not isinstance(data, dict):
        raise ConfigError(f"algorithm: expected a table, got {type(data).__name__}")
    composed = "phases" in data or "steps" in data
    model = ComposedAlgorithmSpec if composed else AlgorithmSpec
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise config_error("algorithm", exc, model) from None


class TerminationSpec(_Model):
    """Limits; the run stops at the first one met. None given: the algorithm's planned length."""

    iterations: int | None = Field(None, ge=1)
    evaluations: int | None = Field(None, ge=1)
    target: float | None = None
    stagnation: int | None = Field(None, ge=1)
    seconds: float | None = Field(None, gt=0)

    def build(self) -> Termination | None:
        values = self.model_dump()
        if all(v is None for v in values.values()):
            return None
        return make_termination(**values)


#: The kind of run of a :class:`RunSpec` unless it names another (a plugin's :class:`~metaswarm.registry.entries.RunKind`).
OPTIMIZE = "optimize"


class RunSpec(_Model):
    """One run: problem × algorithm × termination × seed.

    ``kind`` names a :class:`~metaswarm.registry.entries.RunKind` registered by a plugin and ``run`` holds
    its parameters; the default kind, ``optimize``, is a plain optimisation run (and, so that
    the keys of earlier records stay valid, is written without these two fields).
    ``constraint_handling`` names a registered constraint-handling method (C5–C9) and
    ``constraint_params`` its hyperparameters; unset, the run takes the problem's own or
    ``feasibility``, and the spec is written without them.
    """

    problem: ProblemSpec
    algorithm: AnyAlgorithmSpec
    termination: TerminationSpec = Field(default_factory=TerminationSpec)
    seed: int | None = Field(None, ge=0)
    kind: str = OPTIMIZE
    run: dict[str, Any] = Field(default_factory=dict)
    constraint_handling: str | None = None
    constraint_params: dict[str, Any] = Field(default_factory=dict)

    @field_validator("algorithm", mode="before")
    @classmethod
    def _algorithm(cls, value):
        return algorithm_spec(value)

    @model_serializer(mode="wrap")
    def _without_default_kind(self, handler):
        data = handler(self)
        if self.kind == OPTIMIZE and not self.run:
            data.pop("kind", None)
            data.pop("run", None)
        if self.constraint_handling is None and not self.constraint_params:
            data.pop("constraint_handling", None)
            data.pop("constraint_params", None)
        return data

    def constraint_method(self, registry=None):
        """The :class:`~metaswarm.constraints.ConstraintMethod` this spec names (validated), or
        ``None`` for the run's default; an unknown name raises with the closest names."""
        from metaswarm.registry.manager import get_registry

        return (registry or get_registry()).constraint_method(self.constraint_handling, self.constraint_params)

    def execute_kind(self, registry, problem=None) -> tuple[Any, dict[str, Any]]:
        """Do the run of any kind: ``(result, metrics)``. Metrics of an optimisation run come from
        the ``metaswarm_solution_metrics`` hook; another kind returns its own."""
        from metaswarm.registry import get_registry

        registry = registry or get_registry()
        problem = problem if problem is not None else self.problem.build(registry)
        if self.kind == OPTIMIZE:
            result = self.execute(registry, problem=problem)
            return result, registry.solution_metrics(problem, result.best_x)
        kind = registry.run_kind(self.kind)
        result, metrics = kind.execute(self, kind.validate(self.run), problem, registry)
        result.problem_params = dict(self.problem.params)
        return result, dict(metrics)

    def execute(self, registry=None, callbacks=(), *, problem=None, optimizer=None, **run_options):
        """Build everything (all validation happens here) and run; returns the Result.

        ``problem`` and ``optimizer`` are objects already built from this spec, for callers
        that reuse a problem across runs or need the optimizer before the run. ``run_options``
        go to :meth:`Optimizer.run <metaswarm.core.optimizer.Optimizer.run>` (``workers``, ``checkpoint``...).
        """
        if self.kind != OPTIMIZE:
            raise ConfigError(f"a run of kind '{self.kind}' is done by execute_kind (e.g. in an experiment), "
                              f"not as an optimisation run")
        from metaswarm.base.limits import check_run_memory

        method = self.constraint_method(registry)
        problem = problem if problem is not None else self.problem.build(registry)
        optimizer = optimizer if optimizer is not None else self.algorithm.build(registry)
        check_run_memory(optimizer, problem)
        result = optimizer.run(problem, self.termination.build(), self.seed, callbacks, constraint_handling=method,
                               **run_options)
        result.problem_params = dict(self.problem.params)
        return result


def load_run_spec(path: str | Path, allowed_modules: Iterable[str] = ()) -> RunSpec:
    """Read a run file (TOML or JSON); errors name the file and the field.

    A problem named ``module:function`` must come from a module beside the file or one the user
    allowed (``allowed_modules``, the command's ``--allow-module``, and ``METASWARM_ALLOW_MODULES``):
    :func:`~metaswarm.core.problem.check_reference` refuses any other before anything is imported.
    """
    from metaswarm.core.problem import allowed_modules as allowed_from_user, check_reference

    data = read_mapping(path)
    try:
        spec = RunSpec.model_validate(data)
        if ":" in spec.problem.name:
            check_reference(spec.problem.name, allowed=allowed_from_user(allowed_modules), base_dir=Path(path).parent)
        return spec
    except ConfigError as exc:
        raise ConfigError(f"{shorten(path)}: {exc}") from None
    except ValidationError as exc:
        raise config_error(shorten(path), exc, RunSpec) from None


def parse_assignment(text: str) -> tuple[str, Any]:
    """``K=V`` from the command line; V is read as JSON when it parses (numbers, lists, true), else a string.

    ``NaN``/``Infinity`` (which JSON parsing accepts) are refused: numbers must be finite.
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"expected KEY=VALUE, got {text!r}")
    try:
        value = json.loads(raw)
    except (ValueError, RecursionError):  # not JSON, a 5000-digit integer, or nested too deeply: a string
        value = raw
    check_plain_data({key: value}, "command line")
    return key, value
