"""COCO's bbob-constrained suite: the problem against cocoex, FE and constraint-evaluation
accounting against COCO's counters, the suite file's constraint handling, `metaswarm coco
--suite bbob-constrained`, COCO's data read by cocopp, runtimes from COCO's logs."""

import dataclasses
import pickle
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm import ConfigError
from metaswarm.cli.main import main
from metaswarm.constraints import Evaluation
from metaswarm_coco.constrained import FUNCTIONS, OBJECTIVES, coco_constrained_problem, objective_of
from metaswarm_coco.ecdf import TARGETS, coco_runtimes
from metaswarm_coco.suite import (CocoSuite, bundled_suites, execute_coco_run, load_suite, parse_algorithm_tables,
                                  plan_suite, suite_from_mapping)
from tests.scripts import load_script

cocoex = pytest.importorskip("cocoex")

SUITE_FILE = Path(__file__).resolve().parents[2] / "problems" / "metaswarm_coco" / "experiments" / "bbob-constrained.toml"


def tiny_suite(algorithms=("cmaes",), handling=(), **kw):
    algs, _ = parse_algorithm_tables(list(algorithms), "test")
    base = dict(algorithms=algs, suite="bbob-constrained", dims=(2,), functions=(1,), instances=(1,),
                budget_multiplier=30, handling=handling)
    base.update(kw)
    return CocoSuite(**base)


def test_problem_is_cocoex_with_its_constraints(registry):
    p = registry.make_problem("bbob-constrained", function=48, instance=3, dim=5)
    _, raw = coco_constrained_problem(48, 3, 5)
    X = np.random.default_rng(1).uniform(-5, 5, (7, 5))
    ev = p.evaluate(X)
    assert isinstance(ev, Evaluation)
    assert p.n_ieq == raw.number_of_constraints == 9 + 9 * 5 // 2  # f48: the sixth count, 9 + 9d/2
    assert np.array_equal(ev.costs, [raw(x) for x in X])
    assert np.array_equal(ev.ineq, [raw.constraint(x) for x in X])
    assert p.coco.evaluations == p.coco.evaluations_constraints == 7  # every row reaches cocoex once per kind
    assert p.coco_id == "bbob-constrained_f048_i03_d05" and p.group == "Rastrigin separable"
    # the optimum is feasible and has the stated cost; random points cost more or are infeasible
    assert np.all(raw.constraint(p.optimum_x) <= 0)
    assert p.optimum_cost == pytest.approx(raw(p.optimum_x), abs=1e-12)
    feasible = np.all(ev.ineq <= 0, axis=1)
    assert np.all(ev.costs[feasible] >= p.optimum_cost)


@settings(max_examples=15)
@given(st.integers(1, 54), st.sampled_from([2, 3, 5]), st.integers(0, 2**31 - 1))
def test_rows_are_evaluated_independently_of_the_batch(function, dim, seed):
    from metaswarm_coco.constrained import BbobConstrainedParams, BbobConstrainedProblem

    p = BbobConstrainedProblem(BbobConstrainedParams(function=function, instance=1, dim=dim))
    X = np.random.default_rng(seed).uniform(-5, 5, (4, dim))
    whole = p.evaluate(X)
    rows = [p.evaluate(X[k:k + 1]) for k in (3, 1, 0, 2)]
    order = [3, 1, 0, 2]
    assert np.array_equal(whole.costs[order], [r.costs[0] for r in rows])
    assert np.array_equal(whole.ineq[order], [r.ineq[0] for r in rows])
    assert whole.ineq.shape == (4, p.n_ieq) and p.coco.evaluations == 8


def test_pickles_by_its_parameters(registry):
    p = registry.make_problem("bbob-constrained", function=20, instance=2, dim=3)
    X = np.random.default_rng(2).uniform(-5, 5, (5, 3))
    q = pickle.loads(pickle.dumps(p))
    a, b = p.evaluate(X), q.evaluate(X)
    assert np.array_equal(a.costs, b.costs) and np.array_equal(a.ineq, b.ineq)
    assert q.coco.evaluations == 5 and q.optimum_cost == p.optimum_cost


@pytest.mark.parametrize("bad", [{"function": 55}, {"function": 0}, {"dim": 7}, {"instance": 0}])
def test_rejects_bad_parameters(registry, bad):
    with pytest.raises(ConfigError):
        registry.make_problem("bbob-constrained", **bad)


