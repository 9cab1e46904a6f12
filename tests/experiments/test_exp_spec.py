"""Experiment specs: parsing, sweeps, seeds, and clear errors for bad files (exit 2, one line)."""

import textwrap

import pytest

from metaswarm.cli.main import main
from metaswarm.base.errors import ConfigError
from metaswarm.experiments import load_experiment, plan, run_seed
from metaswarm.experiments.seeds import label_key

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


def test_section_parses_labels_params_and_composed_algorithms(tmp_path):
    spec = load_experiment(write(tmp_path, BASE + """
[[algorithms]]
label = "composed"
population_size = 5
steps = ["uniform_sample", "evaluate"]
"""))
    (section,) = spec.sections
    assert section.name == "exp" and section.runs == 2 and section.seed == 3
    assert [p.label for p in section.problems] == ["sphere(dim=3)"]
    assert [a.label for a in section.algorithms] == ["RS", "composed"]
    assert section.algorithms[0].spec.params == {"population_size": 10}
    assert section.algorithms[1].spec.population_size == 5
    tasks = plan(spec)
    assert len(tasks) == 4 and {t.run for t in tasks} == {0, 1}
    assert tasks[0].run_spec["termination"]["evaluations"] == 200


def test_seeds_depend_on_labels_not_on_position_or_other_cells(tmp_path):
    one = plan(load_experiment(write(tmp_path, BASE, "one.toml")))
    more = plan(load_experiment(write(tmp_path, BASE.replace('[[problems]]', '''[[problems]]
name = "ackley"
dim = 2
[[problems]]''', 1), "more.toml")))
    seeds_one = {(t.problem_label, t.algorithm_label, t.run): t.seed for t in one}
    seeds_more = {(t.problem_label, t.algorithm_label, t.run): t.seed for t in more}
    assert len(seeds_more) == 2 * len(seeds_one)
    for key, seed in seeds_one.items():
        assert seeds_more[key] == seed  # the added problem (listed first) changes nothing else
    assert len(set(seeds_more.values())) == len(seeds_more)
    # the derivation is fixed: SeedSequence(base, spawn_key=(h(problem), h(algorithm), run))
    import numpy as np

    ss = np.random.SeedSequence(3, spawn_key=(label_key("sphere(dim=3)"), label_key("RS"), 1))
    assert seeds_one[("sphere(dim=3)", "RS", 1)] == int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))
    assert run_seed(0, "a", "b", 0) == run_seed(0, "a", "b", 0) != run_seed(0, "a", "b", 1) != run_seed(1, "a", "b", 1)


def test_sweep_varies_one_parameter_at_a_time_around_a_shared_base(tmp_path):
    spec = load_experiment(write(tmp_path, BASE + """
[sweep]
"algorithm.population_size" = [5, 10, 20]
"problem.dim" = [2, 3]
"""))
    (section,) = spec.sections
    cells = section.cells()
    assert [(c.group, c.row) for c in cells] == [
        ("algorithm.population_size", "population_size=5"), ("algorithm.population_size", "population_size=10"),
        ("algorithm.population_size", "population_size=20"), ("problem.dim", "dim=2"), ("problem.dim", "dim=3"),
    ]
    base = [c for c in cells if c.problem.label == "sphere(dim=3)" and c.algorithm.label == "RS"]
    assert len(base) == 2  # the base cell belongs to both sweeps ...
    tasks = plan(spec)
    assert len(tasks) == 4 * 2  # ... and is run once: 5, 20 (algorithm), 2 (problem), base
    assert {t.algorithm_label for t in tasks} == {"RS", "RS population_size=5", "RS population_size=20"}
    assert {t.run_spec["problem"]["params"]["dim"] for t in tasks} == {2, 3}


def test_suite_parts_inherit_defaults(tmp_path):
    write(tmp_path, 'name = "first"\n' + BASE.replace("seed = 3\n", "").replace("runs = 2\n", ""), "a.toml")
    write(tmp_path, BASE.replace("seed = 3\n", "seed = 9\n"), "b.toml")
    spec = load_experiment(write(tmp_path, 'title = "suite"\nseed = 5\nruns = 4\nquick_runs = 1\nparts = ["a.toml", "b.toml"]\n', "s.toml"))
    assert [s.name for s in spec.sections] == ["first", "b"]
    assert [(s.seed, s.runs, s.quick_runs) for s in spec.sections] == [(5, 4, 1), (9, 2, 1)]
    assert len(plan(spec, quick=True)) == 2 and len(plan(spec)) == 6 and len(plan(spec, runs=3)) == 6


