"""Constraint handling in experiment files: a field of an algorithm (and its sweep), carried into
every run's spec and record, checked before any run."""

import textwrap

import pytest

from metaswarm.base.errors import ConfigError
from metaswarm.experiments import load_experiment, plan

BASE = """
title = "tiny"
seed = 3
runs = 2
[termination]
evaluations = 200
[[problems]]
name = "sphere"
dim = 3
[[algorithms]]
name = "random_search"
label = "RS"
population_size = 10
"""


def write(tmp_path, text, name="exp.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_an_algorithm_names_its_method_and_every_run_spec_carries_it(tmp_path):
    spec = load_experiment(write(tmp_path, BASE + 'constraint_handling = "epsilon"\nconstraint_params = { cp = 3.0 }\n'))
    (section,) = spec.sections
    assert section.algorithms[0].constraint_handling == "epsilon"
    tasks = plan(spec)
    assert {t.run_spec["constraint_handling"] for t in tasks} == {"epsilon"}
    assert {t.run_spec["constraint_params"]["cp"] for t in tasks} == {3.0}


def test_without_a_method_the_run_specs_are_as_before(tmp_path):
    tasks = plan(load_experiment(write(tmp_path, BASE)))
    assert all("constraint_handling" not in t.run_spec for t in tasks)


def test_the_method_is_sweepable_and_its_cells_are_labelled_by_it(tmp_path):
    spec = load_experiment(write(tmp_path, BASE + 'constraint_handling = "penalty"\n[sweep]\n'
                                 '"algorithm.constraint_handling" = ["penalty", "feasibility", "epsilon"]\n'))
    (section,) = spec.sections
    rows = [c.row for c in section.cells()]
    assert rows == ["constraint_handling='penalty'", "constraint_handling='feasibility'",
                    "constraint_handling='epsilon'"]
    tasks = plan(spec)
    assert sorted({t.run_spec["constraint_handling"] for t in tasks}) == ["epsilon", "feasibility", "penalty"]
    assert {t.algorithm_label for t in tasks} == {"RS", "RS constraint_handling='feasibility'",
                                                  "RS constraint_handling='epsilon'"}


@pytest.mark.parametrize("extra, message", [
    ('constraint_handling = "feasibilty"\n', "feasibility"),  # did-you-mean names the right one
    ('constraint_handling = "epsilon"\nconstraint_params = { cp = -1 }\n', "cp"),
    ('constraint_params = { cp = 2.0 }\n', "constraint_params go with a constraint_handling name"),
    ('[sweep]\n"algorithm.constraint_handling" = ["penalty"]\n', "set constraint_handling in the base algorithm"),
])
def test_a_bad_method_is_refused_when_the_file_is_read(tmp_path, extra, message):
    with pytest.raises(ConfigError, match=message):
        load_experiment(write(tmp_path, BASE + extra))


def test_an_unconstrained_problem_gives_the_same_results_under_every_method(tmp_path):
    """Each cell's run spec, run with one seed: the method changes nothing on an unconstrained problem."""
    from metaswarm.tools.config import RunSpec

    spec = load_experiment(write(tmp_path, BASE + 'constraint_handling = "penalty"\n[sweep]\n'
                                 '"algorithm.constraint_handling" = ["penalty", "feasibility", "stochastic_ranking"]\n'))
    results = {}
    for task in plan(spec):
        if task.run == 0:
            run = RunSpec.model_validate({**task.run_spec, "seed": 7}).execute()
            results[task.run_spec["constraint_handling"]] = (run.best_cost, run.best_x.tolist())
    assert set(results) == {"penalty", "feasibility", "stochastic_ranking"}
    assert len(set(map(str, results.values()))) == 1
