"""CMA-ES as a metaswarm plugin: the algorithm ``cmaes``, composed of the operators
``cma_start``, ``cma_sample``, ``cma_mean``, ``cma_step_size``, ``cma_covariance``,
``cma_restart`` (IPOP) and the boundary handlers ``cma_bound_transform`` and
``cma_bound_penalty`` (pycma's ``BoundTransform`` and ``BoundPenalty``).

The update follows Hansen (2016), "The CMA Evolution Strategy: A Tutorial" (arXiv:1604.00772),
with active covariance adaptation and, by default, pycma 4's reading of the strategy parameters
(``strategy_parameters``, see :func:`~metaswarm_cmaes.kernels.strategy`); restarts are
IPOP-CMA-ES (Auger & Hansen 2005)::

    init     = cma_start → cma_sample → bound → EVALUATE
    cmaes    = [cma_bound_penalty] → cma_mean → cma_step_size → cma_covariance → [cma_restart]
               → cma_sample → bound → EVALUATE

``bound`` is ``cma_bound_transform`` (``boundary = "transform"``, the default, as pycma's
default with bounds), ``clip`` with ``cma_bound_penalty`` (``"penalty"``), or the core's
``reflect``, ``clip`` or ``random_reinit``.

The distribution lives in the swarm state (``cma_mean``, ``cma_sigma``, ``cma_C``…): no
operator keeps anything between steps.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from metaswarm import EVALUATE, AlgorithmEntry, Optimizer, Pipeline, boundary_operator, hookimpl
from metaswarm.blocks.swarm import configured

from .kernels import default_population_size, strategy
from .operators import (
    OPERATORS, CmaBoundPenalty, CmaBoundTransform, CmaCovariance, CmaDistributionParams, CmaMean, CmaMeanParams,
    CmaRestart, CmaRestartParams, CmaSample, CmaStart, CmaStartParams, CmaStepSize, CmaStepSizeParams,
    CmaStrategyParams,
)

__all__ = [
    "CmaBoundPenalty", "CmaBoundTransform", "CmaCovariance", "CmaMean", "CmaRestart", "CmaRestartParams", "CmaSample",
    "CmaStart", "CmaStartParams", "CmaStepSize", "CmaStepSizeParams", "CmaStrategyParams", "CmaesParams", "build_cmaes",
    "default_population_size", "strategy",
]

#: The boundary handlings of ``cmaes``: pycma's two (the distribution stays unbounded; the
#: update learns from the samples) and the core's repairs (spec A2).
CmaBoundary = Literal["transform", "penalty", "reflect", "clip", "random_reinit"]


class CmaesParams(CmaStartParams, CmaRestartParams, CmaStepSizeParams, CmaMeanParams):
    """CMA-ES with IPOP restarts by default; ``λ = 4 + ⌊3 ln d⌋``, ``σ₀ = 0.2 × box width``,
    pycma's strategy parameters; offspring evaluated at their image under pycma's box
    transformation."""

    restarts: Literal["ipop", "none"] = Field(
        "ipop", description="ipop: restart with lambda x population_increase when a stopping criterion is met"
    )
    boundary: CmaBoundary = Field(
        "transform", description="offspring outside the box: transform (evaluate at pycma's periodic lin-quad image, "
                                 "default), penalty (evaluate clipped, rank with pycma's adaptive penalty), or "
                                 "repair by reflect, clip, random_reinit (A2)"
    )
    learn_from: Literal["evaluated", "samples"] | None = Field(
        None, description="steps of offspring moved into the box: from the evaluated point, length-limited as an "
                          "injected solution (Hansen 2011), or from the sample; None: samples with transform and "
                          "penalty, evaluated with the repairs"
    )
    planned_iterations: int = Field(200, ge=1, description="Nc, only used without an iteration or FE budget (A17)")


def build_cmaes(p: CmaesParams) -> Optimizer:
    pycma_handling = p.boundary in ("transform", "penalty")
    if p.learn_from is None:
        p = p.model_copy(update={"learn_from": "samples" if pycma_handling else "evaluated"})
    if p.boundary == "transform":
        bound = CmaBoundTransform()
    else:
        bound = boundary_operator("clip" if p.boundary == "penalty" else p.boundary)
    sample = CmaSample()
    # a restart draws a fresh distribution as the start does: they share its parameters
    # and every update reads the same strategy parameters
    start, mean, step_size, update, penalty, restart = configured(
        p, CmaStart, CmaMean, CmaStepSize, CmaCovariance, CmaBoundPenalty, CmaRestart,
        shared=tuple(CmaDistributionParams.model_fields) + ("strategy_parameters",),
    )
    steps = [mean, step_size, update]
    if p.boundary == "penalty":
        steps.insert(0, penalty)
    if p.restarts == "ipop":
        steps.append(restart)
    return Optimizer(
        Pipeline(*steps, sample, bound, EVALUATE),
        init=Pipeline(start, sample, bound, EVALUATE),
        planned_iterations=p.planned_iterations,
    )


@hookimpl
def metaswarm_operators():
    return list(OPERATORS)


@hookimpl
def metaswarm_algorithms():
    return [AlgorithmEntry("cmaes", build_cmaes, CmaesParams,
                           "CMA-ES (Hansen 2016) with active covariance update and IPOP restarts")]

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "operators": {
        'cma_start': 'CMA-ES: initial distribution, mean uniform in the inner box, sigma0 a share of its width',
        'cma_sample': 'CMA-ES: sample lambda offspring from N(m, sigma^2 C)',
        'cma_mean': 'CMA-ES: new mean by weighted recombination of the best mu offspring',
        'cma_step_size': 'CMA-ES: cumulative step-size adaptation (CSA) of sigma, in log space and bounded',
        'cma_covariance': 'CMA-ES: rank-one and active rank-mu covariance matrix update',
        'cma_restart': 'CMA-ES: IPOP restart with a larger population when a stopping criterion is met',
        'cma_bound_transform': "CMA-ES: evaluate offspring at their image under pycma's periodic lin-quad map onto the box",
        'cma_bound_penalty': 'CMA-ES: bound penalty on the clipped distance, with adaptive coordinate weights',
    },
    "algorithms": {
        'cmaes': 'CMA-ES (Hansen 2016) with active covariance update and IPOP restarts',
    },
}
