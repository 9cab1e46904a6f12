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

    Each class sets ``name`` (unique across all plugins), ``description`` and ``Params``
    (a pydantic model of its hyperparameters). They become usable by name in composed
    pipelines (``[[algorithm.phases]]`` in a run file) and appear in ``metaswarm list``.
    """


@hookspec
def metaswarm_algorithms() -> "Sequence[AlgorithmEntry]":
    """Return :class:`~metaswarm.registry.entries.AlgorithmEntry` objects: named, parameterised algorithms.

    An entry's ``build(params)`` receives its validated ``params`` model and returns an
    :class:`~metaswarm.core.optimizer.Optimizer`.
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
    """Return :class:`~metaswarm.registry.entries.ProblemEntry` objects: named, parameterised problems."""


@hookspec
def metaswarm_commands() -> "Sequence[Command]":
    """Return extra :class:`~metaswarm.registry.entries.Command` objects for the ``metaswarm`` CLI."""


@hookspec
def metaswarm_experiments() -> "Sequence[ExperimentEntry]":
    """Return bundled experiments (:class:`~metaswarm.registry.entries.ExperimentEntry`), run by name with
    ``metaswarm reproduce NAME``."""


@hookspec
def metaswarm_run_kinds() -> "Sequence[RunKind]":
    """Return :class:`~metaswarm.registry.entries.RunKind` objects: kinds of run other than optimisation
    (e.g. flying a plan and replanning), used by experiment specs with ``[run] kind = NAME``."""


@hookspec(firstresult=True)
def metaswarm_solution_metrics(problem: "Problem", x: "np.ndarray") -> "Mapping[str, Any] | None":
    """Describe a solution of ``problem`` beyond its cost (e.g. ``{"feasible": True, ...}``).

    Return ``None`` for problems this plugin does not know. Reports use a ``feasible`` key,
    where present, for the share of runs whose best solution is feasible, a ``feasible_recheck``
    key (an independent check of it) for a second share, and ``feasible_note`` (one sentence on
    how ``feasible`` is decided) as a line of text.
    """


@hookspec(firstresult=True)
def metaswarm_solution_report(
    problem: "Problem", solutions: "Mapping[str, np.ndarray]", out_dir: Path
) -> "Sequence[Path] | None":
    """Write domain files and figures for the best solution of each algorithm.

    ``solutions`` maps an algorithm label to its best decision vector. Write into ``out_dir``
    and return the paths written, or ``None`` for problems this plugin does not know. The CLI
    calls this for ``metaswarm run --out`` (one solution) and experiment reports (several).
    """
