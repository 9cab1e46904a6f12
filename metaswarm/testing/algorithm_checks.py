"""Named checks of an algorithm: one property each (see :mod:`metaswarm.testing`).

Every check is ``check_<property>(name, algorithm, params=None, ...)``; ``algorithm`` is an
:class:`~metaswarm.registry.entries.AlgorithmEntry` (built with ``params``), a factory returning a new
:class:`~metaswarm.core.optimizer.Optimizer` at every call, or an optimizer (copied for every run).
"""

from __future__ import annotations

import copy
import math
import pickle
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from metaswarm.registry.entries import AlgorithmEntry
from metaswarm.base.errors import ConfigError
from metaswarm.base.params import Params
from metaswarm.core.optimizer import Optimizer
from metaswarm.core.termination import MaxEvaluations, MaxIterations, Termination
from metaswarm.testing._checks import conformance_check
from metaswarm.testing._support import BoxSphere, ShiftedSphere, _drive_by_hand, _other_values, _outside
from metaswarm.testing.operator_checks import DIMENSIONS, POPULATION_SIZES


def algorithm_factory(algorithm, params: dict[str, Any] | None = None) -> Callable[[], Optimizer]:
    """A function that returns a new optimizer of ``algorithm`` at every call."""
    params = dict(params or {})
    if isinstance(algorithm, AlgorithmEntry):
        return lambda: algorithm.create(**params)
    if params:
        raise ValueError("params apply to an AlgorithmEntry only; bind them in the factory")
    if isinstance(algorithm, Optimizer):
        return lambda: copy.deepcopy(algorithm)
    if callable(algorithm):
        return algorithm
    raise TypeError(f"an algorithm is an AlgorithmEntry, an Optimizer or a factory of optimizers, not {algorithm!r}")


def algorithm_model(algorithm):
    """The parameter model of an :class:`AlgorithmEntry`, ``None`` for a factory or an optimizer."""
    return algorithm.params if isinstance(algorithm, AlgorithmEntry) else None


class _AfterIterations(Termination):
    """Stops after ``n`` iterations without being an iteration budget: the planned length ``Nc``
    stays the optimizer's own ``planned_iterations`` (A17)."""

    reason = "conformance_iterations"

    def __init__(self, n: int):
        self.n = n

    def met(self, p) -> bool:
        return p.iteration >= self.n


def _blueprint(optimizer: Optimizer) -> str:
    """What an optimizer is built of: its schedule, initialisation (operators with their
    hyperparameters, phases with their lengths), planned length and public settings."""
    public = {k: v for k, v in vars(optimizer).items() if not k.startswith("_") and k not in ("name", "params")}
    return repr(sorted((k, repr(v)) for k, v in public.items()))


def _short_run(optimizer: Optimizer, iterations: int = 6, seed: int = 4):
    problem = BoxSphere(3)
    result = optimizer.run(problem, _AfterIterations(iterations), seed=seed)
    return result, optimizer.state.X.copy()


def _same_run(a, b) -> bool:
    """Two runs went the same way: best-so-far history, FEs, best point and final swarm (the
    results' parameters, which name the values chosen, are left out)."""
    (ra, Xa), (rb, Xb) = a, b
    return (list(ra.history_best) == list(rb.history_best) and list(ra.history_evaluations) == list(rb.history_evaluations)
            and np.array_equal(ra.best_x, rb.best_x) and Xa.shape == Xb.shape and np.array_equal(Xa, Xb))


def _differs(a: Optimizer, b: Optimizer) -> bool:
    """True if two optimizers differ in what they are built of or in a short seeded run."""
    return _blueprint(a) != _blueprint(b) or not _same_run(_short_run(a), _short_run(b))


_RUNS: dict[tuple, tuple[Any, Any]] = {}


def _budget_run(algorithm, params, budget: int, seed: int = 3):
    """A run of ``budget`` FEs on a shifted sphere, shared by the checks that read it."""
    key = (id(algorithm), repr(sorted((params or {}).items())), budget, seed)
    if key not in _RUNS:
        if len(_RUNS) > 64:
            _RUNS.clear()
        result = algorithm_factory(algorithm, params)().run(ShiftedSphere(5, shift=3.0), MaxEvaluations(budget), seed=seed)
        _RUNS[key] = (algorithm, result)  # the algorithm is kept so that its id is not reused
    return _RUNS[key][1]


