"""The experiment spec as pydantic models: a section (:class:`SectionSpec`) validated field by
field, then across fields (labels unique, ``[reports]``, ``[reference]`` and ``[claim]`` naming
the section's labels, a sweep's cells distinct and folder-safe). Messages name the field; the
file is named by :mod:`.loading`. The format is described in :mod:`metaswarm.experiments.spec`."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator, model_validator

from metaswarm.tools.config import ComposedAlgorithmSpec, TerminationSpec
from metaswarm.base.errors import ConfigError, config_error, format_validation_error, shorten
from metaswarm.base.validation import no_bool_numbers
from metaswarm.experiments.store import slug
from metaswarm.experiments.spec.cells import Cell, _fmt, section_cells
from metaswarm.experiments.spec.items import (AlgorithmItem, ProblemItem, _run_table, _validate, check_constraint_handling,
                                              parse_algorithm, parse_problem)

NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]*$"
MAX_NAME = 100  # an experiment or section name is a folder name; file systems allow 255 bytes
SECTION_KEYS = {
    "name", "title", "description", "seed", "runs", "quick_runs", "termination", "problems", "algorithms",
    "sweep", "reports", "reference", "claim", "run",
}
SUITE_KEYS = {"name", "title", "description", "seed", "runs", "quick_runs", "parts"}


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    _no_bool_numbers = field_validator("*", mode="before")(classmethod(no_bool_numbers))


class ReportSpec(_Model):
    """Which parts of the report to make."""

    convergence: bool = True
    boxes: bool = True
    solutions: bool = True
    tests: bool = True
    alpha: float = Field(0.05, gt=0, lt=1)
    #: the algorithm label every other row is tested against; default: the leader of each group (feasible share, then median)
    baseline: str | None = None
    #: an algorithm label whose best solution per group also gets a solution report of its own
    #: (for a UCAV case: the smoothing, terrain and the animation of its flight)
    highlight: str | None = None
    #: Boolean solution metrics (``metaswarm_solution_metrics``) shown as a share of runs, one column each.
    shares: tuple[str, ...] = ()
    #: a metric of every run (a key of its ``metrics``) to compare instead of the final cost
    measure: str | None = Field(None, min_length=1)
    #: rows (algorithm labels) compared two by two in every group: ``[["A", "B"], ...]``
    pairs: tuple[tuple[str, str], ...] = ()

    @property
    def measure_label(self) -> str:
        return "final cost" if self.measure is None else self.measure


class ReferenceSpec(_Model):
    """Published values: ``values[problem label][algorithm label]``, compared by ``statistic``."""

    title: str = "reference"
    source: str = ""
    statistic: Literal["mean", "median", "best"] = "mean"
    values: dict[str, dict[str, float]] = Field(min_length=1)
    #: a label of ``values`` whose variants are the section's other rows: the comparison of the
    #: orderings is repeated with each of them in its place (a readings study)
    stand_in: str | None = None


class ClaimSpec(_Model):
    """A published claim to check: ``best`` (an algorithm label), run on ``problem`` (a problem
    label; default: each problem), stands first (feasible share, then median final cost) of all cells of the section."""

    title: str = "the claim"
    source: str = ""
    best: str
    problem: str | None = None


def _list(value: Any, key: str) -> list:
    if value is None:
        raise ConfigError(f"missing required field '{key}' (a list of tables: [[{key}]])")
    if isinstance(value, (str, dict)):
        value = [value]
    if not isinstance(value, list) or not value:
        raise ConfigError(f"'{key}' must be a non-empty list of tables ([[{key}]])")
    return value


def whole_number(value: Any, minimum: int) -> int:
    """``value`` if it is a whole number (not a bool) of at least ``minimum``, else a field error."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"must be a whole number >= {minimum}")
    return value


def text(value: Any) -> str:
    if not isinstance(value, str):
        raise ValueError("must be a string")
    return value


def check_name(value: Any) -> str:
    if not isinstance(value, str) or not re.match(NAME_PATTERN, value) or len(value) > MAX_NAME:
        raise ConfigError(f"name = {shorten(repr(value))} is invalid: use at most {MAX_NAME} letters, digits, '_', "
                          f"'-' and '.' (it names a folder)")
    return value


