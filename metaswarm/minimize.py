"""``minimize``: one call from a function (or a registered problem) to a result, as with scipy.

It sits above the registry and the tools: it builds registered problems and algorithms by name
and reports progress; the engine below it (:mod:`metaswarm.core.optimizer`) knows neither.

What it adds to :meth:`Optimizer.run <metaswarm.core.optimizer.Optimizer.run>` for a user's
function: scipy's keywords (``args``, ``callback``, ``tol``/``atol``, ``maxiter``, ``maxfev``,
``rng``, ``method``, ``options``...), the default algorithm (:func:`default_algorithm`), its
default budget (:func:`default_evaluations`), the convergence test (:class:`Convergence`) and
the local polish (:func:`polish_result`). One module because these are the parts of one call:
the default budget, the convergence test and the polish each read what the keywords set.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.errors import ConfigError, LimitError
from metaswarm.base.limits import check_memory
from metaswarm.constraints.rule import ConstraintMethod
from metaswarm.core.checkpoint import Checkpoint
from metaswarm.core.optimizer import Callback, Optimizer, read_only_view
from metaswarm.core.problem import FunctionProblem, Problem, flag, function_bounds
from metaswarm.core.result import Result
from metaswarm.core.termination import Termination, termination as make_termination
from metaswarm.registry import get_registry
from metaswarm.tools.progress import end_run, run_progress

#: The default budget: ``maxfev = max(50,000, 20,000 · d)`` (scipy's ``differential_evolution``
#: may spend up to ``15 · d · 1001``, polish apart).
EVALUATIONS_PER_DIMENSION = 20_000
MIN_DEFAULT_EVALUATIONS = 50_000

#: The default algorithm's CMA-ES stopping tolerances of a local run, in the problem's units and
#: tighter than pycma's (``tolfun`` 1e-11, ``tolx`` 1e-11, ``tolxstagnation`` 1e-9): with those, a
#: local run on Ackley's function stops at an error of about 1e-12 to 1e-10, where the function
#: is not smooth enough for the polish to go further (measured in ``benchmarks/bench_minimize.py``:
#: 4e-15 at d = 2, 5, 10 with these).
DEFAULT_CMAES_PARAMS = {"tol_fun": 1e-15, "tol_fun_hist": 1e-16, "tol_x": 1e-16, "tol_x_stagnation": 1e-16}

#: Local runs that must end at the best local run's point before the run has converged.
AGREEMENTS = 2

#: Up to this dimension the default algorithm is ``cmaes`` (its covariance matrix is ``d × d``
#: and its eigendecomposition ``O(d³)``); above it, ``jade`` (``O(n d)`` per generation).
CMAES_MAX_DIMENSION = 200

#: The default convergence tolerances of the default algorithm (see :class:`Convergence`).
DEFAULT_TOL = 1e-8
DEFAULT_ATOL = 1e-8

#: Two local runs of CMA-ES found the same point when they are this close, as a share of the
#: box's width, in every coordinate (:class:`Convergence`).
X_AGREEMENT = 1e-3

#: Two local runs' best values this close agree whatever ``tol`` and ``atol`` say (``atol = 0``
#: with a minimum of 0 would otherwise ask for equal values to the last bit).
VALUE_FLOOR = 1e-12

#: Largest dimension ``minimize`` takes for a function: beyond it, the population alone
#: (``n × d`` floats) is a matter for a purpose-built method, not a one-line call.
MAX_DIMENSION = 1_000_000

#: scipy keywords ``minimize`` does not take, and what to write instead.
SCIPY_EQUIVALENTS = {
    "jac": "no gradients are used: leave jac out",
    "hess": "no Hessian is used: leave hess out",
    "hessp": "no Hessian is used: leave hessp out",
    "popsize": "population_size=N (the number of individuals itself, not a multiple of d)",
    "maxfun": "maxfev=N (or evaluations=N)",
    "disp": "progress=True",
    "strategy": "algorithm='de' and its hyperparameters (metaswarm describe de)",
    "mutation": "algorithm='de' with f=... (metaswarm describe de), or algorithm='jade'",
    "recombination": "algorithm='de' with cr=... (metaswarm describe de)",
    "init": "x0=points, a (k, d) array of start points",
    "updating": "no equivalent: every algorithm updates its population once per iteration",
    "integrality": "no equivalent: variables are continuous",
    "bounds_handling": "boundary=... (metaswarm describe ALGORITHM lists the choices)",
    "hess_inv": "no equivalent",
    "minimizer_kwargs": "no equivalent (minimize is global already)",
}

#: scipy ``options`` keys that are budget or display settings, not hyperparameters.
_OPTION_KEYWORDS = {"maxiter", "maxfev", "maxfun", "disp", "tol", "atol", "xatol", "fatol"}


def minimize(
    problem: Problem | str | Callable[[np.ndarray], Any],
    bounds: Any = None,
    termination: Termination | None = None,
    seed: int | None = None,
    *,
    args: tuple = (),
    algorithm: Optimizer | str | None = None,
    method: str | None = None,
    options: dict[str, Any] | None = None,
    x0=None,
    vectorized: bool = False,
    workers=None,
    iterations: int | None = None,
    evaluations: int | None = None,
    maxiter: int | None = None,
    maxfev: int | None = None,
    target: float | None = None,
    tol: float | None = None,
    atol: float | None = None,
    polish: bool | None = None,
    rng: Any = None,
    callback: Callable[..., Any] | None = None,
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
    ``.lb`` and ``.ub`` such as ``scipy.optimize.Bounds`` (scalar ``lb``/``ub`` take their
    dimension from ``x0``). ``x0`` (a point or ``(k, d)`` points) replaces the first rows of the
    first population. ``args``: extra arguments, ``func(x, *args)``.

    ``algorithm`` (or scipy's ``method``) is a registered name (``metaswarm list``) or an
    :class:`Optimizer`; any other keyword, or scipy's ``options`` dict, holds its
    hyperparameters (``population_size=60``; ``metaswarm describe NAME``). Without one,
    :func:`default_algorithm` picks IPOP-CMA-ES (``cmaes``) up to d = 200 and ``jade`` above,
    or under constraints; the run then stops on convergence (:class:`Convergence`, ``tol`` and
    ``atol``), on a target, or after :func:`default_evaluations` (``max(50,000, 20,000 · d)``), and the best
    point is polished by L-BFGS-B (``polish``; SLSQP under constraints), its evaluations
    counted in ``nfev``, as scipy's ``differential_evolution`` does.

    A registered problem or a Problem object takes the algorithm as second argument::

        minimize("rastrigin", "pppio", evaluations=30_000, seed=1, problem_params={"dim": 10})

    The budget: ``termination``, or ``iterations``/``maxiter``, ``evaluations``/``maxfev``,
    ``target``; none of them: the default budget for the default algorithm, else the
    algorithm's planned length. ``tol``/``atol`` add the convergence test to any algorithm.
    ``seed`` (or scipy's ``rng``: a whole number or a ``numpy.random.Generator``, which gives
    the seed) makes the run reproducible. ``callback`` is scipy's: ``callback(intermediate_result)``
    with a :class:`Result` so far, or the old ``callback(xk)``; returning True or raising
    ``StopIteration`` stops the run. ``callbacks`` are metaswarm's ``callback(state, ctx)`` with
    a read-only view of the state. ``workers`` evaluates batches in parallel (a number of
    processes or a Dask ``Client``; the result equals the serial one); ``checkpoint=FILE``
    saves the run every ``checkpoint_every`` iterations and ``resume=FILE`` continues it.
    ``progress=True`` reports on stderr (:mod:`metaswarm.tools.progress`).

    Constraints (spec C1–C9), in scipy's form: ``constraints={'type': 'ineq', 'fun': g}`` means
    ``g(x) ≥ 0``; ``'eq'`` dicts, ``scipy.optimize.NonlinearConstraint(fun, lb, ub)`` and lists of
    them are accepted too, and with ``vectorized=True`` every constraint function takes the batch
    ``X`` as the objective does (:mod:`metaswarm.constraints.functions`). ``constraint_handling``
    names how rows compare: ``"feasibility"`` (the default, C6), ``"epsilon"`` (C7),
    ``"stochastic_ranking"`` (C8), ``"penalty"`` (C5), a plugin's, or a
    :class:`~metaswarm.constraints.ConstraintMethod`; ``constraint_params`` its hyperparameters.
    ``result.feasible`` says whether the best point meets the constraints; ``success`` is False
    for an infeasible best, and ``message`` says that no feasible point was found.

    ``result.success`` is scipy's: True on convergence or a reached target, False when a
    budget ran out first.

    >>> from metaswarm import minimize
    >>> r = minimize(lambda x: float((x ** 2).sum()), [(-5, 5)] * 3, seed=1)
    >>> r.success, r.fun < 1e-12, r.nfev < 6_000
    (True, True, True)
    >>> r = minimize(lambda x: float((x ** 2).sum()), [(-5, 5)] * 3, algorithm="random_search",
    ...              evaluations=500, seed=1)
    >>> r.evaluations, r.success, r["status"]
    (500, False, 1)
    >>> r = minimize("sphere", "random_search", evaluations=500, seed=1, problem_params={"dim": 3})
    >>> r.evaluations
    500
    """
    registry = get_registry()
    progress = flag("progress", progress)
    method_ = registry.constraint_method(constraint_handling, constraint_params)
    if method is not None:
        if algorithm is not None:
            raise ConfigError("give the algorithm once: method= (scipy's name) or algorithm=")
        if not isinstance(method, str):
            raise ConfigError(f"method = {method!r:.60}: expected a registered algorithm name (metaswarm list)")
        algorithm = method
    hyper = dict(algorithm_params)
    if options is not None:
        if not isinstance(options, dict):
            raise ConfigError(f"options: expected a dict of hyperparameters, got {type(options).__name__}")
        for key, value in options.items():
            if key in ("maxiter",):
                maxiter = _once("maxiter", maxiter, value)
            elif key in ("maxfev", "maxfun"):
                maxfev = _once("maxfev", maxfev, value)
            elif key == "disp":
                progress = flag("options['disp']", value) or progress
            elif key in ("tol", "fatol"):
                tol = _once("tol", tol, value)
            elif key == "atol":
                atol = _once("atol", atol, value)
            elif key in hyper:
                raise ConfigError(f"hyperparameter {key!r} is given twice: in options and as a keyword")
            else:
                hyper[key] = value
    unsupported = sorted(set(hyper) & set(SCIPY_EQUIVALENTS))
    iterations = _once("iterations", iterations, maxiter, "maxiter")
    evaluations = _once("evaluations", evaluations, maxfev, "maxfev")
    seed = _seed_from(seed, rng)
    if termination is not None and not isinstance(termination, Termination):
        raise ConfigError(f"termination = {termination!r:.60} is invalid: pass a Termination such as "
                          f"MaxEvaluations(10_000), or use iterations= / evaluations= / target=")
    if termination is not None and (iterations is not None or evaluations is not None or target is not None):
        raise ConfigError("give the budget once: termination= or iterations=/evaluations=/target= "
                          "(maxiter/maxfev), not both")
    tol, atol = _tolerance("tol", tol), _tolerance("atol", atol)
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
        if args:
            raise ConfigError("args go with a function; a registered problem takes problem_params")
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
        if lower.size > MAX_DIMENSION:
            raise LimitError(f"bounds: dimension {lower.size:,} is over the limit of {MAX_DIMENSION:,} for minimize")
        problem = FunctionProblem(problem, lower, upper, vectorized=vectorized, constraints=constraints,
                                  args=args if isinstance(args, tuple) else (args,))
        given = {}
    else:
        raise ConfigError(f"problem: expected a function, a Problem or a registered problem name, got "
                          f"{type(problem).__name__}")
    chosen = algorithm is None
    if chosen:
        algorithm = default_algorithm(problem.dimension, bool(getattr(problem, "n_ieq", 0) or
                                                              getattr(problem, "n_eq", 0)))
        if algorithm == "cmaes":
            hyper = {**DEFAULT_CMAES_PARAMS, **hyper}
    if isinstance(algorithm, str):
        if unsupported:
            fields = set(registry.algorithm(algorithm).params.model_fields)
            for key in unsupported:
                if key not in fields:
                    raise ConfigError(f"{key!r} is scipy's; metaswarm's equivalent: {SCIPY_EQUIVALENTS[key]}")
        algorithm = registry.make_algorithm(algorithm, **hyper)
    elif not isinstance(algorithm, Optimizer):
        raise ConfigError(f"algorithm: expected a registered name or an Optimizer, got {type(algorithm).__name__}")
    elif hyper:
        raise ConfigError("hyperparameters go with an algorithm name; an Optimizer object is already built")
    if polish is None:
        polish = chosen and isinstance(problem, FunctionProblem)
    polish = flag("polish", polish)
    if termination is None and chosen and evaluations is None:  # also with maxiter: IPOP's generations grow
        evaluations = default_evaluations(problem.dimension)
    if termination is None and (iterations is not None or evaluations is not None or target is not None):
        termination = make_termination(iterations=iterations, evaluations=evaluations, target=target)
    convergence = None
    if chosen or tol is not None or atol is not None:
        default_tol, default_atol = (DEFAULT_TOL, DEFAULT_ATOL) if chosen else (0.0, 0.0)
        convergence = Convergence(algorithm.name, default_tol if tol is None else tol,
                                  default_atol if atol is None else atol)
    run_callbacks = list(_as_list(callbacks))
    if convergence is not None:
        run_callbacks.append(convergence)
    if callback is not None:
        run_callbacks.append(ScipyCallback(callback))
    check_memory(run_memory(algorithm, problem.dimension),
                 f"a run of {algorithm.name} in dimension {problem.dimension:,}")
    report = None
    if progress:
        report, progress_callback = run_progress(algorithm, problem, termination)
        run_callbacks.append(progress_callback)
    try:
        result = algorithm.run(problem, termination, seed, run_callbacks, workers=workers, x0=x0,
                               checkpoint=checkpoint, checkpoint_every=checkpoint_every, resume=resume,
                               constraint_handling=method_)
    except MemoryError:
        raise LimitError(f"the run of {algorithm.name} in dimension {problem.dimension:,} needs more memory than "
                         f"there is: reduce the dimension or the population") from None
    except BaseException:
        if report is not None:
            report.close()
        raise
    if result.stop_reason == "callback" and convergence is not None and convergence.converged:
        result.stop_reason = "convergence"
    if polish and result.stop_reason != "callback" and math.isfinite(result.best_cost):
        remaining = None
        budget = [c.n for c in (termination.criteria if termination is not None else ())
                  if getattr(c, "reason", "") == "max_evaluations"]
        if budget:
            remaining = budget[0] - result.evaluations
        polish_result(result, problem, remaining)
    if report is not None:
        end_run(report, result)
    result.problem_params = given
    return result