BAD = [
    (BASE + "colour = 1\n", "unknown field 'colour'"),
    (BASE.replace("runs = 2", "runs = 0"), "runs = 0 is invalid: must be a whole number >= 1"),
    (BASE.replace("seed = 3", "seed = -1"), "seed = -1 is invalid"),
    (BASE.replace('[[problems]]\nname = "sphere"\ndim = 3\n', ""), "missing required field 'problems'"),
    (BASE.replace('name = "sphere"', 'name = "spher"'), "problem 'spher(dim=3)': unknown problem 'spher' (did you mean 'sphere'?); known problems: ackley"),
    (BASE.replace("dim = 3", "dim = 0"), "dim = 0 is invalid"),
    (BASE.replace('name = "random_search"', 'name = "nope"'), "algorithm 'RS': unknown algorithm 'nope'"),
    (BASE.replace("population_size = 10", "population_size = -1"), "population_size = -1 is invalid"),
    (BASE.replace("evaluations = 200", "evaluations = 0"), "termination: evaluations = 0 is invalid"),
    (BASE + '[[algorithms]]\nname = "random_search"\nlabel = "RS"\n', "two algorithms have the label 'RS'"),
    (BASE + '[[algorithms]]\nlabel = "c"\nsteps = ["no_such_op", "evaluate"]\n', "unknown operator 'no_such_op'"),
    (BASE + '[reference.values."sphere(dim=3)"]\nRX = 1.0\n', "unknown algorithm label 'RX'"),
    (BASE + '[reference.values."sphere"]\nRS = 1.0\n', "unknown problem label 'sphere'"),
    (BASE + '[sweep]\n"algorithm.R" = [1, 2]\n', "set R in the base algorithm"),
    (BASE + '[sweep]\n"colour.R" = [1, 2]\n', "sweep key 'colour.R' is invalid"),
    (BASE + "[termination\n", "invalid TOML"),
    ('parts = ["x.toml"]\n' + BASE, "in a suite file (it has 'parts')"),
]


