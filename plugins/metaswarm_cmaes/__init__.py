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

from metaswarm import AlgorithmEntry, hookimpl
from metaswarm.registry.entries import DeferredBuild

from .kernels import default_population_size, strategy
from .operators import (
    OPERATORS, CmaBoundPenalty, CmaBoundTransform, CmaCovariance, CmaMean, CmaRestart, CmaRestartParams, CmaSample,
    CmaStart, CmaStartParams, CmaStepSize, CmaStepSizeParams, CmaStrategyParams,
)
from .params import CmaesParams

__all__ = [
    "CmaBoundPenalty", "CmaBoundTransform", "CmaCovariance", "CmaMean", "CmaRestart", "CmaRestartParams", "CmaSample",
    "CmaStart", "CmaStartParams", "CmaStepSize", "CmaStepSizeParams", "CmaStrategyParams", "CmaesParams",
    "default_population_size", "strategy",
]


def __getattr__(name: str):
    # the builder composes the engine's pipelines: imported on first use, not with the plugin
    # (so not in __all__)
    if name == "build_cmaes":
        from .algorithms import build_cmaes

        return build_cmaes
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@hookimpl
def metaswarm_operators():
    return list(OPERATORS)


@hookimpl
def metaswarm_algorithms():
    return [AlgorithmEntry("cmaes", DeferredBuild("metaswarm_cmaes.algorithms", "build_cmaes"), CmaesParams,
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