def run_memory(algorithm: Optimizer, dimension: int) -> float:
    """A rough estimate of the bytes a run's state holds: about eight ``(n, d)`` arrays of the
    population, and for CMA-ES four ``(d, d)`` matrices (covariance, eigenvectors, updates)."""
    rows = algorithm.params.get("population_size")
    if not isinstance(rows, int) or isinstance(rows, bool):
        rows = 4 + int(3 * math.log(max(dimension, 1)))
    matrices = 4 * dimension * dimension if algorithm.name == "cmaes" else 0
    return 8.0 * (8 * rows * dimension + matrices)


def default_algorithm(dimension: int, constrained: bool = False) -> str:
    """The algorithm ``minimize`` picks when none is named: ``cmaes`` (IPOP-CMA-ES with pycma's
    bound handling) up to :data:`CMAES_MAX_DIMENSION`, ``jade`` above it (a generation costs
    ``O(n d)`` there, against CMA-ES's ``O(d²)`` sampling and ``O(d³)`` eigendecompositions),
    and ``jade`` under constraints: both rank rows by the run's comparison rule (C9), but with an
    optimum on a constraint's boundary IPOP-CMA-ES's restarts do not meet the convergence test
    and spend the whole budget (``benchmarks/bench_minimize_constrained.py``), where JADE converges."""
    if constrained or dimension > CMAES_MAX_DIMENSION:
        return "jade"
    return "cmaes"


