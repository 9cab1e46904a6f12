"""[reports] pairs and measure: margins and tests of chosen pairs, per problem and across problems."""

import json
import textwrap

import pytest
from scipy.stats import mannwhitneyu

from metaswarm.experiments import load_experiment, run_experiment
from metaswarm.experiments.store import Store

SPEC = """
title = "pairs"
seed = 5
runs = 6
[termination]
evaluations = 300
[reports]
convergence = false
solutions = false
pairs = [["RS", "PSO"]]
[[problems]]
name = "sphere"
dim = 3
[[problems]]
name = "rastrigin"
dim = 3
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 20
[[algorithms]]
name = "pso"
label = "PSO"
population_size = 20
"""


def _costs(out, problem, algorithm):
    return [float(json.loads(f.read_text())["result"]["best_cost"])
            for f in sorted((out / "records" / "pairs" / problem / algorithm).glob("run-*.json"))]


def test_pairs_per_problem_and_across_problems(tmp_path):
    spec = tmp_path / "pairs.toml"
    spec.write_text(textwrap.dedent(SPEC))
    out = tmp_path / "out"
    run_experiment(load_experiment(spec), out, workers=1, progress=False)
    summary = json.loads((out / "summary.json").read_text())["sections"][0]
    by_problem = {}
    for g in summary["groups"]:
        (pair,) = g["pairs"]
        p = g["name"].split("(")[0]
        rs, pso = _costs(out, f"{p}-dim-3", "RS"), _costs(out, f"{p}-dim-3", "PSO")
        assert pair["mean_a"] == pytest.approx(sum(rs) / 6) and pair["mean_b"] == pytest.approx(sum(pso) / 6)
        assert pair["margin_mean"] == pytest.approx(pair["mean_a"] - pair["mean_b"])
        assert pair["p"] == pytest.approx(mannwhitneyu(rs, pso, alternative="two-sided", method="exact").pvalue)
        by_problem[p] = (rs, pso)
    (across,) = summary["pairs_across"]
    rs = by_problem["sphere"][0] + by_problem["rastrigin"][0]
    pso = by_problem["sphere"][1] + by_problem["rastrigin"][1]
    assert across["p"] == pytest.approx(mannwhitneyu(rs, pso, alternative="two-sided", method="exact").pvalue)
    assert across["problems"] == 2 and 0 <= across["b_lower_in"] <= 2
    report = (out / "REPORT.md").read_text()
    assert "#### Pairs across problems (final cost" in report and "| RS | PSO |" in report


def test_a_missing_measure_is_a_one_line_error(tmp_path, capsys):
    from metaswarm.cli.main import main

    spec = tmp_path / "m.toml"
    spec.write_text(textwrap.dedent(SPEC).replace("[reports]\n", '[reports]\nmeasure = "no_such_metric"\n')
                    .replace("runs = 6", "runs = 1"))
    assert main(["experiment", str(spec), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "measure = 'no_such_metric'" in err and len(err.splitlines()) == 1
