"""The algorithm ``random_search``: ``uniform_sample → EVALUATE``, from a uniform first population."""

from __future__ import annotations

from metaswarm import EVALUATE, Optimizer, Pipeline, UniformInit

from . import RandomSearchParams, UniformSample

__all__ = ["build_random_search"]


def build_random_search(p: RandomSearchParams) -> Optimizer:
    """Uniform random sampling of the box, ``population_size`` points per iteration."""
    return Optimizer(
        Pipeline(UniformSample(), EVALUATE),
        init=Pipeline(UniformInit(population_size=p.population_size, velocity_scale=None), EVALUATE),
    )
