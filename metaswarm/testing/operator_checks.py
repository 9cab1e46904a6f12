"""Named checks of an operator class: one property each (see :mod:`metaswarm.testing`).

Every check is ``check_<property>(name, operator_cls, params=None, providers=())``: ``params``
are the hyperparameters to build it with, ``providers`` operator classes that can make the
state fields it ``requires`` (:func:`~metaswarm.testing.example_state`).
"""

from __future__ import annotations

import dataclasses
import pickle
import typing
from collections.abc import Mapping
from typing import Any, Literal

import numpy as np

from metaswarm.base.errors import ConfigError
from metaswarm.base.params import Params
from metaswarm.core.operator import Operator
from metaswarm.blocks.swarm import SwarmParams
from metaswarm.core.state import RunContext, SwarmState
from metaswarm.testing._checks import conformance_check
from metaswarm.testing._support import (
    Infeasible, _context_snapshot, _other_values, _outside, _same, _snapshot, _violating_values, _wild, example_state,
)

#: ``(n, d)`` of the example states most checks step on: one individual and one dimension included.
EXAMPLE_SIZES = ((6, 3), (1, 3), (5, 1), (1, 1), (7, 4))
#: Population sizes and dimensions of :func:`check_population_sizes`: tiny, odd, powers of two and past them.
POPULATION_SIZES = (1, 2, 3, 16, 17, 64, 257)
DIMENSIONS = (1, 2, 7)
#: The fields of :class:`~metaswarm.blocks.swarm.SwarmParams` (``population_size``, ``boundary``, ...).
SWARM_FIELDS = frozenset(SwarmParams.model_fields)


def _build(operator_cls: type[Operator], params: Mapping[str, Any] | None) -> Operator:
    return operator_cls(**dict(params or {}))


def _step(op: Operator, state: SwarmState, ctx: RunContext, name: str) -> Mapping[str, Any]:
    out = op.step(state, ctx)
    assert isinstance(out, dict) or hasattr(out, "items"), f"operator '{name}': step must return a mapping"
    return out


def _states(op: Operator, providers, sizes=EXAMPLE_SIZES, seed: int = 7):
    for n, d in sizes:
        yield n, d, *example_state(op, n, d, seed=seed, providers=providers)


