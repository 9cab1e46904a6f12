"""Constrained runs end to end (spec C1–C3, C9): the engine, minimize in scipy's form, the run spec and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import NonlinearConstraint

from metaswarm import FunctionProblem, MaxEvaluations, get_registry, minimize
from metaswarm.base.errors import ConfigError, UnknownNameError
from metaswarm.cli.main import main
from metaswarm.constraints import Epsilon, Evaluation
from metaswarm.core.termination import AnyOf, TargetCost
from metaswarm.tools.config import RunSpec

SPHERE = lambda x: x[0] ** 2 + x[1] ** 2  # noqa: E731
HALF_PLANE = {"type": "ineq", "fun": lambda x: x[0] + x[1] - 1}  # x0 + x1 >= 1


def test_the_scipy_example_reaches_the_constrained_optimum_with_the_default_algorithm():
    r = minimize(SPHERE, [(-5, 5)] * 2, constraints=HALF_PLANE, seed=1)
    assert r.feasible and r.success and r.stop_reason == "convergence"
    assert np.abs(r.best_x - 0.5).max() < 1e-6
    assert r.constraints["method"] == "feasibility"
    assert f"({r.best_x[0]:.6f}, {r.best_x[1]:.6f})" == "(0.500000, 0.500000)"


def test_an_infeasible_problem_is_not_a_success_and_says_why():
    r = minimize(SPHERE, [(-5, 5)] * 2, constraints={"type": "ineq", "fun": lambda x: x[0] - 10},
                 algorithm="de", evaluations=2_000, seed=1)
    assert not r.feasible and not r.success
    assert "No feasible point was found" in r.message
    assert r.constraints["first_feasible_evaluation"] is None and r.constraints["best_feasible_x"] is None
    assert r.violation == pytest.approx(10 - r.best_x[0])  # the best row is the least violating one
    assert r.best_x[0] == pytest.approx(5, abs=1e-3)


def test_nonlinear_constraint_lists_and_vectorized_constraints_agree():
    ring = NonlinearConstraint(lambda x: x[0] ** 2 + x[1] ** 2, 1.0, 4.0)  # 1 <= |x|^2 <= 4: two inequalities
    line = {"type": "eq", "fun": lambda x, a: x[0] - a, "args": (1.5,)}
    p = FunctionProblem(lambda x: float(x.sum()), [-3, -3], [3, 3], vectorized=False, constraints=[ring, line])
    assert (p.n_ieq, p.n_eq) == (2, 1)
    X = np.array([[1.5, 0.0], [0.0, 0.0], [1.5, 1.5]])
    ev = p.evaluate(X)
    assert np.allclose(ev.ineq, [[1 - 2.25, 2.25 - 4], [1, -4], [1 - 4.5, 4.5 - 4]])
    assert np.allclose(ev.eq, [[0.0], [-1.5], [0.0]])
    batch = FunctionProblem(lambda X: X.sum(axis=1), [-3, -3], [3, 3], vectorized=True, constraints=[
        NonlinearConstraint(lambda X: (X ** 2).sum(axis=1), 1.0, 4.0),
        {"type": "eq", "fun": lambda X, a: X[:, 0] - a, "args": (1.5,)}])
    other = batch.evaluate(X)
    assert np.array_equal(other.ineq, ev.ineq) and np.array_equal(other.eq, ev.eq)


def test_scipy_form_errors_name_what_is_wrong():
    with pytest.raises(ConfigError, match="'type' = 'le' is invalid"):
        minimize(SPHERE, [(-1, 1)] * 2, constraints={"type": "le", "fun": SPHERE})
    with pytest.raises(ConfigError, match="expected scipy's form"):
        minimize(SPHERE, [(-1, 1)] * 2, constraints=42)
    with pytest.raises(ConfigError, match="constraints go with a function"):
        minimize("sphere", "de", constraints=HALF_PLANE, problem_params={"dim": 2})
    with pytest.raises(UnknownNameError, match="did you mean 'epsilon'"):
        minimize(SPHERE, [(-1, 1)] * 2, constraints=HALF_PLANE, constraint_handling="epsilonn")


def test_constraint_handling_changes_nothing_for_an_unconstrained_function():
    runs = [minimize(SPHERE, [(-5, 5)] * 2, algorithm="pso", evaluations=600, seed=3, constraint_handling=m)
            for m in (None, "epsilon", "penalty", "stochastic_ranking")]
    assert all(np.array_equal(r.best_x, runs[0].best_x) and r.best_cost == runs[0].best_cost for r in runs)
    assert all(r.constraints is None for r in runs)


def test_first_feasible_evaluation_and_the_best_feasible_row():
    # feasible only where x0 > 4.5: the first population of 10 rows rarely has one
    con = {"type": "ineq", "fun": lambda X: X[:, 0] - 4.5}
    r = minimize(lambda X: (X ** 2).sum(axis=1), [(-5, 5)] * 2, vectorized=True, constraints=con,
                 algorithm="de", population_size=10, evaluations=3_000, seed=2)
    first = r.constraints["first_feasible_evaluation"]
    assert first is not None and 1 <= first <= 3_000
    assert r.feasible and r.best_x[0] >= 4.5
    assert np.array_equal(r.constraints["best_feasible_x"], r.best_x)
    assert r.constraints["best_feasible_cost"] == pytest.approx(r.best_cost)


def same_constraints(a, b) -> bool:
    ca, cb = dict(a.constraints), dict(b.constraints)
    return np.array_equal(ca.pop("best_feasible_x"), cb.pop("best_feasible_x")) and ca == cb


class Cheaper(FunctionProblem):
    """f = x0; feasible only where x0 >= 0: every infeasible row is cheaper than the target."""

    def __init__(self):
        super().__init__(lambda X: X[:, 0], [-1, -1], [1, 1],
                         constraints={"type": "ineq", "fun": lambda X: X[:, 0]})


def test_a_target_is_met_only_by_a_feasible_best():
    opt = get_registry().make_algorithm("de", population_size=8)
    r = opt.run(Cheaper(), AnyOf(MaxEvaluations(400), TargetCost(-0.5)), seed=1)
    assert r.stop_reason == "max_evaluations"  # infeasible rows cost < -0.5 but never meet the target
    assert r.feasible and r.best_x[0] >= 0
    r2 = opt.run(Cheaper(), AnyOf(MaxEvaluations(4000), TargetCost(0.01)), seed=1)
    assert r2.stop_reason == "target_cost" and r2.feasible and r2.best_cost <= 0.01


def test_ask_and_tell_with_an_evaluation_give_the_run_result():
    problem = Cheaper()
    opt = get_registry().make_algorithm("jade", population_size=8)
    expected = opt.run(problem, MaxEvaluations(240), seed=4, constraint_handling=Epsilon())
    opt.start(problem, MaxEvaluations(240), seed=4, constraint_handling=Epsilon())
    while not opt.done:
        X = opt.ask()
        ev = problem.evaluate(X)
        opt.tell(Evaluation(ev.costs, ev.ineq))
    got = opt.result()
    assert np.array_equal(got.best_x, expected.best_x) and same_constraints(got, expected)
    opt.start(problem, MaxEvaluations(240), seed=4)
    opt.ask()
    with pytest.raises(ConfigError, match="declares 1 inequality"):
        opt.tell(np.zeros(8))


def test_a_resumed_epsilon_run_gives_the_uninterrupted_result(tmp_path):
    problem = FunctionProblem(lambda X: (X ** 2).sum(axis=1), [-5] * 3, [5] * 3,
                              constraints={"type": "ineq", "fun": lambda X: X.sum(axis=1) - 2})
    opt = get_registry().make_algorithm("pso", population_size=12)
    full = opt.run(problem, MaxEvaluations(1_200), seed=5, constraint_handling=Epsilon())
    taken = []

    def stop_at_20(state, ctx):
        if state.iteration == 20:
            taken.append(opt.checkpoint())
            return True

    opt.run(problem, MaxEvaluations(1_200), seed=5, callbacks=[stop_at_20], constraint_handling=Epsilon())
    path = taken[0].save(tmp_path / "eps.ckpt")
    assert taken[0].rule_state["epsilon0"] >= 0
    resumed = opt.run(problem, MaxEvaluations(1_200), resume=path, constraint_handling=Epsilon())
    assert np.array_equal(resumed.best_x, full.best_x) and resumed.best_cost == full.best_cost
    assert same_constraints(resumed, full)
    assert np.array_equal(resumed.history_best, full.history_best)


def test_every_method_runs_every_built_in_algorithm_on_a_constrained_problem():
    registry = get_registry()
    for algorithm in ("pso", "pp-pso", "spso", "de", "jade", "pio", "pppio", "random_search", "cmaes"):
        opt = registry.make_algorithm(algorithm, population_size=10) if algorithm != "random_search" else \
            registry.make_algorithm(algorithm, population_size=10)
        for method in ("penalty", "feasibility", "epsilon", "stochastic_ranking"):
            r = opt.run(Cheaper(), MaxEvaluations(300), seed=1,
                        constraint_handling=registry.make_constraint_method(method))
            assert r.evaluations <= 300 and r.constraints["method"] == method, (algorithm, method)


# ------------------------------------------------------------------------------------------ run spec and CLI
def test_run_spec_names_the_method_and_is_written_without_it_when_unset():
    spec = RunSpec.model_validate({"problem": {"name": "sphere", "dim": 2}, "algorithm": {"name": "de"},
                                   "constraint_handling": "epsilon", "constraint_params": {"cp": 3.0}})
    assert spec.constraint_method() == Epsilon(cp=3.0)
    plain = RunSpec.model_validate({"problem": {"name": "sphere"}, "algorithm": {"name": "de"}})
    assert "constraint_handling" not in plain.model_dump() and plain.constraint_method() is None
    bad = RunSpec.model_validate({"problem": {"name": "sphere"}, "algorithm": {"name": "de"},
                                  "constraint_handling": "nope"})
    with pytest.raises(UnknownNameError, match="known constraint handling methods"):
        bad.execute()


def test_cli_flag_unknown_method_exits_2_before_any_work(capsys, tmp_path):
    out = tmp_path / "out"
    code = main(["run", "--problem", "sphere", "--algorithm", "de", "--evaluations", "100",
                 "--constraint-handling", "epsilom", "--out", str(out), "--quiet"])
    assert code == 2
    assert "did you mean 'epsilon'" in capsys.readouterr().err
    assert not (out / "result.json").exists()


def test_cli_flag_and_toml_select_the_method(capsys, tmp_path):
    config = tmp_path / "run.toml"
    config.write_text('seed = 1\nconstraint_handling = "penalty"\n[problem]\nname = "sphere"\ndim = 2\n'
                      '[algorithm]\nname = "de"\n[termination]\nevaluations = 200\n')
    assert main(["run", "--config", str(config), "--json", "--quiet"]) == 0
    unconstrained = json.loads(capsys.readouterr().out)
    # sphere is unconstrained: the method changes nothing; a spent budget is not convergence (scipy's success)
    assert unconstrained["success"] is False and unconstrained["message"].startswith("Evaluation budget reached")
    assert main(["run", "--config", str(config), "--constraint-handling", "epsilon", "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["best_cost"] == unconstrained["best_cost"]


def test_list_and_describe_show_the_methods(capsys):
    assert main(["list"]) == 0
    text = capsys.readouterr().out
    assert "constraint methods (4):" in text and "stochastic_ranking" in text
    assert main(["list", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    rows = {r["name"]: r for r in listing["constraint_methods"]}
    assert rows["epsilon"]["spec"] == ["C7"] and {p["name"] for p in rows["epsilon"]["parameters"]} == {
        "theta", "cp", "control_share"}
    assert main(["describe", "stochastic_ranking"]) == 0
    text = capsys.readouterr().out
    assert "constraint method stochastic_ranking" in text and "probability: float = 0.45" in text and "C8" in text
