"""metaswarm: swarm and evolutionary optimisation from small composable operators.

The core knows no algorithm and no problem by name: they come from plugins (entry-point group
``metaswarm.plugins``), the built-in ones included.

>>> import metaswarm as ms
>>> result = ms.minimize("sphere", "random_search", evaluations=1000, seed=1,
...                      problem_params={"dim": 5})
>>> result.evaluations
1000
"""

from metaswarm.base.errors import ConfigError, MetaswarmError, PluginError, UnknownNameError, UsageError
from metaswarm.blocks.boundary import Clip, RandomReinit, Reflect, boundary_operator
from metaswarm.blocks.swarm import SwarmParams, VelocitySwarmParams, configured
from metaswarm.core.checkpoint import Checkpoint
from metaswarm.core.initialization import UniformInit, VelocityOperator
from metaswarm.core.operator import Operator
from metaswarm.core.optimizer import Optimizer
from metaswarm.base.params import NoParams, Params
from metaswarm.core.pipeline import EVALUATE, Evaluate, Phase, Pipeline, Schedule, chain
from metaswarm.core.problem import FunctionProblem, Problem
from metaswarm.core.result import Result
from metaswarm.core.state import RunContext, SwarmState
from metaswarm.core.termination import (
    AnyOf, MaxEvaluations, MaxIterations, Stagnation, TargetCost, Termination, WallTime, termination,
)
from metaswarm.minimize import minimize
from metaswarm.registry.entries import AlgorithmEntry, Command, ExperimentEntry, ProblemEntry, RunKind
from metaswarm.registry.hookspecs import hookimpl
from metaswarm.registry.manager import Registry, get_registry

__version__ = "0.1.0"

__all__ = [
    "AlgorithmEntry", "AnyOf", "NoParams", "Params", "SwarmParams", "VelocitySwarmParams", "configured", "Checkpoint", "ExperimentEntry", "Clip", "Command", "ConfigError", "EVALUATE", "Evaluate",
    "FunctionProblem", "MaxEvaluations", "MaxIterations", "MetaswarmError", "Operator", "Optimizer",
    "Phase", "Pipeline", "PluginError", "Problem", "ProblemEntry", "RandomReinit", "Reflect",
    "Registry", "Result", "RunContext", "RunKind", "Schedule", "Stagnation", "SwarmState", "TargetCost",
    "Termination", "UniformInit", "UnknownNameError", "UsageError", "VelocityOperator", "WallTime", "boundary_operator", "chain",
    "get_registry", "hookimpl", "minimize", "termination",
]
