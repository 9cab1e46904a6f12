"""The bbob suites as experiments: planning, observed runs, and COCO's data folders.

A suite is algorithms × dimensions × functions × instances; each combination is one run (COCO
uses instances, not repetitions, as its independent trials), with the budget
``budget_multiplier × d`` FEs and the target ``f_opt + precision`` (COCO's final target, 1e-8).
The runs go through the experiment runner (:func:`metaswarm.experiments.runner.run_tasks`:
seeds, local workers or Dask, one atomic checksummed record per run, ``--resume``).

Each run is observed by COCO's own ``bbob`` observer, in a private temporary folder; the files
it writes travel back inside the run's record (``metrics.coco_data``). COCO's data folder of
every algorithm (``coco/<algorithm>/``) is then assembled from the records, instance by
instance, as the observer would have written a sequential run of the suite, so a killed run
never leaves half a data set behind and ``cocopp`` reads the folder unchanged.

A suite file's ``suite`` field names COCO's suite: ``"bbob"`` (the default) or
``"bbob-constrained"`` (functions 1–54, spec "Benchmarks"), whose runs compare rows by the
constraint-handling method of their algorithm's table (``constraint_handling``,
``constraint_params``, as in experiment files; spec C5–C9; default ``feasibility``) and whose
observer is COCO's ``bbob-constrained`` logger (it records f- and constraint evaluations).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from metaswarm import ConfigError, MetaswarmError
from metaswarm.tools.config import AnyAlgorithmSpec, ProblemSpec, RunSpec, TerminationSpec, algorithm_spec
from metaswarm.experiments.seeds import run_seed
from metaswarm.experiments.store import Store, Task, plain, slug, task_key
from metaswarm.base.io import read_mapping, write_text_atomic

from .bbob import BBOB_DIMENSIONS, optimum
from .constrained import FUNCTIONS as CONSTRAINED_FUNCTIONS, SUITE_NAME as CONSTRAINED, constrained_optimum

SECTION = "coco"
SUITE_KEYS = {"title", "description", "seed", "dims", "functions", "instances", "budget_multiplier", "precision",
              "algorithms", "suite"}

#: COCO's suites a suite file may name, and the number of functions of each.
COCO_SUITES = {"bbob": 24, CONSTRAINED: len(CONSTRAINED_FUNCTIONS)}

#: Keys of an algorithm's table that say how its runs compare rows (bbob-constrained only).
HANDLING_KEYS = ("constraint_handling", "constraint_params")


@dataclass(frozen=True)
class CocoSuite:
    """What to run: ``algorithms`` are ``(label, spec)`` pairs."""

    algorithms: tuple[tuple[str, AnyAlgorithmSpec], ...]
    dims: tuple[int, ...] = (2, 3, 5, 10, 20)
    functions: tuple[int, ...] = tuple(range(1, 25))
    instances: tuple[int, ...] = tuple(range(1, 16))
    budget_multiplier: float = 1e4
    precision: float = 1e-8
    seed: int = 2009
    title: str = "bbob"
    description: str = ""
    source: str = ""
    #: COCO's suite: "bbob" or "bbob-constrained"
    suite: str = "bbob"
    #: label -> (constraint_handling, constraint_params) of the algorithms whose table names one
    handling: tuple[tuple[str, str, tuple[tuple[str, Any], ...]], ...] = ()

    def budget(self, dim: int) -> int:
        return max(1, int(self.budget_multiplier * dim))

    @property
    def labels(self) -> list[str]:
        return [label for label, _ in self.algorithms]

    @property
    def constrained(self) -> bool:
        return self.suite == CONSTRAINED

    def handling_of(self, label: str) -> dict[str, Any]:
        """The ``constraint_handling``/``constraint_params`` fields of a run of ``label`` (empty: the default)."""
        for name, method, params in self.handling:
            if name == label:
                return {"constraint_handling": method, "constraint_params": dict(params)}
        return {}


def parse_indices(text: Any, what: str, allowed: Iterable[int] | None = None, low: int = 1, high: int | None = None) -> tuple[int, ...]:
    """``"1-5,8"``, ``"2,3,5"``, ``[1, 2]`` or ``3`` → sorted unique indices; errors name ``what``."""
    allowed = tuple(allowed) if allowed is not None else None
    if isinstance(text, bool):
        raise ConfigError(f"{what} = {text!r} is invalid: give numbers such as 1-5,8")
    if isinstance(text, int):
        items = [text]
    elif isinstance(text, (list, tuple)):
        items = []
        for v in text:
            items += list(parse_indices(v, what, allowed, low, high))
    elif isinstance(text, str):
        items = []
        for part in (p.strip() for p in text.split(",")):
            m = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
            if not m:
                raise ConfigError(f"{what} = {text!r} is invalid: give numbers and ranges such as 1-5,8")
            a, b = int(m.group(1)), int(m.group(2) or m.group(1))
            if b < a:
                raise ConfigError(f"{what} = {text!r} is invalid: the range {part} is empty")
            top = high if high is not None else (max(allowed) if allowed is not None else None)
            if a < low or (top is not None and b > top):   # checked before the range is expanded
                raise ConfigError(f"{what}: {part} is out of range {low}-{top}")
            items += range(a, b + 1)
    else:
        raise ConfigError(f"{what} = {text!r} is invalid: give numbers such as 1-5,8")
    out = tuple(sorted(set(items)))
    if not out:
        raise ConfigError(f"{what} is empty")
    for v in out:
        if allowed is not None and v not in allowed:
            raise ConfigError(f"{what}: {v} is not available; choose from {', '.join(map(str, allowed))}")
        if v < low or (high is not None and v > high):
            raise ConfigError(f"{what}: {v} is out of range {low}-{high}")
    return out


def parse_algorithms(items: Sequence[Any], where: str) -> tuple[tuple[str, AnyAlgorithmSpec], ...]:
    """Algorithm names or tables (``{name = "pso", label = "PSO", population_size = 40}``)."""
    return parse_algorithm_tables(items, where, allow_handling=False)[0]


def parse_algorithm_tables(items: Sequence[Any], where: str, *, allow_handling: bool = True
                           ) -> tuple[tuple[tuple[str, AnyAlgorithmSpec], ...], tuple]:
    """Algorithm names or tables, and the constraint handling of those that name one
    (``{name = "jade", constraint_handling = "epsilon", constraint_params = { cp = 3.0 }}``),
    each method checked against the registry before any run."""
    from metaswarm.experiments.spec.items import check_constraint_handling

    out: list[tuple[str, AnyAlgorithmSpec]] = []
    handling = []
    for i, item in enumerate(items):
        data = {"name": item} if isinstance(item, str) else item
        if not isinstance(data, dict):
            raise ConfigError(f"{where}: algorithms[{i}] must be a name or a table with 'name'")
        data = dict(data)
        label = data.pop("label", None)
        method, params = data.pop("constraint_handling", None), data.pop("constraint_params", None)
        if (method is not None or params is not None) and not allow_handling:
            raise ConfigError(f"{where}: algorithms[{i}]: constraint_handling is set in a suite file's algorithm "
                              f"table (suite = \"bbob-constrained\")")
        check_constraint_handling(method, {} if params is None else params, f"{where}: algorithms[{i}]")
        try:
            spec = algorithm_spec(data)
        except ConfigError as exc:
            raise ConfigError(f"{where}: algorithms[{i}]: {str(exc).removeprefix('algorithm: ')}") from None
        label = label if label is not None else spec.label
        if not isinstance(label, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.+-]*", label):
            raise ConfigError(f"{where}: algorithms[{i}]: label = {label!r} is invalid: use letters, digits, "
                              f"'_', '-', '+' and '.' (it names COCO's data folder)")
        out.append((label, spec))
        if method is not None:
            handling.append((label, method, tuple(sorted(dict(params or {}).items()))))
    if not out:
        raise ConfigError(f"{where}: no algorithm given")
    labels = [label for label, _ in out]
    for label in labels:
        if labels.count(label) > 1 or [l.lower() for l in labels].count(label.lower()) > 1:
            raise ConfigError(f"{where}: algorithm label '{label}' appears twice; give each a distinct label")
    return tuple(out), tuple(handling)


def suite_from_mapping(data: dict[str, Any], where: str, source: str = "") -> CocoSuite:
    """A suite file (TOML): the keys of :class:`CocoSuite`, ``[[algorithms]]`` as in experiment files."""
    unknown = sorted(set(data) - SUITE_KEYS)
    if unknown:
        raise ConfigError(f"{where}: unknown field(s) {', '.join(map(repr, unknown))}; allowed: {', '.join(sorted(SUITE_KEYS))}")
    kwargs: dict[str, Any] = {"source": source}
    name = data.get("suite", "bbob")
    if name not in COCO_SUITES:
        raise ConfigError(f"{where}: suite = {name!r} is invalid: choose from {', '.join(map(repr, COCO_SUITES))}")
    kwargs["suite"] = name
    if "algorithms" in data:
        algs = data["algorithms"]
        kwargs["algorithms"], handling = parse_algorithm_tables(algs if isinstance(algs, list) else [algs], where)
        if handling and name != CONSTRAINED:
            raise ConfigError(f"{where}: constraint_handling applies to suite = \"{CONSTRAINED}\"; "
                              f"the {name} suite has no constraints")
        kwargs["handling"] = handling
    else:
        raise ConfigError(f"{where}: missing 'algorithms' (names or [[algorithms]] tables)")
    if "dims" in data:
        kwargs["dims"] = parse_indices(data["dims"], f"{where}: dims", BBOB_DIMENSIONS)
    if "functions" in data:
        kwargs["functions"] = parse_indices(data["functions"], f"{where}: functions", high=COCO_SUITES[name])
    elif name == CONSTRAINED:
        kwargs["functions"] = CONSTRAINED_FUNCTIONS
    if "instances" in data:
        kwargs["instances"] = parse_indices(data["instances"], f"{where}: instances", high=10_000)
    for key, kind in (("budget_multiplier", float), ("precision", float), ("seed", int)):
        if key in data:
            v = data[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or (kind is int and not isinstance(v, int)):
                raise ConfigError(f"{where}: {key} = {v!r} is invalid: must be a number")
            if key == "budget_multiplier":
                check_budget_multiplier(v, f"{where}: budget_multiplier")
            elif (key == "seed" and v < 0) or (key != "seed" and not (v > 0 and math.isfinite(v))):
                raise ConfigError(f"{where}: {key} = {v!r} is invalid: must be {'>= 0' if key == 'seed' else '> 0'}")
            kwargs[key] = kind(v)
    for key in ("title", "description"):
        if key in data:
            if not isinstance(data[key], str):
                raise ConfigError(f"{where}: {key} must be a string")
            kwargs[key] = data[key]
    return CocoSuite(**kwargs)


#: Largest budget multiplier (``B`` of ``B × d`` FEs per run) a suite or ``--budget-multiplier`` takes.
MAX_BUDGET_MULTIPLIER = 1e9


def check_budget_multiplier(value: float, what: str) -> None:
    """Refuse a budget multiplier that is not a number in ``(0, MAX_BUDGET_MULTIPLIER]``."""
    if not (value > 0 and value <= MAX_BUDGET_MULTIPLIER):
        raise ConfigError(f"{what} {value:g} is invalid: must be > 0 and at most {MAX_BUDGET_MULTIPLIER:g} "
                          f"(a run's budget is that times the dimension, in FEs)")


def load_suite(path: str | Path) -> CocoSuite:
    return suite_from_mapping(read_mapping(path), str(path), source=str(path))


def bundled_suites() -> dict[str, str]:
    """The suite files shipped in ``experiments/``: name (the file's stem) → file name."""
    from importlib import resources

    folder = resources.files(__package__).joinpath("experiments")
    return {Path(item.name).stem: item.name for item in folder.iterdir() if item.name.endswith(".toml")}


# ------------------------------------------------------------------------------------- planning
def problem_id(function: int, instance: int, dim: int, suite: str = "bbob") -> str:
    """COCO's id of a problem, ``bbob_f008_i03_d05`` (``bbob-constrained_f008_i03_d05``)."""
    return f"{suite}_f{function:03d}_i{instance:02d}_d{dim:02d}"


def plan_suite(suite: CocoSuite) -> list[Task]:
    """One task per algorithm × dimension × function × instance, with the target ``f_opt + precision``
    (on bbob-constrained, met only by a feasible row) and the algorithm's constraint handling."""
    if suite.suite not in COCO_SUITES:
        raise ConfigError(f"suite {suite.suite!r} is not one of {', '.join(COCO_SUITES)}")
    if suite.handling and not suite.constrained:
        raise ConfigError(f"constraint_handling applies to the {CONSTRAINED} suite only")
    bad = [f for f in suite.functions if f > COCO_SUITES[suite.suite]]
    if bad:
        raise ConfigError(f"{suite.suite} has functions 1-{COCO_SUITES[suite.suite]}; {bad[0]} does not exist")
    solution = constrained_optimum if suite.constrained else optimum
    tasks = []
    targets = {}
    for d in suite.dims:
        for f in suite.functions:
            for i in suite.instances:
                targets[(f, i, d)] = solution(f, i, d)[1] + suite.precision
    for label, spec in suite.algorithms:
        handling = suite.handling_of(label)
        for d in suite.dims:
            for f in suite.functions:
                for i in suite.instances:
                    pid = problem_id(f, i, d, suite.suite)
                    seed = run_seed(suite.seed, pid, label, 0)
                    run = RunSpec(problem=ProblemSpec(name=suite.suite, params={"function": f, "instance": i, "dim": d}),
                                  algorithm=spec,
                                  termination=TerminationSpec(evaluations=suite.budget(d), target=targets[(f, i, d)]),
                                  seed=seed, **handling)
                    run_spec = run.model_dump(mode="json")
                    path = f"records/{SECTION}/{slug(label)}/{pid}/run-0000.json"
                    tasks.append(Task(SECTION, pid, label, 0, seed, run_spec, task_key(run_spec), path))
    return tasks


# ------------------------------------------------------------------------------------- one run
def execute_coco_run(task: Task) -> dict[str, Any]:
    """One observed run: the payload of :func:`metaswarm.experiments.runner.execute_run`, whose
    ``metrics`` also hold COCO's evaluation count and the files its observer wrote.

    The observer (COCO's logger of the problem's suite) writes below the working directory, so
    the run changes into a temporary one while it lasts. A difference between metaswarm's FE
    count and COCO's is an error; on bbob-constrained, so is one between metaswarm's FE count
    and COCO's count of constraint evaluations (each row evaluates both once).
    """
    import cocoex

    from metaswarm.registry import get_registry

    cocoex.log_level("warning")
    cpu0 = time.process_time()
    registry = get_registry()
    spec = RunSpec.model_validate(task.run_spec)
    problem = spec.problem.build(registry)
    optimizer = spec.algorithm.build(registry)
    info = f"metaswarm {task.algorithm_label} {spec.algorithm.model_dump_json()}".replace('"', "'")
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="metaswarm-coco-") as tmp:
        os.chdir(tmp)
        try:
            observer = cocoex.Observer(spec.problem.name, f'result_folder: run algorithm_name: {task.algorithm_label} '
                                                          f'algorithm_info: "{info}"')
            problem.observe(observer)
            result = spec.execute(registry, problem=problem, optimizer=optimizer)
            metrics = dict(registry.solution_metrics(problem, result.best_x) or {})
            coco_evaluations = int(problem.coco.evaluations)
            constraint_evaluations = int(problem.coco.evaluations_constraints) if problem.n_ieq else None
            problem.free()
        finally:
            os.chdir(cwd)
        root = Path(tmp) / "exdata" / "run"
        files = {p.relative_to(root).as_posix(): p.read_text(encoding="utf-8")
                 for p in sorted(root.rglob("*")) if p.is_file()}
    if coco_evaluations != result.evaluations:
        raise MetaswarmError(f"{task.problem_label}: metaswarm counted {result.evaluations} FEs, COCO counted "
                             f"{coco_evaluations}")
    if constraint_evaluations is not None:
        if constraint_evaluations != result.evaluations:
            raise MetaswarmError(f"{task.problem_label}: metaswarm counted {result.evaluations} FEs, COCO counted "
                                 f"{constraint_evaluations} constraint evaluations")
        metrics.update(coco_constraint_evaluations=constraint_evaluations)
    metrics.update(coco_evaluations=coco_evaluations, coco_data=files)
    return {"key": task.key, "result": plain(result.to_dict()), "metrics": plain(metrics),
            "cpu_s": time.process_time() - cpu0}


