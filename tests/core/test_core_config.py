"""Run files and composed algorithms."""

import json

import pytest

from metaswarm import ConfigError
from metaswarm.tools.config import ComposedAlgorithmSpec, RunSpec, algorithm_spec, load_run_spec, parse_assignment

RUN_TOML = """
seed = 7

[problem]
name = "sphere"
dim = 4

[algorithm]
label = "walk"
population_size = 6
[[algorithm.phases]]
steps = ["uniform_sample", "evaluate"]

[termination]
evaluations = 100
"""


def test_toml_and_json_run_files_give_the_same_run(tmp_path):
    t = tmp_path / "run.toml"
    t.write_text(RUN_TOML)
    spec = load_run_spec(t)
    j = tmp_path / "run.json"
    j.write_text(json.dumps(spec.model_dump(mode="json")))
    again = load_run_spec(j)
    assert spec == again
    r1, r2 = spec.execute(), again.execute()
    assert r1 == r2 and r1.evaluations == 100 and r1.algorithm == "walk"
    assert r1.problem_params == {"dim": 4}


def test_inline_and_params_forms_are_equivalent():
    a = RunSpec.model_validate({"problem": {"name": "sphere", "dim": 3}, "algorithm": {"name": "random_search", "population_size": 4}})
    b = RunSpec.model_validate({"problem": {"name": "sphere", "params": {"dim": 3}}, "algorithm": {"name": "random_search", "params": {"population_size": 4}}})
    assert a == b


@pytest.mark.parametrize(
    "text, message",
    [
        ("[problem]\nname='sphere'\n[algorithm]\nname='random_search'\n[termination]\niterations=0", "iterations"),
        ("[problem]\nname='sphere'\n[algorithm]\nname='random_search'\n[termination]\nbudget=3", "budget"),
        ("[problem]\nname='sphere'", "algorithm"),
        ("[problem\nname='x'", "invalid TOML"),
        ("seed = -3\n[problem]\nname='sphere'\n[algorithm]\nname='random_search'", "seed"),
    ],
)
def test_bad_run_files_name_the_field(tmp_path, text, message):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_run_spec(f)


def test_bad_values_surface_when_built():
    spec = RunSpec.model_validate({"problem": {"name": "sphere", "dim": 0}, "algorithm": {"name": "random_search"}})
    with pytest.raises(ConfigError, match=r"problem 'sphere': dim = 0 is invalid"):
        spec.execute()
    spec = RunSpec.model_validate({"problem": {"name": "sphere"}, "algorithm": {"label": "x", "steps": ["no_such_op", "evaluate"]}})
    with pytest.raises(ConfigError, match="unknown operator 'no_such_op'; known operators: .*clip"):
        spec.execute()
    spec = RunSpec.model_validate({"problem": {"name": "sphere"}, "algorithm": {"label": "x", "steps": [{"operator": "clip", "strength": 2}, "evaluate"]}})
    with pytest.raises(ConfigError, match="unknown field 'strength'"):
        spec.execute()


def test_composed_phases_and_init():
    spec = algorithm_spec({
        "label": "two-phase", "population_size": 5, "planned_iterations": 8,
        "init": [{"operator": "uniform_init", "population_size": 5}, "evaluate"],
        "phases": [{"share": 0.5, "steps": ["uniform_sample", "evaluate"]}, {"steps": ["uniform_sample", "evaluate", "evaluate"]}],
    })
    assert isinstance(spec, ComposedAlgorithmSpec)
    opt = spec.build()
    from metaswarm.testing import ShiftedSphere

    r = opt.run(ShiftedSphere(2), None, seed=0)  # planned 8 iterations: 4 x 1 eval + 4 x 2 evals
    assert r.evaluations == 5 + 5 * 4 + 10 * 4
    with pytest.raises(ConfigError, match="not both"):
        algorithm_spec({"steps": ["evaluate"], "phases": [{"steps": ["evaluate"]}]})
    with pytest.raises(ConfigError, match="last phase"):
        algorithm_spec({"phases": [{"steps": ["evaluate"]}, {"steps": ["evaluate"]}]}).build()


@pytest.mark.parametrize("text, expected", [("dim=10", ("dim", 10)), ("r=0.5", ("r", 0.5)), ("b=clip", ("b", "clip")),
                                            ("s=[1, 2]", ("s", [1, 2])), ("flag=true", ("flag", True))])
def test_parse_assignment(text, expected):
    assert parse_assignment(text) == expected


def test_parse_assignment_rejects_missing_equals():
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        parse_assignment("dim10")