def unknown_fields(data: dict, allowed: set[str], where: str = "") -> None:
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ConfigError(f"unknown field{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}{where}; "
                          f"allowed: {', '.join(sorted(allowed))}")


# --------------------------------------------------------------------------------------- the section
class SectionSpec(BaseModel):
    """One section: problems × algorithms (or a sweep) × runs, its budget, seed and report.

    Validate a mapping as read from TOML with :func:`parse_section`; the validation context
    carries the defaults of the suite (``seed``, ``runs``, ``quick_runs``), the section's
    default ``name`` and the folder relative problem paths are taken against (``base``).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", arbitrary_types_allowed=True)

    name: str
    title: str
    description: str = ""
    seed: int
    runs: int
    quick_runs: int | None = None
    termination: TerminationSpec
    problems: tuple[ProblemItem, ...] = Field(None, validate_default=True)
    algorithms: tuple[AlgorithmItem, ...] = Field(None, validate_default=True)
    sweep: tuple[tuple[str, str, tuple[Any, ...]], ...] = ()  # (target, parameter, values)
    reports: ReportSpec = ReportSpec()
    reference: ReferenceSpec | None = None
    claim: ClaimSpec | None = None
    #: ``[run]``: ``kind`` (a plugin's run kind; default: optimisation) and its parameters
    run: dict[str, Any] = {}

    @model_validator(mode="before")
    @classmethod
    def _defaults(cls, data: Any, info: ValidationInfo) -> Any:
        if not isinstance(data, dict):
            raise ConfigError(f"expected a table, found {type(data).__name__}")
        unknown_fields(data, SECTION_KEYS)
        context = info.context or {}
        defaults = context.get("defaults") or {}
        data = {"seed": defaults.get("seed", 0), "runs": defaults.get("runs", 10),
                "quick_runs": defaults.get("quick_runs"), "termination": {}, "reports": {},
                "name": context.get("name"), **data}
        if data.get("title", "") == "" and isinstance(data["name"], str):
            data["title"] = data["name"]
        return data

    _name = field_validator("name", mode="before")(classmethod(lambda cls, v: check_name(v)))
    _text = field_validator("title", "description", mode="before")(classmethod(lambda cls, v: text(v)))
    _seed = field_validator("seed", mode="before")(classmethod(lambda cls, v: whole_number(v, 0)))
    _runs = field_validator("runs", mode="before")(classmethod(lambda cls, v: whole_number(v, 1)))
    _quick = field_validator("quick_runs", mode="before")(
        classmethod(lambda cls, v: None if v is None else whole_number(v, 1)))

    @field_validator("termination", mode="before")
    @classmethod
    def _termination(cls, value: Any) -> TerminationSpec:
        termination = _validate(TerminationSpec, value, "termination")
        try:
            termination.build()
        except ConfigError as exc:
            raise ConfigError(f"termination: {exc}") from None
        return termination

    @field_validator("problems", mode="before")
    @classmethod
    def _problems(cls, value: Any, info: ValidationInfo) -> tuple[ProblemItem, ...]:
        context = info.context or {}
        return tuple(parse_problem(p, f"problems[{i}]", context.get("base"), context.get("registry"),
                                   allowed_modules=context.get("allowed_modules", ()))
                     for i, p in enumerate(_list(value, "problems")))

    @field_validator("algorithms", mode="before")
    @classmethod
    def _algorithms(cls, value: Any) -> tuple[AlgorithmItem, ...]:
        return tuple(parse_algorithm(a, f"algorithms[{i}]") for i, a in enumerate(_list(value, "algorithms")))

    @field_validator("sweep", mode="before")
    @classmethod
    def _sweep(cls, value: Any, info: ValidationInfo):
        problems, algorithms = info.data.get("problems"), info.data.get("algorithms")
        if value is None or problems is None or algorithms is None:
            return ()
        return parse_sweep(value, problems, algorithms)

    @field_validator("reports", mode="before")
    @classmethod
    def _reports(cls, value: Any) -> ReportSpec:
        return _validate(ReportSpec, value, "reports")

    @field_validator("reference", mode="before")
    @classmethod
    def _reference(cls, value: Any) -> ReferenceSpec | None:
        return None if value is None else _validate(ReferenceSpec, value, "reference")

    @field_validator("claim", mode="before")
    @classmethod
    def _claim(cls, value: Any) -> ClaimSpec | None:
        return None if value is None else _validate(ClaimSpec, value, "claim")

    @field_validator("run", mode="before")
    @classmethod
    def _run(cls, value: Any) -> dict[str, Any]:
        return _run_table(value, "[run]", section=True)

    @model_validator(mode="after")
    def _across_fields(self) -> "SectionSpec":
        for kind, items in (("problem", self.problems), ("algorithm", self.algorithms)):
            seen: set[str] = set()
            for item in items:
                if item.label in seen:
                    raise ConfigError(f"two {kind}s have the label '{shorten(item.label)}'; give each a distinct 'label'")
                seen.add(item.label)
        self._check_reports()
        self._check_reference()
        self._check_claim()
        self._check_cells()
        return self

    def _check_reports(self) -> None:
        reports, labels = self.reports, {a.label for a in self.algorithms}
        for key in ("baseline", "highlight"):
            label = getattr(reports, key)
            if label is not None and (self.sweep or label not in labels):
                raise ConfigError(f"reports.{key} = {label!r} must be the label of one of the "
                                  f"section's algorithms (in a comparison section, not a [sweep])")
        for a, b in reports.pairs:
            for label in (a, b):
                if label not in labels:
                    raise ConfigError(f"reports.pairs: unknown algorithm label '{label}'; "
                                      f"algorithm labels: {', '.join(sorted(labels))}")
            if a == b:
                raise ConfigError(f"reports.pairs: '{a}' is compared with itself")
        if reports.pairs and self.sweep:
            raise ConfigError("reports.pairs compares algorithms of a comparison section, not a [sweep]")

    def _check_reference(self) -> None:
        reference = self.reference
        if reference is None:
            return
        p_labels, a_labels = {p.label for p in self.problems}, {a.label for a in self.algorithms}
        for p_label, row in reference.values.items():
            if p_label not in p_labels:
                raise ConfigError(f"reference.values: unknown problem label '{p_label}'; "
                                  f"problem labels: {', '.join(sorted(p_labels))}")
            for a_label, value in row.items():
                if a_label not in a_labels:
                    raise ConfigError(f"reference.values.{p_label}: unknown algorithm label '{a_label}'; "
                                      f"algorithm labels: {', '.join(sorted(a_labels))}")
                if not math.isfinite(value):
                    raise ConfigError(f"reference.values.{p_label}.{a_label} = {value!r} must be finite")
        if self.sweep:
            raise ConfigError("a [reference] needs a comparison section, not a [sweep]")
        if reference.stand_in is not None and not any(reference.stand_in in row for row in reference.values.values()):
            raise ConfigError(f"reference.stand_in = {reference.stand_in!r} is not a label of reference.values")

    def _check_claim(self) -> None:
        claim = self.claim
        if claim is None:
            return
        for kind, label, items in (("algorithm", claim.best, self.algorithms), ("problem", claim.problem, self.problems)):
            labels = {i.label for i in items}
            if label is not None and label not in labels:
                raise ConfigError(f"claim: unknown {kind} label '{label}'; {kind} labels: {', '.join(sorted(labels))}")

    def _check_cells(self) -> None:
        try:
            cells = self.cells()
        except ValidationError as exc:
            raise ConfigError(format_validation_error("sweep", exc)) from None
        identities: dict[tuple[str, str], Cell] = {}
        for cell in cells:
            key = (cell.problem.label, cell.algorithm.label)
            other = identities.get(key)
            if other is not None and (other.problem.spec != cell.problem.spec or other.algorithm.spec != cell.algorithm.spec):
                raise ConfigError(f"two different cells are both labelled {key[1]} on {key[0]}; rename one")
            identities[key] = cell
        for kind, labels in (("problem", [c.problem.label for c in cells] + [c.group for c in cells]),
                             ("algorithm", [c.algorithm.label for c in cells] + [c.row for c in cells])):
            folders: dict[str, str] = {}
            for label in dict.fromkeys(labels):
                other = folders.setdefault(slug(label).lower(), label)
                if other != label:
                    raise ConfigError(f"the {kind} labels '{shorten(other)}' and '{shorten(label)}' map to the same "
                                      f"folder or file name '{slug(label)}'; rename one")

    def run_for(self, cell: Cell) -> dict[str, Any]:
        """``{"kind", "run"}`` of a cell's :class:`~metaswarm.tools.config.RunSpec`; empty for optimisation runs."""
        params = {**self.run, **cell.problem.run, **cell.algorithm.run}
        kind = params.pop("kind", "optimize")
        if kind == "optimize" and not params:
            return {}
        return {"kind": kind, "run": params}

    @property
    def is_sweep(self) -> bool:
        return bool(self.sweep)

    def cells(self) -> list[Cell]:
        """The cells in report order: problem-major for comparisons, parameter-major for sweeps."""
        return section_cells(self)

    def termination_for(self, cell: Cell) -> TerminationSpec:
        """The section's termination with the algorithm's own replacements, if any."""
        if not cell.algorithm.termination:
            return self.termination
        return TerminationSpec.model_validate({**self.termination.model_dump(), **cell.algorithm.termination})

    def runs_for(self, *, quick: bool = False, override: int | None = None) -> int:
        if override is not None:
            return override
        if quick and self.quick_runs is not None:
            return self.quick_runs
        return self.runs