@pytest.mark.parametrize("text, message", BAD, ids=[m[:30] for _, m in BAD])
def test_bad_experiment_files_give_one_clear_line_and_exit_2(tmp_path, capsys, text, message):
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert main(["experiment", str(path), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert err.startswith("metaswarm: error: ") and err.count("\n") == 1 and "Traceback" not in err
    assert not (out / "records").exists()  # nothing ran


def test_missing_file_and_missing_part(tmp_path, capsys):
    assert main(["experiment", str(tmp_path / "nope.toml")]) == 2
    assert "nope.toml: no such file" in capsys.readouterr().err
    path = write(tmp_path, 'parts = ["missing.toml"]\n', "suite.toml")
    with pytest.raises(ConfigError, match="missing.toml: no such file"):
        load_experiment(path)


def test_unknown_bundled_experiment(capsys):
    assert main(["reproduce", "nope"]) == 2
    assert "unknown experiment 'nope'; known experiments: constraints, flight, paper" in capsys.readouterr().err


def test_the_documented_spec_and_the_bundled_paper_experiment_are_valid(tmp_path, registry):
    import re
    from pathlib import Path

    from metaswarm.experiments.runner import validate_buildable

    doc = (Path(__file__).resolve().parents[2] / "docs" / "experiments.md").read_text()
    example = re.findall(r"```toml\n(.*?)```", doc, re.S)[0]
    spec = load_experiment(write(tmp_path, example, "study.toml"))
    validate_buildable(spec, registry)
    assert [a.label for a in spec.sections[0].algorithms] == ["PSO", "de", "PSO+predator-prey"]
    assert len(plan(spec, quick=True)) == 1 * 3 * 5  # one problem (its cells share one cost, as [claim] needs)
    paper = load_experiment(registry.experiment("paper").path)
    validate_buildable(paper, registry)
    assert [s.name for s in paper.sections] == ["a-paper-style", "b-equal-budget", "c-parameters", "d-ablation",
                                                "e-readings-pppio", "e-readings-pio"]
    assert [s.runs for s in paper.sections] == [30, 30, 30, 30, 20, 20]  # the readings study: 20 runs per cell
    e1, e2 = paper.sections[4:]
    assert (e1.reports.baseline, e2.reports.baseline) == ("PPPIO", "PIO")
    # each variant changes exactly one parameter of the default (or selects the literal set)
    for section, base in ((e1, "PPPIO"), (e2, "PIO")):
        default = next(a for a in section.algorithms if a.label == base).spec.params
        for a in section.algorithms:
            if a.label.startswith(base + " "):
                assert set(a.spec.params) - set(default) and len(a.spec.params) == len(default) + 1, a.label
    # the Table 1 algorithms of the readings study are the very cells of part (a): run once, shared
    tasks = plan(paper, quick=True)
    in_a = {t.key for t in tasks if t.section == "a-paper-style"}
    in_e = {t.key for t in tasks if t.section.startswith("e-") and t.algorithm_label in ("PPPIO", "PIO", "PSO", "DE")}
    assert in_e and in_e <= in_a
    table1 = paper.sections[0].reference.values
    assert table1["case 1"] == {"PPPIO": 0.1411, "PIO": 0.2866, "PSO": 0.1670, "DE": 0.3933}
    assert table1["case 2"]["DE"] == 0.2995 and table1["case 3"]["PSO"] == 0.1267
    a = paper.sections[0]
    assert a.termination.iterations == 200 and {x.spec.params["population_size"] for x in a.algorithms} == {150}


def test_the_bundled_feasibility_experiment_varies_one_reading_of_the_paper_setting(registry, capsys):
    from metaswarm.experiments.runner import validate_buildable

    spec = load_experiment(registry.experiment("pppio-feasibility").path)
    validate_buildable(spec, registry)
    (section,) = spec.sections
    assert (section.runs, section.quick_runs, section.termination.iterations) == (100, 5, 200)
    assert [p.label for p in section.problems] == ["case 1", "case 2", "case 3"]
    default = next(a for a in section.algorithms if a.label == "PPPIO").spec.params
    assert default == {"population_size": 150}
    changed = {a.label: {k: v for k, v in a.spec.params.items() if k not in default}
               for a in section.algorithms if a.label != "PPPIO"}
    assert changed == {"PPPIO predator rho 0.01": {"rho": 0.01}, "PPPIO push decays": {"push_decay": True},
                       "PPPIO decay e^-R per step": {"decay": "step"}, "PPPIO omega as printed": {"omega": "printed"},
                       "PPPIO velocity zeroed at bounds": {"boundary_velocity": "zero"}}
    assert len(plan(spec, quick=True)) == 3 * 6 * 5 and len(plan(spec)) == 3 * 6 * 100
    # `reproduce --list` names it, every description starting in one column
    assert main(["reproduce", "--list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.startswith("pppio-feasibility ") for line in lines)
    assert len({line.index("[") for line in lines}) == 1


def test_a_sweep_over_a_composed_algorithm_keeps_the_base_cell_for_the_base_value(tmp_path):
    spec = load_experiment(write(tmp_path, """
title = "sweep"
seed = 3
runs = 1
[termination]
evaluations = 100
[[problems]]
name = "sphere"
dim = 2
[[algorithms]]
label = "composed"
population_size = 5
steps = ["uniform_sample", "evaluate"]
[sweep]
"algorithm.population_size" = [5, 8]
"""))
    cells = spec.sections[0].cells()
    assert [(c.group, c.row, c.algorithm.label) for c in cells] == [
        ("algorithm.population_size", "population_size=5", "composed"),
        ("algorithm.population_size", "population_size=8", "composed population_size=8"),
    ]
    assert cells[0].algorithm.spec.population_size == 5 and cells[1].algorithm.spec.population_size == 8


def _top(extra):
    return BASE.replace("[termination]", extra + "[termination]")


EXACT = [
    (_top("colour = 1\n"), "unknown field 'colour'; allowed: algorithms, claim, description, name, problems, "
                           "quick_runs, reference, reports, run, runs, seed, sweep, termination, title"),
    (_top("colour = 1\nshade = 2\n"), "unknown fields 'colour', 'shade'; allowed: algorithms, claim, description, "
                                      "name, problems, quick_runs, reference, reports, run, runs, seed, sweep, "
                                      "termination, title"),
    (_top("description = [1]\n"), "description = [1] is invalid: must be a string"),
    (_top("quick_runs = 0\n"), "quick_runs = 0 is invalid: must be a whole number >= 1"),
    (BASE.replace("runs = 2", "runs = 0"), "runs = 0 is invalid: must be a whole number >= 1"),
    (BASE + '[[problems]]\nname = "rastrigin"\nlabel = "sphere(dim=3)"\ndim = 3\n',
     "two problems have the label 'sphere(dim=3)'; give each a distinct 'label'"),
    (BASE + '[sweep]\n"algorithm.population_size" = [10, 10]\n', "sweep.algorithm.population_size lists a value twice"),
]


@pytest.mark.parametrize("text, message", EXACT, ids=[m[:30] for _, m in EXACT])
def test_errors_in_a_section_file_name_the_file_and_the_field(tmp_path, capsys, text, message):
    path = write(tmp_path, text)
    assert main(["experiment", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    assert capsys.readouterr().err == f"metaswarm: error: {path}: {message}\n"


def test_a_title_defaults_to_the_file_name_and_a_runs_of_1_is_allowed(tmp_path):
    (section,) = load_experiment(write(tmp_path, BASE.replace('title = "tiny"\n', "").replace("runs = 2", "runs = 1"),
                                       "named.toml")).sections
    assert (section.title, section.runs, section.description) == ("named", 1, "")


def test_sweep_labels_quote_strings_and_format_numbers(tmp_path):
    spec = load_experiment(write(tmp_path, BASE.replace('name = "random_search"', 'name = "pso"')
                                 .replace("population_size = 10", 'population_size = 10\nboundary = "clip"\nw = 0.5') + """
[sweep]
"algorithm.boundary" = ["clip", "reflect"]
"algorithm.w" = [0.5, 0.7298]
"""))
    rows = [c.row for c in spec.sections[0].cells()]
    assert rows == ["boundary='clip'", "boundary='reflect'", "w=0.5", "w=0.7298"]