def _outputs_equal(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    return set(a) == set(b) and all(_same(a[k], b[k]) for k in a)


# ------------------------------------------------------------------------------------- parameters
@conformance_check("operator")
def check_params_model_is_params(name, operator_cls, params=None, providers=()):
    """Its ``Params`` inherits :class:`metaswarm.Params`: unknown fields, NaN and inf refused, values
    frozen, by the one validation every parameter model shares."""
    model = operator_cls.Params
    assert isinstance(model, type) and issubclass(model, Params), (
        f"operator '{name}': its Params {getattr(model, '__name__', model)!r} does not inherit metaswarm.Params"
    )


@conformance_check("operator")
def check_rejects_unknown_params(name, operator_cls, params=None, providers=()):
    """Building it with a hyperparameter its ``Params`` lacks raises ``ConfigError``."""
    try:
        operator_cls(**dict(params or {}), no_such_hyperparameter_=1)
    except ConfigError:
        return
    raise AssertionError(f"operator '{name}': accepted an unknown hyperparameter")


@conformance_check("operator", needs=("has_params",))
def check_rejects_out_of_range_params(name, operator_cls, params=None, providers=()):
    """A value just outside a declared range (``gt``, ``ge``, ``lt``, ``le``) raises ``ConfigError``."""
    params = dict(params or {})
    for field, info in operator_cls.Params.model_fields.items():
        for value in _violating_values(info):
            try:
                operator_cls(**{**params, field: value})
            except ConfigError:
                continue
            raise AssertionError(f"operator '{name}': accepted {field} = {value!r}, outside its declared range")


# ------------------------------------------------------------------------------------- objects
@conformance_check("operator")
def check_pickles(name, operator_cls, params=None, providers=()):
    """The operator survives ``pickle`` (parallel runs send it to other processes) and the copy is equal."""
    op = _build(operator_cls, params)
    try:
        clone = pickle.loads(pickle.dumps(op))
    except Exception as exc:
        raise AssertionError(f"operator '{name}': does not survive pickling ({type(exc).__name__}: {exc})") from None
    assert clone == op, f"operator '{name}': does not survive pickling (the copy differs)"


# ------------------------------------------------------------------------------------- one step
@conformance_check("operator")
def check_leaves_state_alone(name, operator_cls, params=None, providers=()):
    """``step`` modifies neither the state nor its arrays: it returns new values."""
    op = _build(operator_cls, params)
    for n, d, state, ctx in _states(op, providers):
        before = _snapshot(state)
        _step(op, state, ctx, name)
        after = _snapshot(state)
        for key in before:
            assert key in after and _same(before[key], after[key]), (
                f"operator '{name}': modified its input state (field '{key}', n={n}, d={d}); return new values instead"
            )


@conformance_check("operator")
def check_leaves_context_alone(name, operator_cls, params=None, providers=()):
    """``step`` changes none of ``ctx.lower``, ``upper``, ``span``, ``planned_iterations``, ``per_individual``."""
    op = _build(operator_cls, params)
    for n, d, state, ctx in _states(op, providers):
        ctx_before = _context_snapshot(ctx)
        _step(op, state, ctx, name)
        for key, value in ctx_before.items():
            assert _same(value, getattr(ctx, key)), (
                f"operator '{name}': modified the run context (ctx.{key}, n={n}, d={d}); the context is read-only"
            )


@conformance_check("operator")
def check_returns_declared_fields(name, operator_cls, params=None, providers=()):
    """``step`` returns a mapping of fields listed in ``provides`` (or ``setup_provides``)."""
    op = _build(operator_cls, params)
    for n, d, state, ctx in _states(op, providers):
        out = _step(op, state, ctx, name)
        allowed = set(operator_cls.provides) | set(operator_cls.setup_provides)
        if operator_cls.resizes_population:
            allowed |= ctx.per_individual
        undeclared = set(out) - allowed
        assert not undeclared, f"operator '{name}': returned field(s) {sorted(undeclared)} not listed in 'provides'"


def _check_shapes(name, operator_cls, before, out, ctx, n, d):
    X_new = out.get("X", before["X"])
    resizes = operator_cls.resizes_population
    if resizes:
        assert X_new.ndim == 2 and X_new.shape[1] == d and X_new.shape[0] >= 1, (
            f"operator '{name}': X has shape {X_new.shape}, expected (k >= 1, {d})"
        )
    k = X_new.shape[0]
    if resizes and k != n:
        stale = [f for f in ctx.per_individual if f in before and f not in out and isinstance(before[f], np.ndarray)]
        assert not stale, f"operator '{name}': resized the population but left per-individual field(s) {stale} at {n} rows"
    for key, value in out.items():
        if key in before and isinstance(before[key], np.ndarray) and isinstance(value, np.ndarray):
            old = before[key]
            expected = (k,) + old.shape[1:] if resizes and key in ctx.per_individual else old.shape
            assert value.shape == expected, f"operator '{name}': field '{key}' changed shape {old.shape} -> {value.shape}"


@conformance_check("operator")
def check_keeps_shapes(name, operator_cls, params=None, providers=()):
    """Returned fields keep their shapes; one that ``resizes_population`` returns ``k >= 1`` rows of
    ``d`` columns and resizes every per-individual field with ``X``."""
    op = _build(operator_cls, params)
    for n, d, state, ctx in _states(op, providers):
        before = _snapshot(state)
        _check_shapes(name, operator_cls, before, _step(op, state, ctx, name), ctx, n, d)


@conformance_check("operator")
def check_dtype_preserved(name, operator_cls, params=None, providers=()):
    """Float64 in, float64 out: every returned array keeps the dtype of the field it replaces, and
    every new floating array is float64."""
    op = _build(operator_cls, params)
    for n, d, state, ctx in _states(op, providers):
        before = _snapshot(state)
        for key, value in _step(op, state, ctx, name).items():
            if not isinstance(value, np.ndarray):
                continue
            old = before.get(key)
            if isinstance(old, np.ndarray):
                assert value.dtype == old.dtype, f"operator '{name}': field '{key}' changed dtype {old.dtype} -> {value.dtype}"
            elif np.issubdtype(value.dtype, np.floating):
                assert value.dtype == np.float64, (
                    f"operator '{name}': new field '{key}' has dtype {value.dtype}, expected float64 (n={n}, d={d})"
                )


def _check_finite(name, operator_cls, state: SwarmState, out: Mapping[str, Any], ctx, n, d, where=""):
    X_new = out.get("X", state.X)
    assert np.all(np.isfinite(X_new)), f"operator '{name}': produced non-finite positions (n={n}, d={d}{where})"
    for key, value in out.items():
        if key == "X" or not isinstance(value, np.ndarray) or not np.issubdtype(value.dtype, np.floating):
            continue
        if "cost" in key:  # an unevaluated or infeasible individual costs inf; NaN is never a cost
            bad = np.isnan(value)
        else:
            bad = ~np.isfinite(value)
        if bad.any():
            i = tuple(int(v) for v in np.argwhere(bad)[0])
            raise AssertionError(
                f"operator '{name}': field '{key}' has a non-finite value {value[i]!r} at {i} from finite inputs "
                f"(n={n}, d={d}{where})"
            )


@conformance_check("operator")
def check_finite_output(name, operator_cls, params=None, providers=()):
    """From finite inputs, every returned row is finite (costs may be ``inf``, never NaN)."""
    op = _build(operator_cls, params)
    for n, d, state, ctx in _states(op, providers):
        _check_finite(name, operator_cls, state, _step(op, state, ctx, name), ctx, n, d)


@conformance_check("operator", needs=("keeps_in_bounds",))
def check_keeps_in_bounds(name, operator_cls, params=None, providers=()):
    """A boundary handler brings positions up to 1.5 box widths outside the box into it, in every dimension."""
    op = _build(operator_cls, params)
    for n, d, state, ctx in _states(op, providers):
        Xb = _step(op, _wild(state, ctx), ctx, name)["X"]
        where = _outside(Xb, ctx.lower, ctx.upper)
        assert where is None, f"operator '{name}': left positions outside the box ({where}; n={n}, d={d})"


@conformance_check("operator")
def check_same_seed_same_output(name, operator_cls, params=None, providers=()):
    """The same state and seed give the same output, also when the same object steps again (no run
    state kept on the operator)."""
    op = _build(operator_cls, params)
    for n, d in EXAMPLE_SIZES:
        s1, c1 = example_state(op, n, d, seed=11, providers=providers)
        s2, c2 = example_state(op, n, d, seed=11, providers=providers)
        o1, o2 = _step(op, s1, c1, name), _step(op, s2, c2, name)
        assert _outputs_equal(o1, o2), (
            f"operator '{name}': the same seed gave different output (n={n}, d={d}); draw random numbers only "
            f"from ctx.rng and keep run state in the SwarmState, not on the operator"
        )


def _two_seeds(op, operator_cls, providers, name):
    state, ctx = example_state(op, 6, 3, seed=13, providers=providers)
    if operator_cls.keeps_in_bounds:
        state = _wild(state, ctx)  # inside the box a boundary handler has nothing to draw
    rngs = [np.random.default_rng(seed) for seed in (101, 202)]
    untouched = rngs[0].bit_generator.state
    outs = [_step(op, state, dataclasses.replace(ctx, rng=rng), name) for rng in rngs]
    return _outputs_equal(*outs), rngs[0].bit_generator.state != untouched


@conformance_check("operator", needs=("stochastic",))
def check_randomness_from_ctx_rng(name, operator_cls, params=None, providers=()):
    """A stochastic operator draws from ``ctx.rng``: its output changes with that seed (or it drew
    from it and its randomness is conditional on the state)."""
    same, drew = _two_seeds(_build(operator_cls, params), operator_cls, providers, name)
    assert not same or drew, (
        f"operator '{name}': its output does not depend on the seed of ctx.rng and it draws nothing from it; "
        f"draw every random number from ctx.rng, or declare deterministic = True if it draws none"
    )


@conformance_check("operator", needs=("deterministic",))
def check_deterministic_ignores_seed(name, operator_cls, params=None, providers=()):
    """An operator that declares ``deterministic = True`` draws nothing from ``ctx.rng`` and gives the
    same output for any seed."""
    same, drew = _two_seeds(_build(operator_cls, params), operator_cls, providers, name)
    assert same and not drew, (
        f"operator '{name}': declares deterministic = True but its output changes with the seed of ctx.rng"
        if not same else f"operator '{name}': declares deterministic = True but draws from ctx.rng"
    )


# ------------------------------------------------------------------------------------- wider states
@conformance_check("operator")
def check_population_sizes(name, operator_cls, params=None, providers=()):
    """It steps on populations of 1, 2, 3, 16, 17, 64 and 257 individuals in 1, 2 and 7 dimensions,
    keeping shapes, dtypes and finite rows."""
    op = _build(operator_cls, params)
    sizes = [(n, d) for d in DIMENSIONS for n in POPULATION_SIZES]
    for n, d, state, ctx in _states(op, providers, sizes=sizes, seed=23):
        before = _snapshot(state)
        try:
            out = _step(op, state, ctx, name)
        except AssertionError:
            raise
        except Exception as exc:
            raise AssertionError(f"operator '{name}': step raised {type(exc).__name__} ({exc}) with n={n}, d={d}") from None
        try:
            _check_shapes(name, operator_cls, before, out, ctx, n, d)
        except AssertionError as exc:
            raise AssertionError(f"{exc} (n={n}, d={d})") from None
        _check_finite(name, operator_cls, state, out, ctx, n, d)


@conformance_check("operator")
def check_survives_no_finite_cost(name, operator_cls, params=None, providers=()):
    """It steps on a swarm whose costs are all ``inf`` (no best yet: ``state.best_x is None``)
    without raising, and returns finite positions.

    The best-so-far is ``None`` until some cost is finite; :meth:`SwarmState.global_best
    <metaswarm.core.state.SwarmState.global_best>` stands in the lowest-cost row for it.
    """
    op = _build(operator_cls, params)
    for n, d in ((6, 3), (1, 2)):
        state, ctx = example_state(op, n, d, seed=29, providers=providers, problem=Infeasible(d))
        assert state.best_x is None, "the example swarm without a finite cost must have no best-so-far"
        try:
            out = _step(op, state, ctx, name)
        except AssertionError:
            raise
        except Exception as exc:
            raise AssertionError(
                f"operator '{name}': raised {type(exc).__name__} ({exc}) on a swarm whose costs are all inf "
                f"(no best yet: state.best_x is None; n={n}, d={d}); use state.global_best()"
            ) from None
        X_new = out.get("X", state.X)
        assert np.all(np.isfinite(X_new)), (
            f"operator '{name}': produced non-finite positions on a swarm whose costs are all inf (n={n}, d={d})"
        )


# ------------------------------------------------------------------------------------- what parameters do
@conformance_check("operator", needs=("has_params",))
def check_no_swarm_field_names(name, operator_cls, params=None, providers=()):
    """No hyperparameter is named like a field of ``SwarmParams`` (``population_size``, ``boundary``, ...).

    An algorithm's model inherits both :class:`~metaswarm.blocks.swarm.SwarmParams` and the operator's
    ``Params``, and :func:`~metaswarm.blocks.swarm.configured` matches values by name: such a parameter
    is silently given the algorithm's value. An operator meant to take it (an initialisation's
    ``population_size``) lists it in the class attribute ``swarm_parameters``.
    """
    meant = set(getattr(operator_cls, "swarm_parameters", ()))
    clashing = sorted((set(operator_cls.Params.model_fields) & SWARM_FIELDS) - meant)
    assert not clashing, (
        f"operator '{name}': parameter(s) {clashing} are named like field(s) of metaswarm.blocks.swarm.SwarmParams; "
        f"in an algorithm whose model inherits both, configured() silently gives them the algorithm's value; "
        f"rename them, or declare swarm_parameters = {tuple(clashing)!r} if they are meant to take it"
    )


def _is_switch(info) -> bool:
    """A Literal choice, a bool, or a value that may be ``None``: a parameter that selects a behaviour."""
    annotation = info.annotation
    args = typing.get_args(annotation)
    return (typing.get_origin(annotation) is Literal or annotation is bool
            or any(typing.get_origin(a) is Literal or a is bool or a is type(None) for a in args))


@conformance_check("operator", needs=("has_params",))
def check_switches_change_the_step(name, operator_cls, params=None, providers=()):
    """Every switch (a ``Literal`` choice, a ``bool``, an optional value) changes what ``step`` returns.

    Steps with the default and with each other valid value, from one seed, on an example state
    and on one with positions far outside the box: a switch that changes neither does nothing.
    A reading that acts only with another step (greedy acceptance, ``acceptance = "greedy"``,
    needs a selection after the evaluation) still changes what this step returns: the parent
    positions and costs the selection reads.
    """
    params = dict(params or {})
    base = _build(operator_cls, params)
    states = [s for _, _, state, ctx in _states(base, providers, sizes=((6, 3), (5, 2)), seed=17)
              for s in ((state, ctx), (_wild(state, ctx), ctx))]

    def output(op, state, ctx):
        return _step(op, state, dataclasses.replace(ctx, rng=np.random.default_rng(5)), name)

    for field, info in operator_cls.Params.model_fields.items():
        if field in params or not _is_switch(info):
            continue
        default = getattr(base.params, field)
        for value in _other_values(info):
            try:
                other = operator_cls(**{**params, field: value})
            except ConfigError:
                continue
            if all(_outputs_equal(output(base, s, c), output(other, s, c)) for s, c in states):
                raise AssertionError(
                    f"operator '{name}': {field} = {value!r} instead of the default {default!r} changes nothing step "
                    f"returns (same seed, example states inside and outside the box); a reading that needs another "
                    f"step (greedy acceptance needs a selection after the evaluation) must at least return what "
                    f"that step reads, and the algorithm must add it"
                )
