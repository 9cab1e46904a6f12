"""metaswarm: swarm and evolutionary optimisation from small composable operators.

The core knows no algorithm and no problem by name: they come from plugins (entry-point group
``metaswarm.plugins``), the built-in ones included.

>>> import metaswarm as ms
>>> result = ms.minimize("sphere", "random_search", evaluations=1000, seed=1,
...                      problem_params={"dim": 5})
>>> result.evaluations
1000
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING

#: where each public name lives; a name's module is imported when the name is first used
#: (PEP 562), so ``import metaswarm`` and the command line's ``list``/``--help`` do not pay for
#: the engine, the building blocks and their pydantic models
_PUBLIC = {
    "metaswarm.base.errors": ("ConfigError", "MetaswarmError", "PluginError", "UnknownNameError", "UsageError"),
    "metaswarm.blocks.boundary": ("Clip", "RandomReinit", "Reflect", "boundary_operator"),
    "metaswarm.blocks.swarm": ("SwarmParams", "VelocitySwarmParams", "configured"),
    "metaswarm.core.checkpoint": ("Checkpoint",),
    "metaswarm.core.initialization": ("UniformInit", "VelocityOperator"),
    "metaswarm.core.operator": ("Operator",),
    "metaswarm.core.optimizer": ("Optimizer",),
    "metaswarm.base.params": ("NoParams", "Params"),
    "metaswarm.core.pipeline": ("EVALUATE", "Evaluate", "Phase", "Pipeline", "Schedule", "chain"),
    "metaswarm.core.problem": ("FunctionProblem", "Problem"),
    "metaswarm.core.result": ("Result",),
    "metaswarm.core.state": ("RunContext", "SwarmState"),
    "metaswarm.core.termination": ("AnyOf", "MaxEvaluations", "MaxIterations", "Stagnation", "TargetCost",
                                   "Termination", "WallTime", "termination"),
    "metaswarm.minimize": ("minimize",),
    "metaswarm.registry.entries": ("AlgorithmEntry", "Command", "ExperimentEntry", "ProblemEntry", "RunKind"),
    "metaswarm.registry.hookspecs": ("hookimpl",),
    "metaswarm.registry.manager": ("Registry", "get_registry"),
}
_MODULE_OF = {name: module for module, names in _PUBLIC.items() for name in names}

if TYPE_CHECKING:  # the same names, for type checkers and editors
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


def __getattr__(name: str):
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'metaswarm' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later uses are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_MODULE_OF))


class _Facade(types.ModuleType):
    """The package module. Importing the submodule ``metaswarm.minimize`` binds it on the
    package under the public name ``minimize``, which is the function: that binding is dropped."""

    def __setattr__(self, name: str, value) -> None:
        if name in _MODULE_OF and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Facade


__version__ = "0.1.0"

__all__ = [
    "AlgorithmEntry", "AnyOf", "NoParams", "Params", "SwarmParams", "VelocitySwarmParams", "configured", "Checkpoint", "ExperimentEntry", "Clip", "Command", "ConfigError", "EVALUATE", "Evaluate",
    "FunctionProblem", "MaxEvaluations", "MaxIterations", "MetaswarmError", "Operator", "Optimizer",
    "Phase", "Pipeline", "PluginError", "Problem", "ProblemEntry", "RandomReinit", "Reflect",
    "Registry", "Result", "RunContext", "RunKind", "Schedule", "Stagnation", "SwarmState", "TargetCost",
    "Termination", "UniformInit", "UnknownNameError", "UsageError", "VelocityOperator", "WallTime", "boundary_operator", "chain",
    "get_registry", "hookimpl", "minimize", "termination",
]
