"""Seeded runs of the PIO family give, bit for bit, the results kept in ``data/pinned_runs.json``.

The kept results were computed by the operators and engine as they were before their
per-generation overhead was cut (issue 23), so this test holds every later change of the
engine, the PIO operators and the predator-prey kernel to the same arithmetic and the same
random stream (the three UCAV ones were made again when the shares of crossing pieces on
Eq. (1) began to take fast clearances, ``docs/ucav.md``, *Crossing shares*): the same best cost (compared as ``float.hex``), the same best position and the
same convergence history (compared by the SHA-256 of their bytes). The cases cover both
reading sets, both phases of ``pio``, the predator-prey readings of A19f–A19h, a UCAV case and
a constrained problem under each comparison rule (C9). Regenerate, only after a change that is
meant to change results, with::

    METASWARM_REGENERATE_GOLDEN=1 .venv/bin/python -m pytest -q -p no:cacheprovider tests/plugins/test_alg_pinned.py
"""

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest

from metaswarm import MaxIterations, get_registry

PINNED = Path(__file__).parent / "data" / "pinned_runs.json"

SPHERE = ("sphere", {"dim": 30})
CONSTRAINED = ("bbob-constrained", {"function": 2, "instance": 1, "dim": 5})
#: name → (algorithm, its parameters, (problem, its parameters), iterations, seed, constraint method)
CASES = {
    "pio/sphere/default": ("pio", {"population_size": 50}, SPHERE, 80, 11, None),
    "pio/sphere/literal": ("pio", {"population_size": 50, "readings": "literal"}, SPHERE, 80, 12, None),
    "pppio/sphere/default": ("pppio", {"population_size": 50}, SPHERE, 40, 13, None),
    "pppio/sphere/literal": ("pppio", {"population_size": 50, "readings": "literal"}, SPHERE, 40, 14, None),
    "pppio/sphere/greedy-euclidean-raw": (
        "pppio", {"population_size": 30, "acceptance": "greedy", "distance": "euclidean", "coordinates": "raw",
                  "push_decay": True, "worst_becomes_predator": False}, SPHERE, 30, 15, None),
    "pppio/sphere/printed-omega": ("pppio", {"population_size": 30, "omega": "printed", "decay": "progress"},
                                   SPHERE, 30, 16, None),
    "pp-pso/sphere/default": ("pp-pso", {"population_size": 30}, SPHERE, 30, 17, None),
    "pio/ucav-case1": ("pio", {"population_size": 20}, ("ucav-case1", {}), 12, 18, None),
    "pppio/ucav-case1": ("pppio", {"population_size": 20}, ("ucav-case1", {}), 8, 19, None),
    "pppio/ucav-case1/literal": ("pppio", {"population_size": 20, "readings": "literal"}, ("ucav-case1", {}), 8, 20,
                                 None),
    **{f"{alg}/bbob-constrained/{method}": (alg, {"population_size": 20}, CONSTRAINED, 40, 21, method)
       for alg in ("pio", "pppio") for method in ("penalty", "feasibility", "epsilon", "stochastic_ranking")},
}


def digest(array) -> str:
    return hashlib.sha256(np.ascontiguousarray(array, dtype=float).tobytes()).hexdigest()


def outcome(case) -> dict:
    algorithm, params, (problem, problem_params), iterations, seed, method = case
    registry = get_registry()
    result = registry.make_algorithm(algorithm, **params).run(
        registry.make_problem(problem, **problem_params), MaxIterations(iterations), seed=seed,
        constraint_handling=None if method is None else registry.make_constraint_method(method))
    return {"best_cost": float(result.best_cost).hex(), "evaluations": int(result.evaluations),
            "best_x": digest(result.best_x), "history_best": digest(result.history_best)}


def test_regenerate_pinned_runs_only_on_request():
    if os.environ.get("METASWARM_REGENERATE_GOLDEN") != "1":
        pytest.skip("set METASWARM_REGENERATE_GOLDEN=1 to write data/pinned_runs.json anew")
    PINNED.write_text(json.dumps({name: outcome(case) for name, case in CASES.items()}, indent=1) + "\n")


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_seeded_run_gives_the_pinned_result(name):
    pinned = json.loads(PINNED.read_text())
    assert name in pinned, f"no pinned result for {name}: regenerate data/pinned_runs.json"
    assert outcome(CASES[name]) == pinned[name]