# ------------------------------------------------------------------------------------- objects
@conformance_check("algorithm")
def check_pickles(name, algorithm, params=None):
    """A new optimizer survives ``pickle`` (parallel runs send it to other processes)."""
    opt = algorithm_factory(algorithm, params)()
    try:
        clone = pickle.loads(pickle.dumps(opt))
    except Exception as exc:
        raise AssertionError(f"algorithm '{name}': does not survive pickling ({type(exc).__name__}: {exc})") from None
    assert isinstance(clone, Optimizer), f"algorithm '{name}': does not survive pickling"


# ------------------------------------------------------------------------------------- budgets
@conformance_check("algorithm")
def check_fe_budget_exact(name, algorithm, params=None, budgets: Iterable[int] = (157, 1000)):
    """It spends exactly its FE budget (157 and 1000 FEs), or stops within it at the planned end of
    its schedule (A18)."""
    for budget in budgets:
        r = _budget_run(algorithm, params, budget)
        if r.stop_reason == "schedule_complete":
            assert r.evaluations <= budget, f"algorithm '{name}': used {r.evaluations} FEs of a budget of {budget}"
        else:
            assert r.stop_reason == "max_evaluations", f"algorithm '{name}': stopped by {r.stop_reason!r} before its budget"
            assert r.evaluations == budget, f"algorithm '{name}': used {r.evaluations} FEs of a budget of {budget}"
        assert r.history_evaluations[-1] == r.evaluations, (
            f"algorithm '{name}': its FE history ends at {r.history_evaluations[-1]}, not at the {r.evaluations} FEs it used"
        )


@conformance_check("algorithm")
def check_best_never_worsens(name, algorithm, params=None, budgets: Iterable[int] = (157, 1000)):
    """The best-so-far never gets worse and the FE history never goes back."""
    for budget in budgets:
        r = _budget_run(algorithm, params, budget)
        assert np.all(np.diff(r.history_best) <= 0), f"algorithm '{name}': best-so-far got worse during the run"
        assert np.all(np.diff(r.history_evaluations) >= 0), f"algorithm '{name}': FE history not monotone"


@conformance_check("algorithm")
def check_best_matches_its_cost(name, algorithm, params=None, budgets: Iterable[int] = (157, 1000)):
    """The reported best cost is the cost of the reported best ``x``, which lies in the box and is float64."""
    problem = ShiftedSphere(5, shift=3.0)
    for budget in budgets:
        r = _budget_run(algorithm, params, budget)
        assert math.isclose(float(problem.evaluate(r.best_x[None])[0]), r.best_cost, rel_tol=1e-12, abs_tol=1e-12), (
            f"algorithm '{name}': reported best cost does not match its best x"
        )
        assert np.all((r.best_x >= problem.lower) & (r.best_x <= problem.upper)), f"algorithm '{name}': best x outside the box"


# ------------------------------------------------------------------------------------- what it asks
@conformance_check("algorithm", unless=("may_leave_box",))
def check_asks_inside_box(name, algorithm, params=None):
    """Every point it asks lies in a box whose bounds differ per dimension and sign (unless the
    optimizer declares ``may_leave_box``)."""
    _drive_by_hand(algorithm_factory(algorithm, params)(), BoxSphere(5), MaxEvaluations(1000), seed=9, name=name)


@conformance_check("algorithm")
def check_asks_finite_float64(name, algorithm, params=None):
    """Every batch it asks is a float64 array ``(k, d)`` of finite rows."""
    opt = algorithm_factory(algorithm, params)()
    problem = BoxSphere(4)
    opt.start(problem, MaxEvaluations(600), seed=8)
    while not opt.done:
        X = opt.ask()
        assert isinstance(X, np.ndarray) and X.ndim == 2 and X.shape[1] == 4, (
            f"algorithm '{name}': asked for {type(X).__name__} of shape {getattr(X, 'shape', None)}, expected (k, 4)"
        )
        assert X.dtype == np.float64, f"algorithm '{name}': asked for points of dtype {X.dtype}, expected float64"
        bad = ~np.isfinite(X).all(axis=1)
        assert not bad.any(), (
            f"algorithm '{name}': asked for a non-finite point (row {int(np.argmax(bad))}, iteration {opt.state.iteration})"
        )
        opt.tell(problem.evaluate(X))
    assert opt.result().best_x.dtype == np.float64, f"algorithm '{name}': its best x is not float64"


