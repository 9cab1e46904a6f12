"""``minimize``: one call from a function (or a registered problem) to a result, as with scipy.

It sits above the registry and the tools: it builds registered problems and algorithms by name
and reports progress; the engine below it (:mod:`metaswarm.core.optimizer`) knows neither.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.errors import ConfigError
from metaswarm.constraints.rule import ConstraintMethod
from metaswarm.core.checkpoint import Checkpoint
from metaswarm.core.optimizer import Callback, Optimizer
from metaswarm.core.problem import FunctionProblem, Problem, function_bounds
from metaswarm.core.result import Result
from metaswarm.core.termination import Termination, termination as make_termination
from metaswarm.registry import get_registry
from metaswarm.tools.progress import end_run, run_progress

def minimize(
    problem: Problem | str | Callable[[np.ndarray], Any],
    bounds: Any = None,
    termination: Termination | None = None,
    seed: int | None = None,
    *,
    algorithm: Optimizer | str | None = None,
    x0=None,
    vectorized: bool = False,
    workers=None,
    iterations: int | None = None,
    evaluations: int | None = None,
    target: float | None = None,
    callbacks: Sequence[Callback] = (),
    problem_params: dict[str, Any] | None = None,
    checkpoint: str | Path | None = None,
    checkpoint_every: int = 10,
    resume: Checkpoint | str | Path | None = None,
    progress: bool = False,
    constraints: Any = None,
    constraint_handling: ConstraintMethod | str | None = None,
    constraint_params: dict[str, Any] | None = None,
    **algorithm_params: Any,
) -> Result:
    """Minimise a function, a :class:`~metaswarm.core.problem.Problem` or a registered problem.

    Your own function, as with ``scipy.optimize``::

        minimize(func, bounds)                       # func(x) -> float, one point x of shape (d,)
        minimize(func, bounds, vectorized=True)      # func(X) -> (n,), a batch X of shape (n, d)
        minimize(func, [(-5, 5)] * 10, algorithm="pso", evaluations=20_000, seed=1, x0=x_guess)

    ``bounds`` is a sequence of ``(low, high)`` pairs, one per dimension, or an object with
    ``.lb`` and ``.ub`` such as ``scipy.optimize.Bounds``. ``x0`` (a point or ``(k, d)``
    points) replaces the first rows of the first population. ``algorithm`` is a registered
    name (default ``"pppio"``; ``metaswarm list``) or an :class:`Optimizer`; any other keyword
    is one of its hyperparameters (``population_size=60``; ``metaswarm describe NAME``).

    A registered problem or a Problem object takes the algorithm as second argument::

        minimize("rastrigin", "pppio", evaluations=30_000, seed=1, problem_params={"dim": 10})

    The budget: ``termination``, or ``iterations`` / ``evaluations`` / ``target``; none of them:
    the algorithm's planned length. ``workers`` evaluates batches in parallel (a number of
    processes or a Dask ``Client``; the result equals the serial one); ``checkpoint=FILE`` saves
    the run every ``checkpoint_every`` iterations and ``resume=FILE`` continues it. ``progress=True``
    reports on stderr (:mod:`metaswarm.tools.progress`: a bar on a terminal, a line every few seconds
    otherwise).

    Constraints (spec C1–C9), in scipy's form: ``constraints={'type': 'ineq', 'fun': g}`` means
    ``g(x) ≥ 0``; ``'eq'`` dicts, ``scipy.optimize.NonlinearConstraint(fun, lb, ub)`` and lists of
    them are accepted too, and with ``vectorized=True`` every constraint function takes the batch
    ``X`` as the objective does (:mod:`metaswarm.constraints.functions`). ``constraint_handling``
    names how rows compare: ``"feasibility"`` (the default, C6), ``"epsilon"`` (C7),
    ``"stochastic_ranking"`` (C8), ``"penalty"`` (C5), a plugin's, or a
    :class:`~metaswarm.constraints.ConstraintMethod`; ``constraint_params`` its hyperparameters.
    ``result.feasible`` says whether the best point meets the constraints; ``success`` is False
    for an infeasible best, and ``message`` says that no feasible point was found.

    >>> from metaswarm import minimize
    >>> r = minimize(lambda x: float((x ** 2).sum()), [(-5, 5)] * 3, algorithm="random_search",
    ...              evaluations=500, seed=1)
    >>> r.evaluations, r.success
    (500, True)
    >>> r = minimize("sphere", "random_search", evaluations=500, seed=1, problem_params={"dim": 3})
    >>> r.evaluations
    500
    """
    registry = get_registry()
    method = registry.constraint_method(constraint_handling, constraint_params)
    if constraints is not None and isinstance(problem, (str, Problem)):
        raise ConfigError("constraints go with a function; a registered problem or a Problem object declares its own")
    if isinstance(problem, str) or isinstance(problem, Problem):
        if bounds is not None:
            if isinstance(bounds, (str, Optimizer)):
                if algorithm is not None:
                    raise ConfigError("give the algorithm once: as the second argument or as algorithm=")
                algorithm = bounds
            else:
                raise ConfigError("bounds go with a function; a registered problem or a Problem object has its own")
        if isinstance(problem, str):
            given = dict(problem_params or {})
            problem = registry.make_problem(problem, **given)
        else:
            if problem_params:
                raise ConfigError("problem_params go with a problem name; a Problem object is already built")
            given = dict(getattr(problem, "params", None) or {})
    elif callable(problem):
        if bounds is None:
            raise ConfigError("bounds: give one (low, high) pair per dimension, e.g. minimize(f, [(-5, 5)] * 3)")
        if problem_params:
            raise ConfigError("problem_params go with a problem name, not with a function")
        lower, upper = function_bounds(bounds, x0)
        problem = FunctionProblem(problem, lower, upper, vectorized=vectorized, constraints=constraints)
        given = {}
    else:
        raise ConfigError(f"problem: expected a function, a Problem or a registered problem name, got "
                          f"{type(problem).__name__}")
    if algorithm is None:
        algorithm = "pppio"
    if isinstance(algorithm, str):
        algorithm = registry.make_algorithm(algorithm, **algorithm_params)
    elif not isinstance(algorithm, Optimizer):
        raise ConfigError(f"algorithm: expected a registered name or an Optimizer, got {type(algorithm).__name__}")
    elif algorithm_params:
        raise ConfigError("hyperparameters go with an algorithm name; an Optimizer object is already built")
    if termination is None and (iterations is not None or evaluations is not None or target is not None):
        termination = make_termination(iterations=iterations, evaluations=evaluations, target=target)
    report = None
    if progress:
        report, callback = run_progress(algorithm, problem, termination)
        callbacks = [*callbacks, callback]
    try:
        result = algorithm.run(problem, termination, seed, callbacks, workers=workers, x0=x0, checkpoint=checkpoint,
                               checkpoint_every=checkpoint_every, resume=resume, constraint_handling=method)
    except BaseException:
        if report is not None:
            report.close()
        raise
    if report is not None:
        end_run(report, result)
    result.problem_params = given
    return result
