"""Experiment specs (pydantic, TOML): problems × algorithms × runs × budget × base seed.

An experiment file is either one *section* or a *suite* that lists section files in ``parts``.
A section::

    name = "demo"                  # default: the file name without .toml
    title = "PSO against random search"
    seed = 7                       # base seed; every run's seed derives from it and the cell
    runs = 30                      # runs per cell
    quick_runs = 5                 # runs per cell for `metaswarm reproduce` without --full

    [termination]                  # the budget of every run (metaswarm.tools.config.TerminationSpec)
    evaluations = 20000

    [[problems]]                   # metaswarm.tools.config.ProblemSpec, plus an optional label
    name = "sphere"
    label = "sphere-10"
    dim = 10

    [[algorithms]]                 # a named algorithm (metaswarm.tools.config.AlgorithmSpec) ...
    name = "random_search"
    label = "RS"
    population_size = 50

    [[algorithms]]                 # ... or a composed one (metaswarm.tools.config.ComposedAlgorithmSpec)
    label = "my-pipeline"
    steps = ["uniform_sample", "evaluate"]
    termination = { iterations = 300 }   # replaces these fields of [termination] for this one

    [reports]                      # which parts of the report to make (all by default)
    convergence = true
    boxes = true
    solutions = true               # figures of the best solutions, from the problem's plugin
    tests = true                   # rank-sum (exact) and Fisher against the best, Holm-corrected
    alpha = 0.05
    baseline = "RS"                # test against this algorithm instead of each group's best
    highlight = "RS"               # its best solution also gets figures of its own (UCAV: an animation)

    [reference]                    # published values to compare the ordering with
    title = "paper, Table 1"
    statistic = "mean"             # which of our statistics stands beside them
    [reference.values.sphere-10]
    RS = 12.5
    # stand_in = "RS"              # repeat the comparison with each other row in RS's place

A section with a ``[sweep]`` table varies one parameter at a time around its single problem
and algorithm (the parameter analysis of a paper)::

    [sweep]
    "algorithm.population_size" = [20, 50, 100]
    "problem.dim" = [5, 10, 20]

Each swept parameter must be set in the base problem/algorithm: its value there is where the
parameter is held while the others vary, and the base cell is shared by all sweeps.

A suite::

    title = "The paper's comparison"
    seed = 2014                    # default for parts that set none (also runs, quick_runs)
    parts = ["a.toml", "b.toml"]   # relative to this file

Labels name the cells in the report and in the seeds: a run's seed is derived from the base
seed, the problem label, the algorithm label and the run index (:mod:`.seeds`), so adding or
removing a cell never changes another cell's numbers.
"""

from __future__ import annotations