def parse_sweep(data: Any, problems, algorithms):
    """``[sweep]``: ``"problem.PARAM"``/``"algorithm.PARAM"`` = values, each set in the base."""
    if not isinstance(data, dict) or not data:
        raise ConfigError("[sweep] must be a table of \"problem.PARAM\" / \"algorithm.PARAM\" = [values]")
    if len(problems) != 1 or len(algorithms) != 1:
        raise ConfigError(f"a [sweep] varies one problem and one algorithm: give exactly one of each "
                          f"(found {len(problems)} problems, {len(algorithms)} algorithms)")
    out = []
    for key, values in data.items():
        target, dot, param = key.partition(".")
        if target not in ("problem", "algorithm") or not dot or not param:
            raise ConfigError(f"sweep key '{key}' is invalid: write \"problem.PARAM\" or \"algorithm.PARAM\"")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"sweep.{key} must be a non-empty list of values")
        spec = problems[0].spec if target == "problem" else algorithms[0].spec
        if target == "algorithm" and param == "constraint_handling":
            if algorithms[0].constraint_handling is None:
                raise ConfigError(f"sweep.{key}: set constraint_handling in the base algorithm too; the sweep holds "
                                  f"it there while the other values vary")
            for value in values:
                check_constraint_handling(value, {}, f"sweep.{key}")
        elif isinstance(spec, ComposedAlgorithmSpec):
            if param not in ("population_size", "planned_iterations"):
                raise ConfigError(f"sweep.{key}: a composed algorithm sweeps only population_size or planned_iterations")
        elif param not in spec.params:
            raise ConfigError(f"sweep.{key}: set {param} in the base {target} too; the sweep holds it "
                              f"there while the other parameters vary")
        if len({_fmt(v) for v in values}) != len(values):
            raise ConfigError(f"sweep.{key} lists a value twice")
        out.append((target, param, tuple(values)))
    return tuple(out)


def parse_section(data: dict[str, Any], *, name: str, where: str, defaults: dict[str, Any] | None = None,
                  base: Path | None = None, registry=None, allowed_modules=()) -> SectionSpec:
    """Validate one section (a mapping as read from TOML); errors start with ``where``.

    ``base``: the folder relative problem paths (e.g. a UCAV ``scenario``) are taken against, and
    where modules that ``module:function`` problems name may lie; ``allowed_modules``: other
    modules the user allowed (:func:`metaswarm.core.problem.check_reference`).
    """
    try:
        return SectionSpec.model_validate(data, context={"name": name, "defaults": defaults or {}, "base": base,
                                                         "registry": registry, "allowed_modules": allowed_modules})
    except ValidationError as exc:
        raise config_error(where, exc) from None


@dataclass(frozen=True)
class ExperimentSpec:
    """An experiment: its sections (one, or a suite's parts) and the file it was read from."""

    name: str
    title: str
    description: str
    sections: tuple[SectionSpec, ...]
    source: str