@conformance_check("algorithm")
def check_population_sizes(name, algorithm, params=None):
    """It runs with populations of 1, 2, 3, 16, 17, 64 and 257 (those its model allows) in 1, 2 and 7
    dimensions: every batch it asks is finite and of the problem's dimension, the result is finite."""
    model = algorithm_model(algorithm)
    base = dict(params or {})
    sizes: list[int | None] = [None]
    if model is not None and "population_size" in model.model_fields and "population_size" not in base:
        sizes = []
        for n in POPULATION_SIZES:
            try:
                algorithm.validate({**base, "population_size": n})
            except ConfigError:
                continue
            sizes.append(n)
    for d in DIMENSIONS:
        problem = BoxSphere(d)
        for n in sizes:
            values = base if n is None else {**base, "population_size": n}
            opt = algorithm_factory(algorithm, values)()
            where = f"d={d}" + ("" if n is None else f", population_size={n}")
            try:
                opt.start(problem, MaxIterations(3) | MaxEvaluations(2000), seed=1)
                while not opt.done:
                    X = opt.ask()
                    assert X.ndim == 2 and X.shape[1] == d and X.shape[0] >= 1, (
                        f"algorithm '{name}': asked for a batch of shape {X.shape} ({where})"
                    )
                    assert np.isfinite(X).all(), f"algorithm '{name}': asked for a non-finite point ({where})"
                    opt.tell(problem.evaluate(X))
                r = opt.result()
            except AssertionError:
                raise
            except Exception as exc:
                raise AssertionError(f"algorithm '{name}': raised {type(exc).__name__} ({exc}) with {where}") from None
            assert r.best_x.shape == (d,) and math.isfinite(r.best_cost), (
                f"algorithm '{name}': best x of shape {r.best_x.shape}, best cost {r.best_cost!r} ({where})"
            )


# ------------------------------------------------------------------------------------- reproducibility
def _seeded_run(make, problem, seed=42, iterations=7):
    opt = make()
    return opt, opt.run(problem, MaxIterations(iterations), seed=seed), opt.state.X.copy()


@conformance_check("algorithm")
def check_same_seed_same_result(name, algorithm, params=None):
    """One seed gives identical results (best-so-far, history and final swarm) from two new optimizers."""
    make, problem = algorithm_factory(algorithm, params), ShiftedSphere(5, shift=3.0)
    (_, a, a_X), (_, b, b_X) = _seeded_run(make, problem), _seeded_run(make, problem)
    # the final swarm too: the best-so-far alone can coincide when no step improves on the start
    assert a == b and np.array_equal(a_X, b_X), f"algorithm '{name}': the same seed gave different results"


@conformance_check("algorithm")
def check_rerun_same_object(name, algorithm, params=None):
    """The same optimizer object run twice with one seed gives identical results (no run state kept
    on the operators or the optimizer)."""
    problem = ShiftedSphere(5, shift=3.0)
    opt, a, a_X = _seeded_run(algorithm_factory(algorithm, params), problem)
    again = opt.run(problem, MaxIterations(7), seed=42)
    assert again == a and np.array_equal(opt.state.X, a_X), (
        f"algorithm '{name}': the same optimizer object run twice with one seed gave different results "
        f"(best {a.best_cost:.6g}, then {again.best_cost:.6g}); keep run state in the SwarmState (an operator's "
        f"setup), not on the operator or optimizer objects"
    )


@conformance_check("algorithm")
def check_ask_tell_matches_run(name, algorithm, params=None):
    """Driven by ask/tell by hand, it gives exactly the result of ``run`` for the same seed."""
    make, problem = algorithm_factory(algorithm, params), ShiftedSphere(5, shift=3.0)
    _, a, a_X = _seeded_run(make, problem)
    by_hand = make()
    c = _drive_by_hand(by_hand, problem, MaxIterations(7), seed=42, name=name)
    assert c == a and np.array_equal(by_hand.state.X, a_X), f"algorithm '{name}': ask/tell by hand differs from run()"


@conformance_check("algorithm")
def check_resume_matches_run(name, algorithm, params=None):
    """A run resumed from its checkpoint at iteration 3 gives the uninterrupted run's result."""
    make, problem = algorithm_factory(algorithm, params), ShiftedSphere(5, shift=3.0)
    _, a, a_X = _seeded_run(make, problem)
    interrupted, saved = make(), []
    interrupted.run(problem, MaxIterations(7), seed=42,
                    callbacks=[lambda st, ctx: saved.append(interrupted.checkpoint()) if st.iteration == 3 else None])
    resumed = make()
    d = resumed.run(problem, MaxIterations(7), resume=saved[0])
    assert d == a and np.array_equal(resumed.state.X, a_X), (
        f"algorithm '{name}': a run resumed from its checkpoint differs from the uninterrupted run"
    )