def default_evaluations(dimension: int) -> int:
    """The default budget of the default algorithm: ``max(50,000, 20,000 · d)`` evaluations."""
    return max(MIN_DEFAULT_EVALUATIONS, EVALUATIONS_PER_DIMENSION * int(dimension))


class Convergence:
    """The convergence test of ``minimize`` (scipy's ``tol`` and ``atol``), a callback that stops
    the run (``stop_reason = "convergence"``).

    For ``cmaes`` with IPOP restarts: a local run ends when one of CMA-ES's own stopping criteria
    is met, and the next one starts with a larger population. The run has converged when a local
    run ends with a best cost within ``atol + tol · |f|`` of the best end of the local runs
    before it (``f`` at ``x``), at a point within :data:`X_AGREEMENT` of the box's width of
    ``x`` in every coordinate, for the :data:`AGREEMENTS`-th time: local runs from different
    starts and population sizes found the same minimum (equal values alone may be symmetric
    local minima, as on Rastrigin's function). A local run that ends lower elsewhere starts
    the count again. For
    any other algorithm, scipy's ``differential_evolution`` test: the costs of the population
    have a standard deviation at most ``atol + tol · |mean|``.

    Its count of local runs starts again when a run is resumed from a checkpoint.
    """

    def __init__(self, algorithm_name: str, tol: float, atol: float):
        self.by_restarts = algorithm_name == "cmaes"
        self.tol, self.atol = tol, atol
        self.converged = False
        self.restarts: int | None = None
        self.local_best, self.local_x = math.inf, None
        self.best_end, self.best_end_x = math.inf, None
        self.agreements = 0

    def _local_run_ended(self, width: np.ndarray) -> None:
        end, x = self.local_best, self.local_x
        self.local_best, self.local_x = math.inf, None
        if x is None or not math.isfinite(end):
            return
        if self.best_end_x is not None:
            same_value = abs(end - self.best_end) <= max(VALUE_FLOOR, self.atol + self.tol * abs(self.best_end))
            same_point = bool(np.all(np.abs(x - self.best_end_x) <= X_AGREEMENT * width))
            if same_value and same_point:
                self.agreements += 1
                self.converged = self.agreements >= AGREEMENTS
            elif end < self.best_end:
                self.agreements = 0
        if end < self.best_end:
            self.best_end, self.best_end_x = end, x

    def __call__(self, state, ctx) -> bool:
        costs = np.asarray(state.costs)
        finite = costs[np.isfinite(costs)]
        if getattr(state, "best_violation", 0.0) > 0:
            return False  # no feasible point yet: nothing has converged
        if self.by_restarts and "cma_restarts" in state:
            if self.restarts is not None and state.cma_restarts != self.restarts:
                self._local_run_ended(ctx.upper - ctx.lower)
            self.restarts = state.cma_restarts
            if finite.size and float(finite.min()) < self.local_best:
                i = int(np.nanargmin(np.where(np.isfinite(costs), costs, np.inf)))
                self.local_best, self.local_x = float(costs[i]), np.array(state.X[i], dtype=float)
            return self.converged
        if finite.size < max(2, costs.size):
            return False
        self.converged = bool(np.std(finite) <= self.atol + self.tol * abs(float(np.mean(finite))))
        return self.converged


