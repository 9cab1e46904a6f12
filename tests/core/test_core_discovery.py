"""Discovery: describe NAME, list --json with parameters, 'did you mean', valid fields named."""

import json

import pytest

import metaswarm as ms
from metaswarm.cli.main import main
from metaswarm.tools.describe import describe, spec_items, type_name
from metaswarm.base.errors import ConfigError, UnknownNameError


def test_describe_algorithm_has_every_parameter_with_type_default_range_and_spec(capsys):
    assert main(["describe", "pppio", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["kind"] == "algorithm" and info["plugin"] == "pio"
    rows = {r["name"]: r for r in info["parameters"]}
    model = ms.get_registry().algorithm("pppio").params
    assert set(rows) == set(model.model_fields)
    assert rows["rho"] == {"name": "rho", "type": "float", "default": 0.05, "range": "> 0",
                           "description": model.model_fields["rho"].description, "spec": ["A14"]}
    assert rows["boundary"]["range"] == "one of 'random_reinit', 'clip', 'reflect'"
    assert rows["c"]["range"] == "> 0, < 1"
    assert {"A8", "A14", "A17"} <= set(info["spec"])


def test_describe_text_for_operator_and_problem(capsys):
    assert main(["describe", "predator_prey"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("operator predator_prey  [plugin predator-prey")
    assert "rho: float = 0.05  (> 0)" in out and "spec items: A10" in out
    assert main(["describe", "ucav-case1"]) == 0
    out = capsys.readouterr().out
    assert "problem ucav-case1" in out and "waypoints: int | None = None  (>= 1, <= 1000)" in out


def test_describe_unknown_name_suggests_the_closest(capsys):
    assert main(["describe", "psoo"]) == 2
    err = capsys.readouterr().err
    assert "unknown name 'psoo' (did you mean 'pso'" in err and err.count("\n") == 1


def test_list_json_includes_parameters(capsys):
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    pso = next(r for r in data["algorithms"] if r["name"] == "pso")
    assert {p["name"] for p in pso["parameters"]} == set(ms.get_registry().algorithm("pso").params.model_fields)
    assert all("parameters" in r and "spec" in r for kind in data.values() for r in kind)


def test_did_you_mean_for_names_and_fields():
    with pytest.raises(UnknownNameError, match=r"unknown algorithm 'ppio' \(did you mean 'pppio'"):
        ms.minimize("sphere", "ppio", iterations=1)
    with pytest.raises(ConfigError, match=r"unknown field 'populaton_size' \(did you mean 'population_size'\?\); "
                                          r"valid fields: readings, population_size, planned_iterations"):
        ms.minimize("sphere", "pso", iterations=1, populaton_size=3)
    with pytest.raises(ConfigError, match=r"operator 'predator_prey': unknown field 'roh' \(did you mean 'rho'\?\)"):
        ms.get_registry().make_operator("predator_prey", roh=1)
    with pytest.raises(UnknownNameError) as info:
        ms.minimize("sphere", "zzzzzz", iterations=1)
    assert "did you mean" not in str(info.value)


def test_helpers():
    assert spec_items("see A8, U12 and A8 again (Eq. 21)", "A14") == ["A8", "U12", "A14"]
    assert type_name(int | None) == "int | None" and type_name(list[float]) == "list[float]"
    assert [d["kind"] for d in describe(ms.get_registry(), "clip")] == ["operator"]


def test_unknown_field_in_a_run_file_lists_the_valid_ones(tmp_path, capsys):
    path = tmp_path / "run.toml"
    path.write_text('seed = 1\n[problem]\nname = "sphere"\n[algorithm]\nname = "pso"\n[termination]\niteration = 5\n')
    assert main(["run", "--config", str(path)]) == 2
    err = capsys.readouterr().err
    assert "unknown field 'termination.iteration' (did you mean 'iterations'" in err
    assert "valid fields: iterations, evaluations, target, stagnation, seconds" in err


def test_describe_marks_required_parameters(capsys):
    assert main(["describe", "ucav"]) == 0
    assert "    scenario: Path (required)" in capsys.readouterr().out


def test_did_you_mean_joins_several_close_names_with_or():
    from metaswarm.base.errors import did_you_mean

    assert did_you_mean("pioo", ["pio", "pppio", "pso"]) == " (did you mean 'pio' or 'pppio'?)"
    # at most three, the closest first (equally close: difflib's order)
    assert did_you_mean("ab", ["abc", "abd", "abe", "abf"]) == " (did you mean 'abf', 'abe' or 'abd'?)"
    assert did_you_mean("rho", ["rho"]) == " (did you mean 'rho'?)"


def test_the_describe_text_of_an_entry_line_by_line():
    from metaswarm.tools.describe import format_description

    info = {"kind": "operator", "name": "nudge", "plugin": "mine", "distribution": "metaswarm-mine 1.2",
            "description": "moves every point a little", "spec": ["A3", "A19"],
            "parameters": [
                {"name": "mode", "type": "str", "default": "up", "range": "one of 'up', 'down'", "description": "which way"},
                {"name": "scale", "type": "float", "default": 0.5, "range": "", "description": ""},
                {"name": "path", "type": "Path", "default": "(required)", "range": "", "description": "a file"},
            ]}
    assert format_description(info).splitlines() == [
        "operator nudge  [plugin mine, metaswarm-mine 1.2]",
        "  moves every point a little",
        "  spec items: A3, A19",
        "  parameters:",
        "    mode: str = 'up'  (one of 'up', 'down')",
        "        which way",
        "    scale: float = 0.5",
        "        -",
        "    path: Path (required)",
        "        a file",
    ]
    bare = dict(info, distribution=None, description="", spec=[], parameters=[])
    assert format_description(bare).splitlines() == ["operator nudge  [plugin mine]", "  parameters: none"]


def test_type_names_of_annotations():
    import typing

    assert [type_name(a) for a in (typing.Literal["a", "b"], typing.Literal[1], typing.List, typing.Optional[float],
                                   dict[str, list[int]], type(None), "MyType")] == [
        "str", "int", "List", "float | None", "dict[str, list[int]]", "None", "MyType"]