# ------------------------------------------------------------------------------------- search
@conformance_check("algorithm")
def check_progress_on_shifted_sphere(name, algorithm, params=None, convergence_evaluations: int = 10_000):
    """It halves the first best cost on a shifted sphere and ends nearer its optimum than the box centre."""
    problem = ShiftedSphere(5, shift=3.0)
    r = algorithm_factory(algorithm, params)().run(problem, MaxEvaluations(convergence_evaluations), seed=5)
    initial = r.history_best[0]
    assert r.best_cost <= 0.5 * initial, (
        f"algorithm '{name}': no progress on a shifted sphere ({initial:.3g} -> {r.best_cost:.3g} in {r.evaluations} FEs)"
    )
    to_optimum = np.linalg.norm(r.best_x - problem.optimum_x)
    to_centre = np.linalg.norm(r.best_x - 0.5 * (problem.lower + problem.upper))
    assert to_optimum < to_centre, f"algorithm '{name}': drifts to the centre of the box instead of the shifted optimum"


# ------------------------------------------------------------------------------------- the parameter model
@conformance_check("algorithm")
def check_params_model_is_params(name, algorithm, params=None):
    """An entry's parameter model inherits :class:`metaswarm.Params` (a bare factory has none)."""
    model = algorithm_model(algorithm)
    if model is None:
        return
    assert isinstance(model, type) and issubclass(model, Params), (
        f"algorithm '{name}': its parameter model {getattr(model, '__name__', model)!r} does not inherit metaswarm.Params"
    )


@conformance_check("algorithm", needs=("reading_sets",))
def check_reading_sets_name_model_fields(name, algorithm, params=None):
    """Every reading set (spec A19a–A19i) names only fields of the algorithm's parameter model, with
    values the model accepts."""
    model = algorithm_model(algorithm)
    for set_name, values in model.reading_sets.items():
        unknown = sorted(set(values) - set(model.model_fields))
        assert not unknown, (
            f"algorithm '{name}': reading set '{set_name}' names field(s) {unknown} that its parameter model "
            f"{model.__name__} lacks; choosing readings = '{set_name}' would be refused"
        )
        try:
            algorithm.validate({"readings": set_name})
        except ConfigError as exc:
            raise AssertionError(f"algorithm '{name}': reading set '{set_name}' is refused by its model ({exc})") from None


@conformance_check("algorithm", needs=("reading_sets",))
def check_reading_sets_change_the_optimizer(name, algorithm, params=None):
    """Every reading set other than the defaults builds, and builds another optimizer than the defaults."""
    model = algorithm_model(algorithm)
    default = algorithm.create()
    for set_name, values in model.reading_sets.items():
        if not values:
            continue
        try:
            chosen = algorithm.create(readings=set_name)
        except ConfigError as exc:
            raise AssertionError(f"algorithm '{name}': readings = '{set_name}' does not build ({exc})") from None
        assert _differs(default, chosen), (
            f"algorithm '{name}': readings = '{set_name}' ({values}) builds the same optimizer as the defaults "
            f"(same operators, same short seeded run)"
        )


@conformance_check("algorithm", needs=("has_params",))
def check_params_consumed(name, algorithm, params=None):
    """Every parameter of the model is used: another valid value than its default builds another
    optimizer (other operators' hyperparameters, phases or settings, or another short seeded run).

    A field the builder never reads, or one fed to nothing, changes neither.
    """
    model = algorithm_model(algorithm)
    base_values = dict(params or {})
    base = algorithm.create(**base_values)
    for field, info in model.model_fields.items():
        if field == "readings" or field in base_values:
            continue
        tried = []
        for value in _other_values(info):
            try:
                other = algorithm.create(**{**base_values, field: value})
            except ConfigError:
                continue
            tried.append(value)
            if _differs(base, other):
                break
        else:
            if tried:
                raise AssertionError(
                    f"algorithm '{name}': parameter '{field}' is not used: {field} = "
                    f"{' or '.join(map(repr, tried))} instead of the default {info.default!r} "
                    f"builds the same optimizer (same operators, same short seeded run)"
                )