def test_objectives_cover_the_suite():
    assert len(FUNCTIONS) == 54
    assert [objective_of(f) for f in FUNCTIONS] == [o for o in OBJECTIVES for _ in range(6)]
    pairs = [coco_constrained_problem(f, 1, 10) for f in range(7, 13)]  # (suite, problem): the suite outlives it
    counts = [problem.number_of_constraints for _, problem in pairs]
    assert counts == [1, 3, 9, 9 + 30 // 4, 9 + 30 // 2, 9 + 90 // 2]  # the second objective's six variants
    assert objective_of(7) == objective_of(12) == "ellipsoid separable"
    with pytest.raises(ConfigError, match="1-54"):
        objective_of(55)


@pytest.mark.parametrize("algorithm, method", [
    ("cmaes", "feasibility"), ("jade", "epsilon"), ("de", "stochastic_ranking"), ("pso", "penalty"),
    ("pio", "feasibility"), ("pppio", "epsilon"), ("pp-pso", "stochastic_ranking"), ("spso", "penalty"),
    ("random_search", "epsilon"),
])
def test_observed_run_counts_exactly_what_coco_counts(registry, algorithm, method):
    assert algorithm in registry.algorithms and method in registry.constraint_methods
    suite = tiny_suite([{"name": algorithm}], handling=((algorithm, method, ()),), functions=(50,), dims=(3,),
                       budget_multiplier=41)
    task = plan_suite(suite)[0]
    assert task.run_spec["constraint_handling"] == method
    payload = execute_coco_run(task)
    result, metrics = payload["result"], payload["metrics"]
    # f50 (Rastrigin, 3 linear constraints) is not solved in 123 FEs: the whole budget is spent
    assert result["evaluations"] == metrics["coco_evaluations"] == metrics["coco_constraint_evaluations"] == 123
    assert result["constraints"]["method"] == method
    info = next(v for k, v in metrics["coco_data"].items() if k.endswith(".info"))
    assert "suite = 'bbob-constrained', funcId = 50" in info and "logger = 'bbob-constrained'" in info
    assert info.strip().splitlines()[-1].split(", ")[1].startswith("1:123|")


def test_bundled_suite_names_methods_per_algorithm():
    assert bundled_suites()["bbob-constrained"] == "bbob-constrained.toml"
    suite = load_suite(SUITE_FILE)
    assert suite.constrained and suite.functions == FUNCTIONS
    assert {label: suite.handling_of(label)["constraint_handling"] for label in suite.labels} == {
        "cmaes-feasibility": "feasibility", "cmaes-epsilon": "epsilon", "jade-feasibility": "feasibility",
        "jade-epsilon": "epsilon"}
    small = dataclasses.replace(suite, dims=(2,), functions=(3,), instances=(1, 2))
    tasks = plan_suite(small)
    assert len(tasks) == 8
    assert {(t.algorithm_label, t.run_spec["constraint_handling"]) for t in tasks} == {
        (label, suite.handling_of(label)["constraint_handling"]) for label in suite.labels}
    assert all(t.problem_label.startswith("bbob-constrained_f003_i0") for t in tasks)


def test_suite_file_constraint_params_reach_the_run():
    suite = suite_from_mapping({"suite": "bbob-constrained", "functions": "2", "dims": [2], "instances": "1",
                                "algorithms": [{"name": "de", "constraint_handling": "epsilon",
                                                "constraint_params": {"cp": 3.0}}]}, "s.toml")
    (task,) = plan_suite(suite)
    assert task.run_spec["constraint_params"] == {"cp": 3.0}
    assert execute_coco_run(task)["result"]["constraints"]["method"] == "epsilon"


@pytest.mark.parametrize("data, message", [
    ({"suite": "bbob-constrained", "algorithms": [{"name": "de", "constraint_handling": "epsilom"}]},
     "did you mean 'epsilon'"),
    ({"suite": "bbob-constrained", "algorithms": [{"name": "de", "constraint_handling": "epsilon",
                                                    "constraint_params": {"cp": -1}}]}, "cp"),
    ({"algorithms": [{"name": "de", "constraint_handling": "epsilon"}]}, "no constraints"),
    ({"suite": "bbob-constrained", "functions": "50-55", "algorithms": ["de"]}, "out of range 1-54"),
    ({"functions": "30", "algorithms": ["de"]}, "out of range 1-24"),
    ({"suite": "bbob-noisy", "algorithms": ["de"]}, "suite = 'bbob-noisy' is invalid"),
])
def test_suite_file_errors_name_the_field(data, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        suite_from_mapping(data, "s.toml")


def test_command_line_names_carry_no_constraint_handling():
    from metaswarm_coco.suite import parse_algorithms

    with pytest.raises(ConfigError, match="suite file"):
        parse_algorithms([{"name": "de", "constraint_handling": "epsilon"}], "command line")


def test_runtimes_from_cocos_log():
    dat = ("% f evaluations | g evaluations | best noise-free fitness - Fopt (1.0e+00) + sum g_i+ | ...\n"
           "1 1 +5.0e+02 +5.0e+02 0 +1.0 +2.0\n"
           "4 4 +3.0e+00 +4.0e+00 0 +1.0 +2.0\n"
           "9 9 +1.0e-05 +1.0e+00 0 +1.0 +2.0\n"
           "20 20 +1.0e-05 +1.0e+00 +1.0e+00 +1.0 +2.0\n")
    rt = coco_runtimes(dat)
    assert np.all(rt[TARGETS >= 500] == 1)
    assert np.all(rt[(TARGETS >= 3) & (TARGETS < 500)] == 4)
    assert np.all(rt[(TARGETS >= 1e-5) & (TARGETS < 3)] == 9)
    assert np.all(np.isinf(rt[TARGETS < 1e-5]))
    assert np.all(np.isinf(coco_runtimes("% header only\n")))


@settings(max_examples=40)
@given(st.lists(st.floats(-8, 3), min_size=1, max_size=30))
def test_log_runtimes_are_first_hits(log_precisions):
    precision = 10.0 ** np.asarray(log_precisions)
    evaluations = np.arange(1, len(precision) + 1) * 3
    dat = "% header\n" + "".join(f"{e} {e} {p:.12e} 0 0 0\n" for e, p in zip(evaluations, precision))
    rt = coco_runtimes(dat)
    for t, r in zip(TARGETS, rt):
        if np.isinf(r):
            assert not np.any(precision <= t * (1 - 1e-11))
        else:  # r is a first hit: reached at r, not before (up to a rounding of the target itself)
            at = list(evaluations).index(int(r))
            assert precision[at] <= t * (1 + 1e-11)
            assert np.all(precision[:at] > t * (1 - 1e-11))


def test_coco_command_runs_the_bundled_constrained_suite_and_cocopp_reads_it(tmp_path, capsys):
    pytest.importorskip("cocopp")
    out = tmp_path / "o"
    argv = ["coco", "--suite", "bbob-constrained", "--functions", "1,20", "--dims", "2", "--instances", "1,2",
            "--budget-multiplier", "100", "--workers", "1", "--no-cocopp", "--out", str(out)]
    assert main(argv) == 0, capsys.readouterr().err
    text = (out / "REPORT.md").read_text()
    assert "COCO bbob-constrained suite" in text and "(equal)" in text and "(one per FE)" in text
    assert "cmaes-epsilon: epsilon" in text and "![runtime ECDFs, d = 2](figures/ecdf-d02.png)" in text
    assert (out / "figures" / "ecdf-d02.png").stat().st_size > 0
    from cocopp.pproc import DataSetList

    labels = ["cmaes-feasibility", "cmaes-epsilon", "jade-feasibility", "jade-epsilon"]
    for label in labels:
        datasets = DataSetList(str(out / "coco" / label))
        assert sorted((ds.funcId, ds.dim) for ds in datasets) == [(1, 2), (20, 2)]
        for ds in datasets:
            assert sorted(ds.instancenumbers) == [1, 2] and ds.algId == label and ds.suite == ds.logger == "bbob-constrained"
            # cocopp counts f- and constraint evaluations: twice metaswarm's FEs
            assert np.all(ds.maxevals <= 2 * 100 * ds.dim) and np.all(ds.maxevals % 2 == 0)
    # what cocopp reads is what the report counted: the sphere's final precisions reach its first targets
    import json

    (sphere,) = [ds for ds in DataSetList(str(out / "coco" / "cmaes-feasibility")) if ds.funcId == 1]
    shares = json.loads((out / "summary.json").read_text())["solved_share"]["2"]["cmaes-feasibility"]
    assert np.all(sphere.finalfunvals < 1e2) and shares["sphere"] > 0


def test_coco_command_runs_any_algorithm_on_the_constrained_suite(tmp_path, capsys):
    out = tmp_path / "o"
    argv = ["coco", "pppio", "--suite", "bbob-constrained", "--functions", "9", "--dims", "2", "--instances", "1",
            "--budget-multiplier", "20", "--workers", "1", "--no-cocopp", "--out", str(out)]
    assert main(argv) == 0, capsys.readouterr().err
    text = (out / "REPORT.md").read_text()
    assert "algorithms pppio" in text and "pppio: feasibility" in text and "(equal)" in text
    assert (out / "coco" / "pppio" / "bbobexp_f9.info").read_text().startswith("suite = 'bbob-constrained'")


@pytest.mark.slow
def test_benchmark_sets_pycma_beside_metaswarm(tmp_path, capsys):
    pytest.importorskip("cma")
    bench = load_script("benchmarks/bench_coco_constrained.py")
    assert bench.main(["--out", str(tmp_path / "b"), "--dims", "2", "--functions", "1,14", "--instances", "1",
                       "--budget-multiplier", "50", "--algorithms", "cmaes-epsilon", "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "| 2 |" in printed and "pycma-al" in printed
    assert (tmp_path / "b" / "figures" / "ecdf-d02.png").stat().st_size > 0
    from cocopp.pproc import DataSetList

    for label in ("cmaes-epsilon", "pycma-al"):
        datasets = DataSetList(str(tmp_path / "b" / "coco" / label))
        assert sorted(ds.funcId for ds in datasets) == [1, 14]
        assert all(np.all(ds.maxevals <= 2 * 100) for ds in datasets)
