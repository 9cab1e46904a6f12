"""The algorithms ``de`` and ``jade``: their operators composed into optimizers::

    de   = de_trial → bound → EVALUATE → de_selection
    jade = jade_trial → bound → EVALUATE → jade_selection
"""

from __future__ import annotations

from metaswarm import EVALUATE, Optimizer, Pipeline, UniformInit
from metaswarm.blocks.swarm import configured

from . import DeParams
from .jade import JadeParams, JadeSelection, JadeTrial
from .operators import DeSelection, DeTrial

__all__ = ["build_de", "build_jade"]


def build_de(p: DeParams) -> Optimizer:
    """DE/rand/1/bin with greedy one-to-one selection; ``Np`` FEs per iteration; no velocities."""
    (trial,) = configured(p, DeTrial)
    return Optimizer(
        Pipeline(trial, p.bound(), EVALUATE, DeSelection()),
        init=Pipeline(UniformInit(population_size=p.population_size, velocity_scale=None), EVALUATE),
        population_size=p.population_size, planned_iterations=p.planned_iterations,
    )


def build_jade(p: JadeParams) -> Optimizer:
    """JADE; ``Np`` FEs per iteration."""
    trial, selection = configured(p, JadeTrial, JadeSelection)
    return Optimizer(
        Pipeline(trial, p.bound(), EVALUATE, selection),
        init=Pipeline(UniformInit(population_size=p.population_size, velocity_scale=None), EVALUATE),
        population_size=p.population_size, planned_iterations=p.planned_iterations,
    )