class ScipyCallback:
    """scipy's ``callback``: ``callback(intermediate_result)`` (a :class:`Result` so far, the
    parameter named as in scipy) or the old ``callback(xk)``; True or ``StopIteration`` stops."""

    def __init__(self, function: Callable[..., Any]):
        if not callable(function):
            raise ConfigError(f"callback = {function!r:.60} is not callable: scipy's form is "
                              f"callback(intermediate_result) or callback(xk)")
        self.function = function
        try:
            names = list(inspect.signature(function).parameters)
        except (TypeError, ValueError):
            names = []
        self.new_form = names[:1] == ["intermediate_result"]

    def __call__(self, state, ctx) -> bool:
        view = read_only_view(state)
        best_x = view.best_x if view.best_x is not None else np.full(ctx.dimension, np.nan)
        try:
            if self.new_form:
                empty = np.empty(0)
                so_far = Result(best_x=best_x, best_cost=float(view.best_cost), evaluations=int(view.evaluations),
                                iterations=int(view.iteration), stop_reason="running", seed=None, elapsed_s=0.0,
                                history_iterations=empty, history_evaluations=empty, history_best=empty)
                answer = self.function(intermediate_result=so_far)
            else:
                answer = self.function(best_x)
        except StopIteration:
            return True
        if answer is None or isinstance(answer, (bool, np.bool_)):
            return bool(answer)
        raise ConfigError(f"callback returned {answer!r:.60}: return True to stop the run, None or False to go on")


