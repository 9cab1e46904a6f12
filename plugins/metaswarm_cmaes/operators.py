"""CMA-ES operators. The search distribution ``N(m, σ² C)`` and its evolution paths are state
fields like any other operator's (``cma_mean``, ``cma_sigma``, ``cma_C`` with its
eigendecomposition ``cma_B``, ``cma_D``, ``cma_p_sigma``, ``cma_p_c``), as are the offspring
number ``cma_lambda``, the generation and restart counters and the recent best costs.

One generation, after :class:`CmaStart` and a first :class:`CmaSample` → bound → EVALUATE::

    [cma_bound_penalty] → cma_mean → cma_step_size → cma_covariance → [cma_restart] → cma_sample → bound → EVALUATE

where ``bound`` is :class:`CmaBoundTransform` (pycma's ``BoundTransform``), ``clip`` with
:class:`CmaBoundPenalty` before ``cma_mean`` (pycma's ``BoundPenalty``), or a repairing boundary
operator of the core (``reflect``, ``clip``, ``random_reinit``).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from metaswarm import Operator
from metaswarm.base.params import Params
from metaswarm.constraints.rule import row_violation

from . import kernels, restarts
from .kernels import default_population_size, strategy

DISTRIBUTION = ("cma_mean", "cma_sigma", "cma_C", "cma_B", "cma_D", "cma_p_sigma", "cma_p_c")
COUNTERS = ("cma_lambda", "cma_generation", "cma_restarts", "cma_recent_best", "cma_flat", "cma_stop",
            "cma_bound_weights", "cma_bound_history")
#: What the history criteria of :class:`CmaRestart` keep of the current run (``tolstagnation``,
#: ``tolxstagnation``).
HISTORY = ("cma_best_history", "cma_median_history", "cma_run_best", "cma_run_best_generation", "cma_anchor",
           "cma_anchor_generation")


class CmaDistributionParams(Params):
    """What a fresh distribution needs besides ``λ``: its ``σ₀`` and where its mean may start."""

    initial_sigma: float = Field(
        0.2, gt=0, le=1, description="σ₀ as a share of the box width (0.2: σ₀ = 2 on bbob's [-5, 5], COCO's usual)"
    )
    init_margin: float = Field(
        0.1, ge=0, lt=0.5, description="initial means are uniform in the box less this share of its width on each side"
    )


class CmaStartParams(CmaDistributionParams):
    population_size: int | None = Field(
        None, ge=2, description="offspring per generation λ (of the first run); None: 4 + floor(3 ln d)"
    )


def initial_distribution(ctx, lam: int, params: CmaDistributionParams, restarts: int,
                         u: np.ndarray | None = None) -> dict:
    """A fresh distribution: mean uniform in the inner box (``u ~ U(0, 1)^d``, drawn from ``ctx.rng``
    if not given), ``σ = σ₀``, ``C = I``, zero paths, bound-penalty weights not yet set, and an
    empty history for the restart criteria."""
    d = ctx.dimension
    low = ctx.lower + params.init_margin * ctx.span
    u = ctx.rng.random(d) if u is None else u
    mean = low + u * (1 - 2 * params.init_margin) * ctx.span
    return {
        "cma_mean": mean, "cma_sigma": initial_sigma(ctx, params), "cma_C": np.eye(d), "cma_B": np.eye(d),
        "cma_D": np.ones(d), "cma_p_sigma": np.zeros(d), "cma_p_c": np.zeros(d), "cma_lambda": int(lam),
        "cma_generation": 0, "cma_restarts": restarts, "cma_recent_best": (), "cma_flat": 0, "cma_stop": "",
        "cma_bound_weights": np.zeros(0), "cma_bound_history": (),
        "cma_best_history": (), "cma_median_history": (), "cma_run_best": math.inf,
        "cma_run_best_generation": 0, "cma_anchor": mean.copy(), "cma_anchor_generation": 0,
    }


def initial_sigma(ctx, params: CmaDistributionParams) -> float:
    return float(params.initial_sigma * ctx.span.mean())


class CmaStart(Operator):
    """The first search distribution (put it in the initialisation, before ``cma_sample``).

    ``cma_offspring`` starts as the current population (the samples ``cma_sample`` draws next
    replace it).
    """

    name = "cma_start"
    #: its population_size is the algorithm's λ, on purpose
    swarm_parameters = ("population_size",)
    description = "CMA-ES: initial distribution, mean uniform in the inner box, sigma0 a share of its width"
    Params = CmaStartParams
    provides = DISTRIBUTION + COUNTERS + HISTORY + ("cma_offspring",)

    def step(self, state, ctx):
        lam = self.params.population_size or default_population_size(ctx.dimension)
        return {**initial_distribution(ctx, lam, self.params, 0), "cma_offspring": state.X}


class CmaSample(Operator):
    """``cma_lambda`` offspring ``m + σ B D z``, ``z ~ N(0, I)`` (tutorial Eqs. 38–40).

    Replaces the population (its costs become ``inf`` until evaluated) and keeps the samples
    in ``cma_offspring``, so that :class:`CmaMean` knows which ones the boundary step after it
    moved into the box. Other per-individual fields of a composed algorithm (velocities…) start
    at zero for the new offspring.
    """

    name = "cma_sample"
    description = "CMA-ES: sample lambda offspring from N(m, sigma^2 C)"
    requires = ("cma_mean", "cma_sigma", "cma_B", "cma_D", "cma_lambda")
    provides = ("X", "costs", "cma_offspring")
    per_individual = ("cma_offspring",)
    resizes_population = True

    def step(self, state, ctx):
        lam, d = state.cma_lambda, ctx.dimension
        z = ctx.rng.standard_normal((lam, d))
        X = kernels.sample(state.cma_mean, state.cma_sigma, state.cma_B, state.cma_D, z)
        out = {"X": X, "costs": np.full(lam, np.inf), "cma_offspring": X}
        for name in ctx.per_individual - {"X", "costs", "cma_offspring"}:
            value = getattr(state, name, None)
            if isinstance(value, np.ndarray) and value.shape[:1] != (lam,):
                out[name] = np.zeros((lam,) + value.shape[1:], dtype=value.dtype)
        return out


class CmaStrategyParams(Params):
    strategy_parameters: Literal["pycma", "tutorial"] = Field(
        "pycma", description="reading of the default strategy parameters: pycma 4's (c_sigma, c_mu, h_sigma test) "
                             "or the tutorial's Table 1 (Hansen 2016)"
    )


class CmaMeanParams(Params):
    learn_from: Literal["evaluated", "samples"] = Field(
        "evaluated", description="steps of offspring moved into the box: from the evaluated point, length-limited "
                                 "as an injected solution (Hansen 2011), or from the sample"
    )


class CmaMean(Operator):
    """Selection and weighted recombination of the evaluated offspring (Eqs. 41–42).

    Sets the new ``cma_mean`` and keeps the sorted steps ``cma_y`` and their weighted mean
    ``cma_y_w`` for the step-size and covariance updates. The offspring are ranked by
    :func:`~metaswarm_cmaes.kernels.rank_offspring`: by cost, plus ``cma_penalty`` where the state
    has it (:class:`CmaBoundPenalty`). With ``learn_from = "evaluated"``, an offspring the
    boundary step moved counts where it was evaluated (see :func:`~metaswarm_cmaes.kernels.recombine`);
    with ``"samples"``, where it was sampled.

    The recombination weights and ``μ`` are the same in both readings of
    :func:`~metaswarm_cmaes.kernels.strategy` (they differ in the learning rates only), so this
    step has no ``strategy_parameters``.
    """

    name = "cma_mean"
    deterministic = True
    description = "CMA-ES: new mean by weighted recombination of the best mu offspring"
    Params = CmaMeanParams
    requires = ("cma_offspring", "cma_mean", "cma_sigma", "cma_B", "cma_D", "cma_generation")
    provides = ("cma_mean", "cma_y", "cma_y_w", "cma_generation")

    compares_rows = True  # the ranking of Eq. 41, through ctx.rule (C9)

    def step(self, state, ctx):
        s = strategy(state.X.shape[0], ctx.dimension)  # weights and μ: the same in every reading
        X = state.X if self.params.learn_from == "evaluated" else None
        order = kernels.rank_offspring(state.costs, getattr(state, "cma_penalty", None), ctx.rule,
                                       row_violation(state))
        mean, y, y_w = kernels.recombine(state.cma_offspring, X, order, state.cma_mean, state.cma_sigma,
                                         state.cma_B, state.cma_D, s)
        return {"cma_mean": mean, "cma_y": y, "cma_y_w": y_w, "cma_generation": state.cma_generation + 1}


class CmaStepSizeParams(CmaStrategyParams):
    max_log_sigma_change: float = Field(
        1.0, gt=0, le=100, description="largest change of ln(sigma) in one generation (pycma's max_delta_log_sigma: 1)"
    )
    max_std: float = Field(
        1 / 3, gt=0, le=1e6, description="largest standard deviation sigma*sqrt(C_ii) of a coordinate, as a share of "
                                         "the box width (pycma's maxstd_boundrange: 1/3)"
    )


class CmaStepSize(Operator):
    """Cumulative step-size adaptation of ``σ`` through the path ``p_σ`` (Eqs. 43–44), in log
    space with the change per generation and ``σ`` itself bounded (see
    :func:`~metaswarm_cmaes.kernels.step_size`, :func:`~metaswarm_cmaes.kernels.largest_sigma`):
    ``σ`` stays finite and positive whatever the path."""

    name = "cma_step_size"
    deterministic = True
    description = "CMA-ES: cumulative step-size adaptation (CSA) of sigma, in log space and bounded"
    Params = CmaStepSizeParams
    requires = ("cma_p_sigma", "cma_sigma", "cma_C", "cma_B", "cma_D", "cma_y_w")
    provides = ("cma_p_sigma", "cma_sigma")

    def step(self, state, ctx):
        s = strategy(state.X.shape[0], ctx.dimension, self.params.strategy_parameters)
        p_sigma, sigma = kernels.step_size(
            state.cma_p_sigma, state.cma_sigma, state.cma_B, state.cma_D, state.cma_y_w, s,
            max_log_change=self.params.max_log_sigma_change,
            max_sigma=kernels.largest_sigma(state.cma_C, ctx.span, self.params.max_std),
        )
        return {"cma_p_sigma": p_sigma, "cma_sigma": sigma}


class CmaCovariance(Operator):
    """Rank-one and (active) rank-μ update of ``C`` and its eigendecomposition (Eqs. 45–47)."""

    name = "cma_covariance"
    deterministic = True
    Params = CmaStrategyParams
    description = "CMA-ES: rank-one and active rank-mu covariance matrix update"
    requires = ("cma_C", "cma_B", "cma_D", "cma_p_c", "cma_p_sigma", "cma_y", "cma_y_w", "cma_generation")
    provides = ("cma_C", "cma_B", "cma_D", "cma_p_c")

    def step(self, state, ctx):
        s = strategy(state.X.shape[0], ctx.dimension, self.params.strategy_parameters)
        C, B, D, p_c = kernels.covariance(state.cma_C, state.cma_B, state.cma_D, state.cma_p_c, state.cma_p_sigma,
                                          state.cma_y, state.cma_y_w, max(1, state.cma_generation), s)
        return {"cma_C": C, "cma_B": B, "cma_D": D, "cma_p_c": p_c}


class CmaRestartParams(CmaDistributionParams):
    population_increase: float = Field(
        2.0, ge=1, le=10, description="IPOP: factor on lambda at every restart (Auger & Hansen 2005: 2)"
    )
    tol_fun: float = Field(1e-11, gt=0, description="restart when recent and current costs lie within this range")
    tol_fun_hist: float = Field(1e-12, gt=0, description="restart when the recent best costs lie within this range")
    tol_x: float = Field(1e-11, gt=0, description="restart when every step is below tol_x, in the problem's units "
                                                  "(pycma's tolx)")
    tol_x_sigma0: float = Field(
        0.0, ge=0, description="restart also when every step is below this times sigma0 (the reading of tolx "
                               "relative to sigma0; 0: none)"
    )
    max_condition: float = Field(1e14, gt=1, description="restart when the condition number of C exceeds this")
    tol_flat: int = Field(1, ge=0, description="restart after more than this many generations of flat ranking in a row")
    tol_fac_up_x: float = Field(
        1e3, gt=0, description="restart when a coordinate's standard deviation exceeds this times sigma0 (pycma's "
                               "tolfacupx; inert while max_std keeps it within the box)"
    )
    tol_up_sigma: float = Field(
        1e20, gt=1, description="restart when sigma / (sigma0 * max sqrt(eig C)) exceeds this (pycma's tolupsigma)"
    )
    tol_stagnation_factor: float = Field(
        1.0, ge=0, le=1e6, description="restart when neither the median nor the best cost has improved over the last "
                                      "20% of this many times pycma's 100 + 100 d^1.5/lambda generations "
                                      "(tolstagnation); 0: never"
    )
    tol_x_stagnation: float = Field(
        1e-9, ge=0, description="restart when the mean has moved less than this for 20 + 0.1 g generations "
                                "(pycma's tolxstagnation); 0: never"
    )


class CmaRestart(Operator):
    """IPOP-CMA-ES restarts (Auger & Hansen 2005, "A restart CMA evolution strategy with
    increasing population size", CEC 2005): when a stopping criterion of
    :func:`~metaswarm_cmaes.restarts.should_restart` is met, start a fresh distribution (mean
    uniform in the inner box, ``σ₀``, ``C = I``) with ``λ`` multiplied by ``population_increase``.

    The new ``λ`` is the state's ``cma_lambda`` times ``population_increase`` (the first run's
    ``λ`` is :class:`CmaStart`'s ``population_size``; this step has none of its own).

    Keeps what the criteria read of the run: the recent best costs (``cma_recent_best``,
    :func:`~metaswarm_cmaes.restarts.history_length` generations), the count of flat generations
    in a row (``cma_flat``), the best and median costs of every 5th generation
    (``cma_best_history``, ``cma_median_history``), the run's best cost and the generation it
    was found in (``cma_run_best``, ``cma_run_best_generation``) for ``tolstagnation``
    (:func:`~metaswarm_cmaes.restarts.stagnated`), and the point the mean has stayed near
    (``cma_anchor``, ``cma_anchor_generation``) for ``tolxstagnation``
    (:func:`~metaswarm_cmaes.restarts.mean_stalled`); names the criterion that ended the last
    run in ``cma_stop``.
    """

    name = "cma_restart"
    description = "CMA-ES: IPOP restart with a larger population when a stopping criterion is met"
    Params = CmaRestartParams
    requires = DISTRIBUTION + COUNTERS + HISTORY
    provides = DISTRIBUTION + COUNTERS + HISTORY

    compares_rows = True  # the generation's best row, for the history criteria (C9)

    def step(self, state, ctx):
        p = self.params
        costs = state.costs
        d, lam, generation = ctx.dimension, max(1, costs.shape[0]), state.cma_generation
        u = ctx.rng.random(d)  # a restart's new mean, drawn every call: the stream does not depend on when restarts come
        ranked = costs[ctx.rule.order(costs, row_violation(state))] if costs.size else np.full(1, np.inf)  # C9
        middle = ranked.size // 2  # pycma's median: the middle one, or the mean of the middle two
        best = float(ranked[0])
        median = float(ranked[middle] if ranked.size % 2 else (ranked[middle - 1] + ranked[middle]) / 2)
        recent = state.cma_recent_best + ((best,) if math.isfinite(best) else ())
        recent = recent[-restarts.history_length(d, lam):]
        flat = state.cma_flat + 1 if restarts.is_flat(costs) else 0
        run_best, run_best_generation = state.cma_run_best, state.cma_run_best_generation
        if best < run_best:
            run_best, run_best_generation = best, generation
        best_history = restarts.record_costs(state.cma_best_history, best, generation)
        median_history = restarts.record_costs(state.cma_median_history, median, generation)
        anchor, anchor_generation, stalled = restarts.mean_stalled(
            state.cma_anchor, state.cma_anchor_generation, state.cma_mean, generation, p.tol_x_stagnation
        )
        why = restarts.should_restart(
            costs, recent, state.cma_mean, state.cma_sigma, initial_sigma(ctx, p), state.cma_C, state.cma_B,
            state.cma_D, state.cma_p_c, generation, flat,
            tol_fun=p.tol_fun, tol_fun_hist=p.tol_fun_hist, tol_x=p.tol_x, max_condition=p.max_condition,
            tol_flat=p.tol_flat, tol_fac_up_x=p.tol_fac_up_x, tol_up_sigma=p.tol_up_sigma, tol_x_sigma0=p.tol_x_sigma0,
        )
        if why is None and math.isfinite(best) and restarts.stagnated(
            best_history, median_history, generation, generation - run_best_generation, lam, d,
            restarts.stagnation_window(d, lam, p.tol_stagnation_factor),
        ):
            why = "tolstagnation"
        if why is None and stalled:
            why = "tolxstagnation"
        if why is None and np.all(np.isfinite(state.cma_C)) and state.cma_sigma > 0 and math.isfinite(state.cma_sigma):
            return {"cma_recent_best": recent, "cma_flat": flat, "cma_best_history": best_history,
                    "cma_median_history": median_history, "cma_run_best": run_best,
                    "cma_run_best_generation": run_best_generation, "cma_anchor": anchor,
                    "cma_anchor_generation": anchor_generation}
        lam = math.ceil(state.cma_lambda * p.population_increase)
        fresh = initial_distribution(ctx, lam, p, state.cma_restarts + 1, u)
        fresh["cma_stop"] = why or "numerics"
        return fresh


class CmaBoundTransform(Operator):
    """pycma's ``BoundTransform``: evaluate each offspring at its image under the periodic
    linear–quadratic map onto the box (:func:`~metaswarm_cmaes.kernels.box_transform`).

    Put it where a boundary operator goes, after ``cma_sample``. The distribution lives in the
    unbounded space of the samples (``cma_offspring``), and ``cma_mean`` learns from the samples
    (``learn_from = "samples"``): the update sees the offspring as sampled, ranked by the costs
    of their images, so no repaired step enters the paths or the covariance.
    """

    name = "cma_bound_transform"
    description = "CMA-ES: evaluate offspring at their image under pycma's periodic lin-quad map onto the box"
    deterministic = True
    keeps_in_bounds = True
    provides = ("X",)

    def step(self, state, ctx):
        return {"X": kernels.box_transform(state.X, ctx.lower, ctx.upper)}


class CmaBoundPenalty(Operator):
    """pycma's ``BoundPenalty``: the offspring are evaluated clipped into the box (``clip`` after
    ``cma_sample``), and ranked by cost plus ``Σ γ_i (x_i − x_clipped,i)² / d``
    (:func:`~metaswarm_cmaes.kernels.bound_penalty`), with the coordinate weights ``γ``
    (``cma_bound_weights``) adapted every generation from the history of cost spreads
    ``cma_bound_history`` (:func:`~metaswarm_cmaes.kernels.bound_penalty_weights`).

    Put it first in the generation, before ``cma_mean``, which ranks by ``cma_penalty`` and
    learns from the samples (``learn_from = "samples"``): no repaired step enters the update.
    The weights' damping reads ``μ_eff``, the same in both readings of the strategy parameters.
    """

    name = "cma_bound_penalty"
    description = "CMA-ES: bound penalty on the clipped distance, with adaptive coordinate weights"
    deterministic = True
    requires = ("cma_offspring", "cma_mean", "cma_sigma", "cma_C", "cma_generation", "cma_bound_weights",
                "cma_bound_history")
    provides = ("cma_penalty", "cma_bound_weights", "cma_bound_history")
    per_individual = ("cma_penalty",)

    def step(self, state, ctx):
        s = strategy(state.X.shape[0], ctx.dimension)  # μ_eff: the same in every reading
        weights, history = kernels.bound_penalty_weights(
            state.cma_bound_weights, state.cma_bound_history, state.costs, state.cma_mean, state.cma_sigma,
            state.cma_C, ctx.lower, ctx.upper, state.cma_generation == 1, s,
        )
        penalty = kernels.bound_penalty(state.X, state.cma_offspring, weights)
        return {"cma_penalty": penalty, "cma_bound_weights": weights, "cma_bound_history": history}


OPERATORS = (CmaStart, CmaSample, CmaMean, CmaStepSize, CmaCovariance, CmaRestart, CmaBoundTransform, CmaBoundPenalty)
