"""CMA-ES as a metaswarm plugin: the algorithm ``cmaes``, composed of the operators
``cma_start``, ``cma_sample``, ``cma_mean``, ``cma_step_size``, ``cma_covariance`` and
``cma_restart`` (IPOP).

The update follows Hansen (2016), "The CMA Evolution Strategy: A Tutorial" (arXiv:1604.00772),
with active covariance adaptation; restarts are IPOP-CMA-ES (Auger & Hansen 2005)::

    init     = cma_start → cma_sample → bound → EVALUATE
    cmaes    = cma_mean → cma_step_size → cma_covariance → [cma_restart] → cma_sample → bound → EVALUATE

The distribution lives in the swarm state (``cma_mean``, ``cma_sigma``, ``cma_C``…): no
operator keeps anything between steps.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from metaswarm import EVALUATE, AlgorithmEntry, Optimizer, Pipeline, boundary_operator, hookimpl
from metaswarm.blocks.swarm import Boundary, configured

from .kernels import default_population_size, strategy
from .operators import (
    OPERATORS, CmaCovariance, CmaMean, CmaMeanParams, CmaRestart, CmaRestartParams, CmaSample, CmaStart, CmaStartParams, CmaStepSize,
)

__all__ = [
    "CmaCovariance", "CmaMean", "CmaRestart", "CmaRestartParams", "CmaSample", "CmaStart", "CmaStartParams",
    "CmaStepSize", "CmaesParams", "build_cmaes", "default_population_size", "strategy",
]


class CmaesParams(CmaRestartParams, CmaMeanParams):
    """CMA-ES with IPOP restarts by default; ``λ = 4 + ⌊3 ln d⌋``, ``σ₀ = 0.2 × box width``."""

    restarts: Literal["ipop", "none"] = Field(
        "ipop", description="ipop: restart with lambda x population_increase when a stopping criterion is met"
    )
    boundary: Boundary = Field(
        "reflect", description="how an offspring outside the box is brought into it for evaluation (A2)"
    )
    planned_iterations: int = Field(200, ge=1, description="Nc, only used without an iteration or FE budget (A17)")


def build_cmaes(p: CmaesParams) -> Optimizer:
    bound = boundary_operator(p.boundary)
    sample = CmaSample()
    # a restart draws a fresh distribution as the start does: they share its parameters
    start, mean, restart = configured(p, CmaStart, CmaMean, CmaRestart, shared=tuple(CmaStartParams.model_fields))
    steps = [mean, CmaStepSize(), CmaCovariance()]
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
