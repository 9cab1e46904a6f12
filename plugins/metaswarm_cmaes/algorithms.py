"""The algorithm ``cmaes``: the CMA-ES operators composed into one optimizer (see the package's
docstring for the pipeline)."""

from __future__ import annotations

from metaswarm import EVALUATE, Optimizer, Pipeline, boundary_operator
from metaswarm.blocks.swarm import configured

from .operators import (
    CmaBoundPenalty, CmaBoundTransform, CmaCovariance, CmaDistributionParams, CmaMean, CmaRestart, CmaSample, CmaStart,
    CmaStepSize,
)
from .params import CmaesParams

__all__ = ["build_cmaes"]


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