# ------------------------------------------------------------------------------------- COCO's folders
@dataclass
class _Block:
    header: str
    comment: str
    data_path: str
    entries: list[str] = field(default_factory=list)


def export_coco_data(tasks: Sequence[Task], store: Store, out: Path) -> dict[str, Path]:
    """Write COCO's data folder of every algorithm into ``out/<label>/`` from the records.

    Per function, one ``bbobexp_fF.info`` with a block per dimension; per function and
    dimension, the ``.dat``/``.tdat``/``.rdat``/``.mdat`` files of the instances in order:
    what the observer writes for a sequential run of the suite. Returns the folders.
    """
    by_alg: dict[str, list[Task]] = {}
    for t in tasks:
        by_alg.setdefault(t.algorithm_label, []).append(t)
    folders = {}
    for label, group in by_alg.items():
        folder = out / slug(label)
        if folder.exists():
            shutil.rmtree(folder)
        blocks: dict[tuple[int, int], _Block] = {}
        data: dict[str, list[str]] = {}

        def key(t: Task):
            p = t.run_spec["problem"]["params"]
            return (p["function"], p["dim"], p["instance"])

        for task in sorted(group, key=key):
            f, d, _ = key(task)
            files = store.load(task)["metrics"]["coco_data"]
            info_name = next(n for n in files if n.endswith(".info"))
            lines = [line for line in files[info_name].splitlines() if line.strip()]
            path, _, entries = lines[2].partition(", ")
            block = blocks.setdefault((f, d), _Block(lines[0], lines[1], path))
            block.entries.append(entries)
            for name, text in files.items():
                if not name.endswith(".info"):
                    data.setdefault(name, []).append(text)
        infos: dict[int, list[str]] = {}
        for (f, d), b in sorted(blocks.items()):
            infos.setdefault(f, []).extend([b.header, b.comment, f"{b.data_path}, {', '.join(b.entries)}"])
        for f, lines in infos.items():
            write_text_atomic(folder / f"bbobexp_f{f}.info", "\n".join(lines) + "\n")
        for name, texts in data.items():
            write_text_atomic(folder / name, "".join(t if t.endswith("\n") or not t else t + "\n" for t in texts))
        folders[label] = folder
    return folders
