"""The hyperparameters of ``cmaes``: what ``metaswarm describe`` shows, importable without the
engine (the builder, :mod:`metaswarm_cmaes.algorithms`, is imported on the first build)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .operators import CmaMeanParams, CmaRestartParams, CmaStartParams, CmaStepSizeParams

__all__ = ["CmaBoundary", "CmaesParams"]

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
