"""The :class:`Operator` interface: one small step (one paper equation group) on the explicit
:class:`~metaswarm.core.state.SwarmState`. Operators compose into pipelines
(:mod:`metaswarm.core.pipeline`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

from metaswarm.base.params import Configured
from metaswarm.core.state import RunContext, SwarmState


class Operator(Configured):
    """Base class of operators.

    Subclasses set ``name`` (registry name), ``description`` (one line) and ``Params`` (a
    pydantic model of the hyperparameters with their defaults and allowed ranges), and
    implement :meth:`step`; :meth:`setup` is optional.

    ``Operator(**hyperparameters)`` validates the hyperparameters once, here, and raises
    :class:`~metaswarm.base.errors.ConfigError` naming the field, the value and what is allowed.
    The validated values are ``self.params``.

    Contract (checked by :func:`metaswarm.testing.check_operator`): ``step`` keeps shapes and
    dtypes, modifies neither the state, its arrays nor the context, keeps no run state on the
    operator object, draws its randomness from ``ctx.rng`` (its output changes with that seed
    unless it declares ``deterministic``), and works for ``n = 1`` and ``d = 1``. Operators on
    the hot path also use no per-individual Python loop (a review matter: no test can see it).
    """

    configured_as: ClassVar[str] = "operator"
    #: State fields this operator reads beyond the standard ones (``X``, ``costs``, ``best_x``,
    #: ``best_cost``, ``iteration``, ``evaluations``). A pipeline in which no earlier step (or
    #: any operator's ``setup``) provides them is rejected when it is built.
    requires: ClassVar[tuple[str, ...]] = ()
    #: State fields ``step`` or ``setup`` may return.
    provides: ClassVar[tuple[str, ...]] = ("X",)
    #: Fields it provides that hold one row per individual (they follow their individual when a
    #: population is sorted or shrunk).
    per_individual: ClassVar[tuple[str, ...]] = ()
    #: True if ``step`` may change the number of individuals (initialisation; landmark halving, Eq. 18).
    resizes_population: ClassVar[bool] = False
    #: True if ``step`` always returns positions inside the box (boundary handling).
    keeps_in_bounds: ClassVar[bool] = False
    #: True if ``step`` draws no random numbers: its output is a function of the state and the
    #: context's bounds alone (clipping, greedy selection). Otherwise it must draw from ``ctx.rng``.
    deterministic: ClassVar[bool] = False
    #: Hyperparameters named like a :class:`~metaswarm.blocks.swarm.SwarmParams` field that mean
    #: that field on purpose (an initialisation's ``population_size`` is the algorithm's ``Np``);
    #: any other such name is refused by the conformance suite, since ``configured`` would feed it
    #: the algorithm's value.
    swarm_parameters: ClassVar[tuple[str, ...]] = ()
    #: True if ``step`` compares or ranks rows (a best, a selection, a sort): it must do so through
    #: the run's comparison rule ``ctx.rule`` (spec C9), which
    #: :func:`metaswarm.testing.comparison_checks.check_ranks_through_rule` checks by probing.
    compares_rows: ClassVar[bool] = False
    #: State fields ``setup`` returns (available from the first iteration on).
    setup_provides: ClassVar[tuple[str, ...]] = ()

    def setup(self, state: SwarmState, ctx: RunContext) -> Mapping[str, Any] | None:
        """Fields to add once, after the initial population is evaluated (e.g. personal bests)."""
        return None

    def step(self, state: SwarmState, ctx: RunContext) -> Mapping[str, Any]:
        """Return the new values of the fields this step changes (e.g. ``{"X": ..., "V": ...}``)."""
        raise NotImplementedError
