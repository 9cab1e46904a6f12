"""A section's problems and algorithms: each under its label, with the fields of the run kind
(``run``) and of the termination it replaces; relative path parameters taken against the
folder of the spec file."""

from __future__ import annotations

import typing
from pathlib import Path, PurePath
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError

from metaswarm.tools.config import AnyAlgorithmSpec, ProblemSpec, TerminationSpec, algorithm_spec
from metaswarm.base.errors import ConfigError, config_error


def _validate(model, data: Any, where: str):
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise config_error(where, exc, model) from None


class ProblemItem(BaseModel):
    """A problem of a section under its label."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    label: str
    spec: ProblemSpec
    #: parameters of the section's run kind this problem replaces
    run: dict[str, Any] = {}


class AlgorithmItem(BaseModel):
    """An algorithm of a section under its label."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    label: str
    spec: AnyAlgorithmSpec
    #: fields of the section's termination this algorithm replaces (e.g. an iteration cap)
    termination: dict[str, Any] = {}
    #: parameters of the section's run kind this algorithm replaces
    run: dict[str, Any] = {}
    #: the constraint-handling method of its runs (spec C5–C9), by registered name; None: the problem's own
    constraint_handling: str | None = None
    constraint_params: dict[str, Any] = {}


def check_constraint_handling(name: Any, params: Any, where: str, registry=None) -> None:
    """Refuse an unknown method name (with the closest names) or bad parameters, before any run."""
    if name is None:
        if params:
            raise ConfigError(f"{where}: constraint_params go with a constraint_handling name")
        return
    if not isinstance(name, str):
        raise ConfigError(f"{where}: constraint_handling must be a registered method's name, e.g. \"feasibility\"")
    if not isinstance(params, dict):
        raise ConfigError(f"{where}: constraint_params must be a table, e.g. {{ cp = 5.0 }}")
    from metaswarm.registry import get_registry

    try:
        (registry or get_registry()).constraint_method(name, params)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _is_path(annotation: Any) -> bool:
    if isinstance(annotation, type):
        return issubclass(annotation, PurePath)
    return any(_is_path(a) for a in typing.get_args(annotation))


def _resolve_paths(spec: ProblemSpec, base: Path | None, registry=None) -> ProblemSpec:
    """Relative values of the problem's path parameters (``Path`` in its params model) taken
    against ``base``, the folder of the spec file, as ``parts`` are."""
    if base is None:
        return spec
    from metaswarm.registry import get_registry

    try:
        entry = (registry or get_registry()).problem(spec.name)
    except ConfigError:
        return spec  # an unknown name is reported, with its section and label, before any run
    params = dict(spec.params)
    for key, info in getattr(entry.params, "model_fields", {}).items():
        value = params.get(key)
        if isinstance(value, str) and value.strip() and _is_path(info.annotation) and not Path(value).is_absolute():
            params[key] = str(base / value)
    return spec if params == spec.params else ProblemSpec(name=spec.name, params=params)


def _run_table(value: Any, where: str, *, section: bool = False) -> dict[str, Any]:
    """A ``run`` table: parameters of the run kind (``kind`` itself only in a section's ``[run]``)."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ConfigError(f"{where}: run must be a table, e.g. {{ replan_every = 10 }}")
    if not section and "kind" in value:
        raise ConfigError(f"{where}: run: 'kind' is set once, in the section's [run] table")
    if section and "kind" in value and not isinstance(value["kind"], str):
        raise ConfigError(f"{where}: run.kind = {value['kind']!r} is invalid: must be the name of a run kind")
    return dict(value)


def _label(label: Any, default: str, where: str) -> str:
    if label is None:
        return default
    if not isinstance(label, str) or not label.strip():
        raise ConfigError(f"{where}: label = {label!r} is invalid: must be a non-empty string")
    return label.strip()


def parse_problem(data: Any, where: str, base: Path | None = None, registry=None, *,
                  allowed_modules=()) -> ProblemItem:
    if isinstance(data, str):
        data = {"name": data}
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a table with 'name', got {type(data).__name__}")
    data = dict(data)
    label = data.pop("label", None)
    run = _run_table(data.pop("run", None), where)
    spec = _validate(ProblemSpec, data, where)
    if ":" in spec.name:  # a Python reference: allowed by the user, or refused before anything is imported
        from metaswarm.core.problem import allowed_modules as allowed_from_user, check_reference

        try:
            check_reference(spec.name, allowed=allowed_from_user(allowed_modules), base_dir=base)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    # the label (and so the seeds) comes from the parameters as written, not from where the file lies
    return ProblemItem(label=_label(label, spec.label, where), spec=_resolve_paths(spec, base, registry), run=run)


def parse_algorithm(data: Any, where: str) -> AlgorithmItem:
    if isinstance(data, str):
        data = {"name": data}
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a table with 'name' (or 'steps'/'phases'), got {type(data).__name__}")
    data = dict(data)
    run = _run_table(data.pop("run", None), where)
    termination = data.pop("termination", None) or {}
    if not isinstance(termination, dict):
        raise ConfigError(f"{where}: termination must be a table, e.g. {{ iterations = 600 }}")
    overrides = _validate(TerminationSpec, termination, f"{where}: termination").model_dump(exclude_unset=True)
    handling, handling_params = data.pop("constraint_handling", None), data.pop("constraint_params", None) or {}
    check_constraint_handling(handling, handling_params, where)
    composed = "phases" in data or "steps" in data
    label = None if composed else data.pop("label", None)
    if not composed and "name" not in data:
        raise ConfigError(f"{where}: missing 'name' (a registered algorithm) or 'steps'/'phases' (a composed one)")
    try:
        spec = algorithm_spec(data)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {str(exc).removeprefix('algorithm: ')}") from None
    return AlgorithmItem(label=_label(label if not composed else spec.label, spec.label, where), spec=spec,
                         termination=overrides, run=run, constraint_handling=handling,
                         constraint_params=handling_params)