import math
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from metaswarm.tools.config import AlgorithmSpec, AnyAlgorithmSpec, ComposedAlgorithmSpec, ProblemSpec, TerminationSpec, algorithm_spec
from metaswarm.base.errors import ConfigError, config_error, format_validation_error, shorten
from metaswarm.base.io import read_mapping
from metaswarm.base.validation import no_bool_numbers
from metaswarm.experiments.store import slug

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
    #: the algorithm label every other row is tested against; default: the best (lowest mean) of each group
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
    label; default: each problem), has the lowest mean final cost of all cells of the section."""

    title: str = "the claim"
    source: str = ""
    best: str
    problem: str | None = None


@dataclass(frozen=True)
class ProblemItem:
    label: str
    spec: ProblemSpec
    #: parameters of the section's run kind this problem replaces
    run: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class AlgorithmItem:
    label: str
    spec: AnyAlgorithmSpec
    #: fields of the section's termination this algorithm replaces (e.g. an iteration cap)
    termination: dict[str, Any] = field(default_factory=dict)
    #: parameters of the section's run kind this algorithm replaces
    run: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Cell:
    """One problem × algorithm pair of a section; ``group`` names the table it belongs in."""

    problem: ProblemItem
    algorithm: AlgorithmItem
    group: str
    row: str  # the row label inside the group (the algorithm, or the swept value)


@dataclass(frozen=True)
class SectionSpec:
    name: str
    title: str
    description: str
    seed: int
    runs: int
    quick_runs: int | None
    termination: TerminationSpec
    problems: tuple[ProblemItem, ...]
    algorithms: tuple[AlgorithmItem, ...]
    sweep: tuple[tuple[str, str, tuple[Any, ...]], ...]  # (target, parameter, values)
    reports: ReportSpec
    reference: ReferenceSpec | None
    claim: ClaimSpec | None = None
    #: ``[run]``: ``kind`` (a plugin's run kind; default: optimisation) and its parameters
    run: dict[str, Any] = field(default_factory=dict)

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
        if not self.sweep:
            return [Cell(p, a, p.label, a.label) for p in self.problems for a in self.algorithms]
        base_p, base_a = self.problems[0], self.algorithms[0]
        cells = []
        for target, param, values in self.sweep:
            group = f"{target}.{param}"
            for value in values:
                p, a = base_p, base_a
                if not _same(value, _param_of(base_p.spec if target == "problem" else base_a.spec, param)):
                    if target == "problem":
                        p = ProblemItem(f"{base_p.label} {param}={_fmt(value)}", _with_param(base_p.spec, param, value),
                                        base_p.run)
                    else:
                        a = AlgorithmItem(f"{base_a.label} {param}={_fmt(value)}", _with_param(base_a.spec, param, value),
                                          base_a.termination, base_a.run)
                cells.append(Cell(p, a, group, f"{param}={_fmt(value)}"))
        return cells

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


@dataclass(frozen=True)
class ExperimentSpec:
    name: str
    title: str
    description: str
    sections: tuple[SectionSpec, ...]
    source: str


def _fmt(value: Any) -> str:
    return repr(value) if isinstance(value, str) else f"{value:g}" if isinstance(value, float) else str(value)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b)
    return a == b


def _param_of(spec, param: str) -> Any:
    if isinstance(spec, ComposedAlgorithmSpec):
        return getattr(spec, param)
    return spec.params[param]


def _with_param(spec, param: str, value: Any):
    if isinstance(spec, ComposedAlgorithmSpec):
        return spec.model_copy(update={param: value})
    return type(spec)(name=spec.name, params={**spec.params, param: value})


# --------------------------------------------------------------------------------------- parsing
def _validate(model, data: Any, where: str):
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise config_error(where, exc, model) from None


def _parse_problem(data: Any, where: str, base: Path | None = None, registry=None) -> ProblemItem:
    if isinstance(data, str):
        data = {"name": data}
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: expected a table with 'name', got {type(data).__name__}")
    data = dict(data)
    label = data.pop("label", None)
    run = _run_table(data.pop("run", None), where)
    spec = _validate(ProblemSpec, data, where)
    # the label (and so the seeds) comes from the parameters as written, not from where the file lies
    return ProblemItem(_label(label, spec.label, where), _resolve_paths(spec, base, registry), run)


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


def _parse_algorithm(data: Any, where: str) -> AlgorithmItem:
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
    composed = "phases" in data or "steps" in data
    label = None if composed else data.pop("label", None)
    if not composed and "name" not in data:
        raise ConfigError(f"{where}: missing 'name' (a registered algorithm) or 'steps'/'phases' (a composed one)")
    try:
        spec = algorithm_spec(data)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {str(exc).removeprefix('algorithm: ')}") from None
    return AlgorithmItem(_label(label if not composed else spec.label, spec.label, where), spec, overrides, run)


def _label(label: Any, default: str, where: str) -> str:
    if label is None:
        return default
    if not isinstance(label, str) or not label.strip():
        raise ConfigError(f"{where}: label = {label!r} is invalid: must be a non-empty string")
    return label.strip()


def _list(data: dict, key: str, where: str) -> list:
    value = data.get(key)
    if value is None:
        raise ConfigError(f"{where}: missing required field '{key}' (a list of tables: [[{key}]])")
    if isinstance(value, (str, dict)):
        value = [value]
    if not isinstance(value, list) or not value:
        raise ConfigError(f"{where}: '{key}' must be a non-empty list of tables ([[{key}]])")
    return value


def _int_field(data: dict, key: str, where: str, *, minimum: int, default: Any) -> Any:
    value = data.get(key, default)
    if value is None and (key not in data or default is None):
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"{where}: {key} = {value!r} is invalid: must be a whole number >= {minimum}")
    return value


def _text(data: dict, key: str, where: str) -> str:
    value = data.get(key, "")
    if not isinstance(value, str):
        raise ConfigError(f"{where}: {key} = {value!r} is invalid: must be a string")
    return value


def _name(value: Any, where: str) -> str:
    if not isinstance(value, str) or not re.match(NAME_PATTERN, value) or len(value) > MAX_NAME:
        raise ConfigError(
            f"{where}: name = {shorten(repr(value))} is invalid: use at most {MAX_NAME} letters, digits, '_', '-' "
            f"and '.' (it names a folder)"
        )
    return value


def parse_section(data: dict[str, Any], *, name: str, where: str, defaults: dict[str, Any] | None = None,
                  base: Path | None = None, registry=None) -> SectionSpec:
    """Validate one section (a mapping as read from TOML); errors start with ``where``.

    ``base``: the folder relative problem paths (e.g. a UCAV ``scenario``) are taken against.
    """
    defaults = defaults or {}
    unknown = sorted(set(data) - SECTION_KEYS)
    if unknown:
        raise ConfigError(f"{where}: unknown field{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}; "
                          f"allowed: {', '.join(sorted(SECTION_KEYS))}")
    name = _name(data.get("name", name), where)
    seed = _int_field(data, "seed", where, minimum=0, default=defaults.get("seed", 0))
    runs = _int_field(data, "runs", where, minimum=1, default=defaults.get("runs", 10))
    quick_runs = _int_field(data, "quick_runs", where, minimum=1, default=defaults.get("quick_runs"))
    termination = _validate(TerminationSpec, data.get("termination", {}), f"{where}: termination")
    try:
        termination.build()
    except ConfigError as exc:
        raise ConfigError(f"{where}: termination: {exc}") from None
    problems = tuple(_parse_problem(p, f"{where}: problems[{i}]", base, registry)
                     for i, p in enumerate(_list(data, "problems", where)))
    algorithms = tuple(
        _parse_algorithm(a, f"{where}: algorithms[{i}]") for i, a in enumerate(_list(data, "algorithms", where))
    )
    for kind, items in (("problem", problems), ("algorithm", algorithms)):
        seen: set[str] = set()
        for item in items:
            if item.label in seen:
                raise ConfigError(f"{where}: two {kind}s have the label '{shorten(item.label)}'; give each a distinct 'label'")
            seen.add(item.label)
    sweep = _parse_sweep(data.get("sweep"), problems, algorithms, where)
    reports = _validate(ReportSpec, data.get("reports", {}), f"{where}: reports")
    for key in ("baseline", "highlight"):
        label = getattr(reports, key)
        if label is not None and (sweep or label not in {a.label for a in algorithms}):
            raise ConfigError(f"{where}: reports.{key} = {label!r} must be the label of one of the "
                              f"section's algorithms (in a comparison section, not a [sweep])")
    labels = {a.label for a in algorithms}
    for a, b in reports.pairs:
        for label in (a, b):
            if label not in labels:
                raise ConfigError(f"{where}: reports.pairs: unknown algorithm label '{label}'; "
                                  f"algorithm labels: {', '.join(sorted(labels))}")
        if a == b:
            raise ConfigError(f"{where}: reports.pairs: '{a}' is compared with itself")
    if reports.pairs and sweep:
        raise ConfigError(f"{where}: reports.pairs compares algorithms of a comparison section, not a [sweep]")
    reference = None
    if data.get("reference") is not None:
        reference = _validate(ReferenceSpec, data["reference"], f"{where}: reference")
        p_labels = {p.label for p in problems}
        a_labels = {a.label for a in algorithms}
        for p_label, row in reference.values.items():
            if p_label not in p_labels:
                raise ConfigError(f"{where}: reference.values: unknown problem label '{p_label}'; "
                                  f"problem labels: {', '.join(sorted(p_labels))}")
            for a_label, value in row.items():
                if a_label not in a_labels:
                    raise ConfigError(f"{where}: reference.values.{p_label}: unknown algorithm label '{a_label}'; "
                                      f"algorithm labels: {', '.join(sorted(a_labels))}")
                if not math.isfinite(value):
                    raise ConfigError(f"{where}: reference.values.{p_label}.{a_label} = {value!r} must be finite")
        if sweep:
            raise ConfigError(f"{where}: a [reference] needs a comparison section, not a [sweep]")
        if reference.stand_in is not None and not any(reference.stand_in in row for row in reference.values.values()):
            raise ConfigError(f"{where}: reference.stand_in = {reference.stand_in!r} is not a label of reference.values")
    section = SectionSpec(
        name=name, title=_text(data, "title", where) or name, description=_text(data, "description", where),
        seed=seed, runs=runs, quick_runs=quick_runs, termination=termination, problems=problems,
        algorithms=algorithms, sweep=sweep, reports=reports, reference=reference,
        claim=_parse_claim(data.get("claim"), problems, algorithms, where),
        run=_run_table(data.get("run"), f"{where}: [run]", section=True),
    )
    _check_cells(section, where)
    return section


def _parse_sweep(data: Any, problems, algorithms, where: str):
    if data is None:
        return ()
    if not isinstance(data, dict) or not data:
        raise ConfigError(f"{where}: [sweep] must be a table of \"problem.PARAM\" / \"algorithm.PARAM\" = [values]")
    if len(problems) != 1 or len(algorithms) != 1:
        raise ConfigError(f"{where}: a [sweep] varies one problem and one algorithm: give exactly one of each "
                          f"(found {len(problems)} problems, {len(algorithms)} algorithms)")
    out = []
    for key, values in data.items():
        target, dot, param = key.partition(".")
        if target not in ("problem", "algorithm") or not dot or not param:
            raise ConfigError(f"{where}: sweep key '{key}' is invalid: write \"problem.PARAM\" or \"algorithm.PARAM\"")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}: sweep.{key} must be a non-empty list of values")
        spec = problems[0].spec if target == "problem" else algorithms[0].spec
        if isinstance(spec, ComposedAlgorithmSpec):
            if param not in ("population_size", "planned_iterations"):
                raise ConfigError(f"{where}: sweep.{key}: a composed algorithm sweeps only population_size or planned_iterations")
        elif param not in spec.params:
            raise ConfigError(f"{where}: sweep.{key}: set {param} in the base {target} too; the sweep holds it "
                              f"there while the other parameters vary")
        if len({_fmt(v) for v in values}) != len(values):
            raise ConfigError(f"{where}: sweep.{key} lists a value twice")
        out.append((target, param, tuple(values)))
    return tuple(out)


def _check_cells(section: SectionSpec, where: str) -> None:
    try:
        cells = section.cells()
    except ValidationError as exc:
        raise ConfigError(format_validation_error(f"{where}: sweep", exc)) from None
    identities: dict[tuple[str, str], Cell] = {}
    for cell in cells:
        key = (cell.problem.label, cell.algorithm.label)
        other = identities.get(key)
        if other is not None and (other.problem.spec != cell.problem.spec or other.algorithm.spec != cell.algorithm.spec):
            raise ConfigError(f"{where}: two different cells are both labelled {key[1]} on {key[0]}; rename one")
        identities[key] = cell
    for kind, labels in (("problem", [c.problem.label for c in cells] + [c.group for c in cells]),
                         ("algorithm", [c.algorithm.label for c in cells] + [c.row for c in cells])):
        folders: dict[str, str] = {}
        for label in dict.fromkeys(labels):
            other = folders.setdefault(slug(label).lower(), label)
            if other != label:
                raise ConfigError(f"{where}: the {kind} labels '{shorten(other)}' and '{shorten(label)}' map to the same "
                                  f"folder or file name '{slug(label)}'; rename one")


def load_experiment(path: str | Path, registry=None) -> ExperimentSpec:
    """Read an experiment file (a section or a suite of section files); errors name file and field.

    Relative paths in it (``parts``, and problem parameters that are paths) are relative to its folder.
    """
    path = Path(path)
    data = read_mapping(path)
    where = shorten(path)
    if "parts" not in data:
        section = parse_section(data, name=path.stem, where=where, base=path.parent, registry=registry)
        return ExperimentSpec(section.name, section.title, section.description, (section,), str(path))
    unknown = sorted(set(data) - SUITE_KEYS)
    if unknown:
        raise ConfigError(f"{where}: unknown field{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))} "
                          f"in a suite file (it has 'parts'); allowed: {', '.join(sorted(SUITE_KEYS))}")
    parts = data["parts"]
    if not isinstance(parts, list) or not parts or not all(isinstance(p, str) for p in parts):
        raise ConfigError(f"{where}: parts must be a non-empty list of file names")
    defaults = {
        "seed": _int_field(data, "seed", where, minimum=0, default=0),
        "runs": _int_field(data, "runs", where, minimum=1, default=10),
        "quick_runs": _int_field(data, "quick_runs", where, minimum=1, default=None),
    }
    sections = []
    for part in parts:
        part_path = path.parent / part
        part_data = read_mapping(part_path)
        if "parts" in part_data:
            raise ConfigError(f"{part_path}: a part cannot itself have parts")
        sections.append(parse_section(part_data, name=part_path.stem, where=shorten(part_path), defaults=defaults,
                                      base=part_path.parent, registry=registry))
    names = [s.name for s in sections]
    for n in names:
        if names.count(n) > 1:
            raise ConfigError(f"{where}: two parts are named '{n}'; give each a distinct 'name'")
    name = _name(data.get("name", path.stem), where)
    return ExperimentSpec(name, _text(data, "title", where) or name, _text(data, "description", where),
                          tuple(sections), str(path))


def _parse_claim(data, problems, algorithms, where: str) -> ClaimSpec | None:
    if data is None:
        return None
    claim = _validate(ClaimSpec, data, f"{where}: claim")
    for kind, label, items in (("algorithm", claim.best, algorithms), ("problem", claim.problem, problems)):
        labels = {i.label for i in items}
        if label is not None and label not in labels:
            raise ConfigError(f"{where}: claim: unknown {kind} label '{label}'; {kind} labels: {', '.join(sorted(labels))}")
    return claim


__all__ = [
    "AlgorithmItem", "Cell", "ExperimentSpec", "ProblemItem", "ReferenceSpec", "ReportSpec", "SectionSpec",
    "load_experiment", "parse_section", "AlgorithmSpec",
]