def polish_result(result: Result, problem: Problem, budget: int | None = None) -> None:
    """Polish ``result`` in place from its best point with a local method, as scipy's
    ``differential_evolution(polish=True)``: L-BFGS-B within the box (SLSQP under constraints,
    keeping the best point only if it stays feasible), its evaluations added to ``evaluations``;
    at most ``budget`` of them when given (the rest of an evaluation budget)."""
    from scipy.optimize import minimize as scipy_minimize

    if budget is not None and budget < 2 * problem.dimension + 2:
        return
    constrained = bool(getattr(problem, "n_ieq", 0) or getattr(problem, "n_eq", 0))
    spent = 0
    maxfun = budget if budget is not None else max(1000, 100 * problem.dimension)
    seen = [result.best_cost, None]  # the best cost and point the polish evaluated

    def evaluate(x):
        nonlocal spent
        if spent >= maxfun:
            raise _PolishBudgetSpent
        spent += 1
        x = np.clip(x, problem.lower, problem.upper)
        out = problem.evaluate(x[None, :])
        if constrained:
            return out
        f = float(out[0])
        if f < seen[0]:
            seen[0], seen[1] = f, x.copy()
        return f

    box = list(zip(problem.lower, problem.upper))
    start = np.clip(result.best_x, problem.lower, problem.upper)
    if not constrained:
        try:
            scipy_minimize(evaluate, start, method="L-BFGS-B", bounds=box, options={"maxfun": maxfun})
        except _PolishBudgetSpent:
            pass
        f, x = seen
        better = x is not None
    else:
        from metaswarm.constraints.model import violation

        cons = []
        if problem.n_ieq:
            # a margin keeps SLSQP's answer on the feasible side of g(x) <= 0, not 1e-16 past it
            cons.append({"type": "ineq", "fun": lambda x: -np.asarray(evaluate(x).ineq[0]) - POLISH_MARGIN})
        if problem.n_eq:
            cons.append({"type": "eq", "fun": lambda x: np.asarray(evaluate(x).eq[0])})
        try:
            local = scipy_minimize(lambda x: float(evaluate(x).costs[0]), start, method="SLSQP", bounds=box,
                                   constraints=cons, options={"maxiter": 200, "ftol": 1e-15})
            x = np.clip(local.x, problem.lower, problem.upper)
            ev = evaluate(x)
        except _PolishBudgetSpent:
            result.evaluations += spent
            return
        v = float(violation(ev, ineq_scale=getattr(problem, "ineq_scale", None),
                            eq_scale=getattr(problem, "eq_scale", None))[0])
        f = float(ev.costs[0])
        better = v <= 0 and f < result.best_cost and result.feasible
        if better and result.constraints is not None:
            result.constraints.update(objective=f, best_feasible_x=x.copy(), best_feasible_cost=f)
    result.evaluations += spent
    if better:
        result.best_x, result.best_cost = np.asarray(x, dtype=float).copy(), f
    result.history_iterations = np.append(result.history_iterations, result.iterations)
    result.history_evaluations = np.append(result.history_evaluations, result.evaluations)
    result.history_best = np.append(result.history_best, result.best_cost)


