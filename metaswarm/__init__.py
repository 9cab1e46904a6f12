"""metaswarm: swarm and evolutionary optimisation from small composable operators.

The core knows no algorithm and no problem by name: they come from plugins (entry-point group
``metaswarm.plugins``), the built-in ones included.

>>> import metaswarm as ms
>>> result = ms.minimize("sphere", "random_search", evaluations=1000, seed=1,
...                      problem_params={"dim": 5})
>>> result.evaluations
1000
"""

from .boundary import Clip, RandomReinit, Reflect, boundary_operator
from .checkpoint import Checkpoint
from .entries import AlgorithmEntry, Command, ExperimentEntry, ProblemEntry, RunKind
from .errors import ConfigError, MetaswarmError, PluginError, UnknownNameError, UsageError
from .hookspecs import hookimpl
from .initialization import UniformInit, VelocityOperator
from .operator import EVALUATE, Evaluate, Operator, Phase, Pipeline, Schedule, chain
from .optimizer import Optimizer, minimize
from .problem import FunctionProblem, Problem
from .registry import Registry, get_registry
from .result import Result
from .state import RunContext, SwarmState
from .termination import (
    AnyOf, MaxEvaluations, MaxIterations, Stagnation, TargetCost, Termination, WallTime, termination,
)

__version__ = "0.1.0"

__all__ = [
    "AlgorithmEntry", "AnyOf", "Checkpoint", "ExperimentEntry", "Clip", "Command", "ConfigError", "EVALUATE", "Evaluate",
    "FunctionProblem", "MaxEvaluations", "MaxIterations", "MetaswarmError", "Operator", "Optimizer",
    "Phase", "Pipeline", "PluginError", "Problem", "ProblemEntry", "RandomReinit", "Reflect",
    "Registry", "Result", "RunContext", "RunKind", "Schedule", "Stagnation", "SwarmState", "TargetCost",
    "Termination", "UniformInit", "UnknownNameError", "UsageError", "VelocityOperator", "WallTime", "boundary_operator", "chain",
    "get_registry", "hookimpl", "minimize", "termination",
]
