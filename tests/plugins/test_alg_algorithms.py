"""The algorithms pio, pppio, pso, pp-pso and de: FE accounting, budgets, ask/tell, validation,
boundary selection, composition from a run file, and search on (shifted) spheres."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import ConfigError, FunctionProblem, MaxEvaluations, MaxIterations, get_registry, termination
from metaswarm.blocks.boundary import BOUNDARY_HANDLERS
from metaswarm.tools.config import algorithm_spec, load_run_spec
from metaswarm_de import DeTrial
from metaswarm_pio import LandmarkHalving, MapCompass, ParallelLandmark
from metaswarm_predator_prey import PredatorPrey
from metaswarm_pso import PsoUpdate

ALGORITHMS = ["pio", "pppio", "pso", "pp-pso", "de"]
MOVES = (MapCompass, LandmarkHalving, ParallelLandmark, PredatorPrey, PsoUpdate, DeTrial)
EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "pp-pso.toml"
REG = get_registry()


def sphere(dim=5, lo=-5.0, hi=5.0):
    return FunctionProblem(lambda X: np.einsum("ij,ij->i", X, X), [lo] * dim, [hi] * dim)


# ------------------------------------------------------------------------------ FE accounting
@pytest.mark.parametrize(
    "name, np_, iterations, fes",
    [
        ("pppio", 20, 10, 20 + 3 * 20 * 10),
        ("pso", 20, 10, 20 + 20 * 10),
        ("pp-pso", 20, 10, 20 + 2 * 20 * 10),
        ("de", 20, 10, 20 + 20 * 10),
        # Nc1 = round(0.75 * 10) = 8 map-and-compass iterations, then landmark 10, 5
        ("pio", 20, 10, 20 + 8 * 20 + 10 + 5),
        # 150 : 50 (A18); landmark 75, 38, 19, 10, 5, 3, 2, then 43 iterations of 1
        ("pio", 150, 200, 150 + 150 * 150 + (75 + 38 + 19 + 10 + 5 + 3 + 2) + 43),
    ],
)
def test_exact_fe_accounting(name, np_, iterations, fes):
    r = REG.make_algorithm(name, population_size=np_).run(sphere(), MaxIterations(iterations), seed=1)
    assert r.evaluations == fes and r.iterations == iterations


def test_basic_pio_population_halves_150_to_1_after_the_map_and_compass_phase():
    r = REG.make_algorithm("pio").run(sphere(), MaxIterations(200), seed=2)
    per_iteration = np.diff(r.history_evaluations)
    assert per_iteration[:150].tolist() == [150] * 150
    assert per_iteration[150:158].tolist() == [75, 38, 19, 10, 5, 3, 2, 1]
    assert set(per_iteration[158:].tolist()) == {1}


@settings(max_examples=30)
@given(st.sampled_from(ALGORITHMS), st.integers(4, 30), st.integers(1, 2500), st.integers(0, 1000))
def test_fe_budget_is_spent_exactly_never_exceeded(name, np_, budget, seed):
    r = REG.make_algorithm(name, population_size=np_).run(sphere(3), MaxEvaluations(budget), seed=seed)
    if name == "pio" and r.stop_reason == "schedule_complete":  # A18: its landmark phase leaves FEs unspent
        assert r.evaluations <= budget and r.iterations == max(1, budget // np_)
    else:
        assert r.evaluations == budget and r.stop_reason == "max_evaluations"
    assert np.all(np.diff(r.history_best) <= 0)


def test_basic_pio_under_an_fe_budget_reports_unspent_fes_a18():
    r = REG.make_algorithm("pio").run(sphere(), MaxEvaluations(30_000), seed=0)
    assert r.stop_reason == "schedule_complete"
    assert r.iterations == 200 and r.evaluations == 22_845


@pytest.mark.parametrize("name", ALGORITHMS)
def test_fe_budget_with_iterations_stops_at_the_first_limit(name):
    r = REG.make_algorithm(name, population_size=10).run(sphere(), termination(iterations=50, evaluations=137), seed=0)
    assert r.evaluations <= 137


# ------------------------------------------------------------------------------ ask/tell
@pytest.mark.parametrize("name", ALGORITHMS)
@pytest.mark.parametrize("term", [MaxIterations(13), MaxEvaluations(3 * 12 + 7)], ids=["iterations", "evaluations"])
def test_ask_tell_by_hand_equals_run(name, term):
    problem = sphere()
    expected = REG.make_algorithm(name, population_size=12).run(problem, term, seed=9)
    opt = REG.make_algorithm(name, population_size=12)
    opt.start(problem, term, seed=9)
    while not opt.done:
        X = opt.ask()
        opt.tell(np.einsum("ij,ij->i", X, X))
    assert opt.result() == expected


# ------------------------------------------------------------------------------ invariants of the compositions
@pytest.mark.parametrize("name", ["pso", "pp-pso"])
def test_personal_bests_see_every_evaluation(name):
    """X_g is the best of all evaluations; with personal_best after each, it is the best P_i."""
    gaps = []

    def check(state, ctx):
        gaps.append(float(state.pbest_cost.min() - state.best_cost))
        assert np.all(state.pbest_cost <= state.costs)

    REG.make_algorithm(name, population_size=10).run(sphere(), MaxIterations(30), seed=4, callbacks=[check])
    assert gaps and set(gaps) == {0.0}


def test_de_population_holds_the_best_so_far():
    seen = []
    REG.make_algorithm("de", population_size=10).run(
        sphere(), MaxIterations(30), seed=4, callbacks=[lambda s, c: seen.append(s.costs.min() == s.best_cost)]
    )
    assert seen and all(seen)


@pytest.mark.parametrize("name", ALGORITHMS)
def test_nan_and_inf_costs_do_not_spread(name):
    def cost(X):
        f = np.einsum("ij,ij->i", X, X)
        f[X[:, 0] > 3.0] = np.nan
        f[X[:, 1] > 3.0] = np.inf
        return f

    problem = FunctionProblem(cost, [-5.0] * 3, [5.0] * 3)
    finite = []
    r = REG.make_algorithm(name, population_size=12).run(
        problem, MaxIterations(20), seed=3, callbacks=[lambda s, c: finite.append(bool(np.all(np.isfinite(s.X))))]
    )
    assert all(finite) and math.isfinite(r.best_cost) and r.invalid_evaluations > 0


# ------------------------------------------------------------------------------ hyperparameters
SWARM_DEFAULTS = {"readings": "default", "boundary": "random_reinit", "boundary_velocity": "keep"}  # A2 revised
PIGEON_DEFAULTS = {"rand": "per_component", "decay": "iteration", "velocity_scale": 0.1}  # A3 revised, A5, A19
PREDATOR_DEFAULTS = {"rho": 0.05, "rho_push": 0.05, "push_decay": False, "coordinates": "normalised",
                     "distance": "per_dimension", "acceptance": "always", "worst_becomes_predator": True}  # A10-A14
SPEC_DEFAULTS = {
    "pio": {"population_size": 150, "planned_iterations": 200, "R": 0.2, "map_compass_share": 0.75,
            **SWARM_DEFAULTS, **PIGEON_DEFAULTS},
    "pppio": {"population_size": 150, "planned_iterations": 200, "R": 0.2, "c": 0.5, "s": 0.2, "omega": "from_s",
              **PREDATOR_DEFAULTS, **SWARM_DEFAULTS, **PIGEON_DEFAULTS},
    "pso": {"population_size": 150, "w": 0.7298, "c1": 1.49618, "c2": 1.49618, "vmax": 0.2, "w_end": None,
            "velocity_scale": 0.1, **SWARM_DEFAULTS},
    "pp-pso": {"population_size": 150, "w": 0.7298, "c1": 1.49618, "c2": 1.49618, "vmax": 0.2, **PREDATOR_DEFAULTS,
               **SWARM_DEFAULTS},
    "de": {"population_size": 150, "F": 0.5, "CR": 0.9, **SWARM_DEFAULTS},
}


@pytest.mark.parametrize("name", ALGORITHMS)
def test_defaults_are_the_spec_values(name):
    params = REG.make_algorithm(name).params
    assert {k: params[k] for k in SPEC_DEFAULTS[name]} == SPEC_DEFAULTS[name]


@pytest.mark.parametrize(
    "name, field, value",
    [
        ("pio", "R", 0.0), ("pio", "R", -1.0), ("pio", "population_size", 1), ("pio", "map_compass_share", 1.0),
        ("pio", "R", math.nan), ("pio", "R", math.inf),
        ("pppio", "c", 0.0), ("pppio", "c", 1.0), ("pppio", "s", 0.0), ("pppio", "s", 1.5), ("pppio", "rho", 0.0),
        ("pppio", "coordinates", "polar"), ("pppio", "planned_iterations", 0), ("pppio", "rand", "scalar"),
        ("pppio", "decay", "linear"), ("pppio", "omega", "falling"), ("pppio", "rho_push", 0.0),
        ("pppio", "distance", "manhattan"), ("pppio", "acceptance", "sometimes"), ("pppio", "velocity_scale", -0.1),
        ("pio", "rand", "per_run"), ("pso", "boundary_velocity", "flip"), ("de", "readings", "original"),
        ("pso", "w", -0.1), ("pso", "vmax", 0.0), ("pso", "c1", -1.0), ("pso", "population_size", 1),
        ("pp-pso", "rho", -0.5),
        ("de", "population_size", 3), ("de", "F", 0.0), ("de", "F", 2.5), ("de", "CR", 1.5), ("de", "CR", -0.1),
        ("de", "boundary", "wrap"), ("pso", "boundary", "none"),
    ],
)
def test_bad_hyperparameters_are_rejected_naming_the_field(name, field, value):
    with pytest.raises(ConfigError, match=field):
        REG.make_algorithm(name, **{field: value})


@pytest.mark.parametrize("name", ALGORITHMS)
def test_unknown_hyperparameters_are_rejected(name):
    with pytest.raises(ConfigError, match="no_such"):
        REG.make_algorithm(name, no_such=1)


@pytest.mark.parametrize("name", ALGORITHMS)
@pytest.mark.parametrize("boundary", sorted(BOUNDARY_HANDLERS))
def test_the_chosen_boundary_operator_follows_every_move(name, boundary):
    opt = REG.make_algorithm(name, boundary=boundary)
    moves = 0
    for phase in opt.schedule.phases:
        steps = phase.pipeline.steps
        for step, following in zip(steps, steps[1:]):
            if isinstance(step, MOVES):
                moves += 1
                assert type(following) is BOUNDARY_HANDLERS[boundary], f"{step.name} is followed by {following!r}"
        assert not isinstance(steps[-1], MOVES)
    assert moves == {"pio": 2, "pppio": 3, "pso": 1, "pp-pso": 2, "de": 1}[name]


# ------------------------------------------------------------------------------ composition from a run file
def test_example_run_file_is_the_registered_pp_pso():
    spec = load_run_spec(EXAMPLE)
    problem = spec.problem.build()
    composed = spec.algorithm.build().run(problem, spec.termination.build(), spec.seed)
    registered = REG.make_algorithm("pp-pso", population_size=50).run(problem, spec.termination.build(), spec.seed)
    assert composed.evaluations == registered.evaluations == spec.termination.evaluations
    assert composed.best_cost == registered.best_cost
    assert np.array_equal(composed.history_best, registered.history_best)


def test_example_run_file_runs_from_the_command_line(capsys):
    from metaswarm.cli.main import main

    assert main(["run", "--config", str(EXAMPLE), "--evaluations", "2000", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert out["algorithm"] == "pp-pso" and out["evaluations"] == 2000


@pytest.mark.parametrize(
    "name, phases",
    [
        ("pppio", [{"steps": ["map_compass", "random_reinit", "evaluate", "parallel_landmark", "random_reinit",
                              "evaluate", "predator_prey", "random_reinit", "evaluate"]}]),
        ("pio", [{"steps": ["map_compass", "random_reinit", "evaluate"], "share": 0.75},
                 {"steps": ["landmark_halving", "random_reinit", "evaluate"]}]),
        ("de", [{"steps": [{"operator": "de_trial", "F": 0.7}, "reflect", "evaluate", "de_selection"]}]),
    ],
)
def test_named_algorithms_are_their_compositions(name, phases):
    params = {"F": 0.7, "boundary": "reflect"} if name == "de" else {}
    spec = {"label": name, "population_size": 16, "phases": phases}
    if name == "de":
        spec["init"] = [{"operator": "uniform_init", "population_size": 16, "velocity_scale": None}, "evaluate"]
    problem = sphere(4)
    composed = algorithm_spec(spec).build().run(problem, MaxIterations(25), seed=8)
    registered = REG.make_algorithm(name, population_size=16, **params).run(problem, MaxIterations(25), seed=8)
    assert composed.best_cost == registered.best_cost and composed.evaluations == registered.evaluations


# ------------------------------------------------------------------------------ search works
# Accuracy reached on a 10-D sphere and on a 10-D sphere whose optimum is moved (shift_seed = 101),
# default hyperparameters (Np = 150), by at least 4 of the seeds 0..4. The figures are stated
# in docs/algorithms.md. pio runs its planned 200 iterations (22,845 FEs).
SEARCH = [  # (algorithm, budget, accuracy on the sphere, on the shifted sphere)
    ("pso", {"evaluations": 20_000}, 1e-6, 1e-6),
    ("de", {"evaluations": 20_000}, 1e-3, 1e-3),
    ("pppio", {"evaluations": 20_000}, 0.1, 0.1),
    ("pp-pso", {"evaluations": 20_000}, 2.0, 2.0),
    # basic PIO contracts onto its best-so-far early (the weakness PPPIO addresses)
    ("pio", {"iterations": 200}, 2.0, 4.0),
]


@pytest.mark.parametrize("name, budget, on_sphere, on_shifted", SEARCH)
@pytest.mark.parametrize("problem_params", [{"dim": 10}, {"dim": 10, "shift_seed": 101}], ids=["sphere", "shifted"])
def test_search_reaches_the_stated_accuracy_for_most_seeds(name, budget, on_sphere, on_shifted, problem_params):
    accuracy = on_shifted if "shift_seed" in problem_params else on_sphere
    problem = REG.make_problem("sphere", **problem_params)
    initial, final = [], []
    for seed in range(5):
        r = REG.make_algorithm(name).run(problem, termination(**budget), seed=seed)
        initial.append(r.history_best[0])
        final.append(r.best_cost)
    assert sum(f <= accuracy for f in final) >= 4, f"{name}: {final}"
    assert np.median(initial) > 5 * accuracy  # far beyond what the initial population reaches


@pytest.mark.parametrize("name", ["pio", "pppio", "pso", "pp-pso"])
@pytest.mark.parametrize("scale", [0.0, 0.1, 1.0])
def test_the_initial_velocity_scale_reaches_the_first_swarm(name, scale):
    """A5: initial velocities uniform in ±scale·span (all zero for 0), whatever the algorithm."""
    problem = sphere()
    opt = REG.make_algorithm(name, population_size=400, velocity_scale=scale)
    opt.start(problem, MaxIterations(3), seed=2)
    opt.ask()  # the initial population, not evaluated yet
    V = opt.state.V
    span = problem.upper - problem.lower
    assert V.shape == (400, problem.dimension)
    assert np.all(np.abs(V) <= scale * span)
    if scale:
        assert np.all(np.abs(V).max(axis=0) > 0.9 * scale * span)