#: How far inside ``g(x) <= 0`` the constrained polish aims (see :func:`polish_result`).
POLISH_MARGIN = 1e-12


class _PolishBudgetSpent(Exception):
    """The polish has spent the evaluations it may."""


def _once(name: str, value: Any, other: Any, other_name: str | None = None) -> Any:
    """``value`` or ``other``, whichever is given; both, different: a :class:`ConfigError`."""
    if other is None:
        return value
    if value is not None and value != other:
        raise ConfigError(f"{name} is given twice, {value!r} and {other!r}" +
                          (f" (as {other_name})" if other_name else "") + ": give it once")
    return other


def _tolerance(name: str, value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(value) and value >= 0):
        raise ConfigError(f"{name} = {value!r:.60} is invalid: must be a finite number >= 0")
    return float(value)


def _seed_from(seed: Any, rng: Any) -> int | None:
    """The run's seed from ``seed`` or scipy's ``rng`` (a whole number, or a Generator that draws it)."""
    if rng is None:
        return seed
    if seed is not None:
        raise ConfigError("give the seed once: seed= or rng=")
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(2 ** 63 - 1))
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        return int(rng)
    raise ConfigError(f"rng = {rng!r:.60} is invalid: a whole number >= 0 or a numpy.random.Generator")


def _as_list(callbacks: Any) -> list:
    if callable(callbacks):
        raise ConfigError("callbacks: expected a list of functions callback(state, ctx), got one function; "
                          "write callbacks=[f] (or scipy's callback=f)")
    if isinstance(callbacks, (str, bytes)):
        raise ConfigError(f"callbacks: expected a list of functions callback(state, ctx), got a {type(callbacks).__name__}")
    try:
        return list(callbacks)
    except TypeError:
        raise ConfigError(f"callbacks: expected a list of functions callback(state, ctx), got "
                          f"{type(callbacks).__name__}") from None
