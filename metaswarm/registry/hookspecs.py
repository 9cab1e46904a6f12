"""The hooks a metaswarm plugin implements. Their docstrings are the reference.

A plugin is a module (or object) registered under the entry-point group
``metaswarm.plugins``; it implements any subset of these hooks with
``@metaswarm.hookimpl``. The built-in plugins use exactly the same hooks.

Example::

    from metaswarm import hookimpl

    @hookimpl
    def metaswarm_operators():
        return [MyOperator]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:
    import numpy as np

    from metaswarm.constraints.rule import ConstraintMethod
    from metaswarm.registry.entries import AlgorithmEntry, Command, ExperimentEntry, ProblemEntry, RunKind
    from metaswarm.core.operator import Operator
    from metaswarm.core.problem import Problem

PROJECT = "metaswarm"
hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def metaswarm_operators() -> "Sequence[type[Operator]]":
    """Return the operator classes this plugin provides.

    Each class sets ``name`` (unique across all plugins), ``description`` (one line) and
    ``Params`` (a :class:`metaswarm.Params` model: hyperparameters with defaults and ranges), and
    implements ``step(state, ctx) -> dict`` (and optionally ``setup(state, ctx) -> dict | None``).
    The class attributes ``requires``, ``provides``, ``setup_provides``, ``per_individual``,
    ``resizes_population``, ``keeps_in_bounds`` and ``deterministic`` describe the fields it
    reads and writes and let the engine and the conformance suite check compositions. Operators
    compare rows only through ``ctx.rule`` (spec C9). They become usable by name in composed
    pipelines (``[[algorithm.phases]]`` in a run file) and appear in ``metaswarm list``.
    """


@hookspec
def metaswarm_algorithms() -> "Sequence[AlgorithmEntry]":
    """Return :class:`~metaswarm.registry.entries.AlgorithmEntry` objects: named, parameterised algorithms.

    ``AlgorithmEntry(name, build, params, description)``: ``build(validated_params)`` returns an
    :class:`~metaswarm.core.optimizer.Optimizer`. The registry validates the user's values with
    the ``params`` model (errors name the field, the value and the range) before calling
    ``build``. A population-based algorithm's model inherits :class:`metaswarm.SwarmParams` and
    the ``Params`` of its operators, and builds them with :func:`metaswarm.configured`.
    """


@hookspec
def metaswarm_constraint_methods() -> "Sequence[type[ConstraintMethod]]":
    """Return the constraint-handling method classes this plugin provides (spec C5–C9).

    Each is a subclass of :class:`~metaswarm.constraints.ConstraintMethod` that sets ``name``
    (unique across all plugins: a name registered twice disables both plugins, as for
    operators), ``description`` (one line, citing its paper or spec item) and ``Params`` (a
    pydantic model of its hyperparameters), and implements ``make_rule(problem, rng)``: the
    :class:`~metaswarm.constraints.ComparisonRule` of one run on a constrained problem. The rule
    must

    - implement ``better`` (strict, elementwise), ``order`` (indices best first) and ``best``
      consistently: ``order(...)[0]`` is never worse than ``best(...)`` and ``better(a, a)`` is False;
    - keep every run state it has (a level, a schedule) in ``state()``/``restore()`` (plain data,
      kept in checkpoints) and draw randomness only from the ``rng`` it was given;
    - leave unconstrained problems alone: :meth:`ConstraintMethod.rule` hands those the base
      cost rule whatever the method, so an unconstrained run is the same under every method.

    Methods are selected by name with ``constraint_handling=`` (``minimize``, a run file's
    ``[run]`` or top level, ``metaswarm run --constraint-handling NAME``) and appear in
    ``metaswarm list`` and ``metaswarm describe NAME``. The standard plugin registers the four
    built-ins: ``penalty`` (C5), ``feasibility`` (C6), ``epsilon`` (C7), ``stochastic_ranking`` (C8).
    """


@hookspec
def metaswarm_problems() -> "Sequence[ProblemEntry]":
    """Return :class:`~metaswarm.registry.entries.ProblemEntry` objects: named, parameterised problems.

    ``ProblemEntry(name, build, params, description, examples)``: ``build(validated_params)``
    returns a :class:`~metaswarm.core.problem.Problem`. ``examples`` lists parameter sets the
    conformance suite builds (default: the defaults alone); give one when a parameter is required.
    """


@hookspec
def metaswarm_commands() -> "Sequence[Command]":
    """Return :class:`~metaswarm.registry.entries.Command` objects: subcommands of the ``metaswarm`` CLI.

    ``Command(name, help, configure, run, description)``: ``configure(parser)`` adds argparse
    arguments; ``run(args) -> int`` returns the exit code. Raise
    :class:`~metaswarm.base.errors.MetaswarmError` (or ``ConfigError``) for bad input: the CLI
    prints its message on one line and exits with code 2. The core's own commands (``list``,
    ``describe``, ``run``, ``experiment``, ``reproduce``) come through this hook too; a plugin's
    command of the same name as a core one is refused.
    """


@hookspec
def metaswarm_experiments() -> "Sequence[ExperimentEntry]":
    """Return bundled experiments (:class:`~metaswarm.registry.entries.ExperimentEntry`), run by name with
    ``metaswarm reproduce NAME``.

    ``ExperimentEntry(name, path, description)``: ``path`` is the experiment's spec file (TOML).
    """


@hookspec
def metaswarm_run_kinds() -> "Sequence[RunKind]":
    """Return :class:`~metaswarm.registry.entries.RunKind` objects: kinds of run other than optimisation
    (e.g. flying a plan and replanning), used by experiment specs with ``[run] kind = NAME``.

    ``RunKind(name, params, execute, description)``: its parameters come from ``[run]`` and from
    the ``run`` tables of problems and algorithms. ``execute(spec, params, problem, registry) ->
    (Result, metrics)`` does one run of the ``RunSpec`` ``spec`` (problem, algorithm, seed) with
    the validated ``params`` model on the problem built from ``spec.problem``; it must be
    deterministic for a seed, so that resumed and parallel experiments agree. The UCAV plugin
    registers ``flight``.
    """


@hookspec(firstresult=True)
def metaswarm_solution_metrics(problem: "Problem", x: "np.ndarray") -> "Mapping[str, Any] | None":
    """Describe a solution of ``problem`` beyond its cost (e.g. ``{"feasible": True, ...}``).

    Return ``None`` for problems this plugin does not know (the first non-``None`` answer is
    used). Reports use a ``feasible`` key, where present, for the share of runs whose best
    solution is feasible, a ``feasible_recheck`` key (an independent check of it) for a second
    share, and ``feasible_note`` (one sentence on how ``feasible`` is decided) as a line of text;
    ``metaswarm run`` prints them.
    """


@hookspec(firstresult=True)
def metaswarm_solution_report(
    problem: "Problem", solutions: "Mapping[str, np.ndarray]", out_dir: Path
) -> "Sequence[Path] | None":
    """Write domain files and figures for the best solution of each algorithm.

    ``solutions`` maps an algorithm label to its best decision vector. Write into ``out_dir``
    and return the paths written, or ``None`` for problems this plugin does not know (the first
    non-``None`` answer is used). The CLI calls this for ``metaswarm run --out`` (one solution)
    and experiment reports (one per algorithm).
    """
