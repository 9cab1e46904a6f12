"""COCO's bbob suites for metaswarm: the ``bbob`` and ``bbob-constrained`` problems and the
``metaswarm coco`` command.

``bbob`` (``function`` 1–24, ``instance``, ``dim``) and ``bbob-constrained`` (``function``
1–54, with ``n_ieq`` inequality constraints, spec C1) are evaluated by ``cocoex``; ``metaswarm
coco ALGORITHM…`` runs a suite through the experiment runner and writes COCO's own data
format (read by ``cocopp``) next to metaswarm's records and report; ``--suite
bbob-constrained`` runs the constrained suite with a constraint-handling method per algorithm.
Needs the ``coco`` extra: ``pip install 'metaswarm[coco]'``.
"""

from __future__ import annotations

from metaswarm import ProblemEntry, hookimpl

from .bbob import FUNCTION_GROUPS, BbobParams, BbobProblem, function_group
from .constrained import BbobConstrainedParams, BbobConstrainedProblem

__all__ = ["FUNCTION_GROUPS", "BbobParams", "BbobProblem", "function_group", "BbobConstrainedParams",
           "BbobConstrainedProblem"]


def _build(params: BbobParams) -> BbobProblem:
    return BbobProblem(params)


def _build_constrained(params: BbobConstrainedParams) -> BbobConstrainedProblem:
    return BbobConstrainedProblem(params)


@hookimpl
def metaswarm_problems():
    return [
        ProblemEntry(
            "bbob", _build, BbobParams,
            "COCO bbob suite: function 1-24, instance, dim in 2,3,5,10,20,40 (cocoex; target f_opt)",
            examples=({"function": 1, "dim": 2}, {"function": 8, "instance": 3, "dim": 5},
                      {"function": 21, "instance": 2, "dim": 3}),
        ),
        ProblemEntry(
            "bbob-constrained", _build_constrained, BbobConstrainedParams,
            "COCO bbob-constrained suite: function 1-54 (9 objectives x 6 numbers of linear constraints), "
            "instance, dim in 2,3,5,10,20,40 (cocoex; target f_opt)",
            examples=({"function": 1, "dim": 2}, {"function": 20, "instance": 2, "dim": 3}),
        ),
    ]


@hookimpl
def metaswarm_commands():
    from .command import BUNDLED, coco_command
    from .suite import bundled_suites

    BUNDLED.update(bundled_suites())  # every suite file shipped in experiments/, by its name
    return [coco_command]


@hookimpl
def metaswarm_solution_metrics(problem, x):
    if isinstance(problem, BbobConstrainedProblem):
        return {"f_opt": problem.optimum_cost, "function": problem.bbob_params.function,
                "group": problem.group, "coco_id": problem.coco_id, "n_ieq": problem.n_ieq}
    if not isinstance(problem, BbobProblem):
        return None
    return {"f_opt": problem.optimum_cost, "function": problem.bbob_params.function,
            "group": problem.group, "coco_id": problem.coco_id}

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "problems": {
        'bbob': 'COCO bbob suite: function 1-24, instance, dim in 2,3,5,10,20,40 (cocoex; target f_opt)',
        'bbob-constrained': 'COCO bbob-constrained suite: function 1-54 (9 objectives x 6 numbers of linear constraints), instance, dim in 2,3,5,10,20,40 (cocoex; target f_opt)',
    },
    "commands": {
        'coco': "run COCO's bbob suite: runtime ECDFs, COCO's data format, cocopp",
    },
}
