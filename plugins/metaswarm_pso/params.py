"""The hyperparameters of ``pso`` and ``pp-pso`` (``spso``'s are in :mod:`metaswarm_pso.spso`):
what ``metaswarm describe`` shows, importable without the engine (the builders,
:mod:`metaswarm_pso.algorithms`, are imported on the first build)."""

from __future__ import annotations

from metaswarm.blocks.swarm import VelocitySwarmParams
from metaswarm_predator_prey.operators import PredatorPreyParams

from .operators import PsoUpdateParams

__all__ = ["PpPsoParams", "PsoParams"]


class PsoParams(PsoUpdateParams, VelocitySwarmParams):
    """Global-best PSO (A15): ``w = 0.7298``, ``c1 = c2 = 1.49618``, clamp ``0.2·(ub − lb)``; ``Np = 150``.

    Boundary handling as for every algorithm (A2 revised: random re-initialisation);
    ``readings = "literal"`` clips.
    """


class PpPsoParams(PsoUpdateParams, PredatorPreyParams, VelocitySwarmParams):
    """PSO with predator-prey: the PSO defaults and ``ρ = 0.05`` (A14)."""
