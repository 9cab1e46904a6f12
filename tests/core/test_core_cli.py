"""The metaswarm CLI: list, run, errors with exit code 2 and no traceback."""

import json
import subprocess
import sys

import pytest

from metaswarm.cli.main import main

RUN = ["run", "--problem", "sphere", "--problem-set", "dim=10", "--algorithm", "random_search", "--evaluations", "2000", "--seed", "1", "--json"]


def cli(*args):
    """Run the real console entry point in a subprocess: exit code, stdout, stderr."""
    p = subprocess.run([sys.executable, "-m", "metaswarm.cli.main", *args], capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def test_list_json_has_every_builtin_with_provider(capsys):
    assert main(["list", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    algorithms = {r["name"]: r for r in data["algorithms"]}
    problems = {r["name"] for r in data["problems"]}
    assert "random_search" in algorithms and algorithms["random_search"]["plugin"] == "standard"
    assert {"sphere", "ellipsoid", "rosenbrock", "rastrigin", "ackley", "griewank", "schwefel", "levy", "zakharov", "styblinski_tang"} <= problems
    assert all(r["description"] for kind in data.values() for r in kind)


def test_list_table(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "algorithms (" in out and "random_search" in out and "[benchmarks]" in out


@pytest.mark.slow
def test_run_json_budget_and_byte_identical_best_x():
    code, out1, err = cli(*RUN)
    assert code == 0, err
    data = json.loads(out1)
    for key in ("problem", "algorithm", "params", "seed", "best_cost", "best_x", "evaluations", "iterations", "stop_reason", "elapsed_s"):
        assert key in data
    assert data["evaluations"] <= 2000 and data["seed"] == 1 and data["problem"] == "sphere" and len(data["best_x"]) == 10
    code, out2, _ = cli(*RUN)
    assert json.dumps(json.loads(out2)["best_x"]) == json.dumps(data["best_x"])
    assert out2.count("\n") == 1 and "best_cost" in out2  # one JSON object, no progress bar when piped


def test_run_readable_output(capsys):
    assert main(RUN[:-1]) == 0
    out = capsys.readouterr().out
    assert "best cost" in out and "2000 evaluations" in out and "max_evaluations" in out


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "--problem", "spher", "--algorithm", "random_search"], "unknown problem 'spher' (did you mean 'sphere'?); known problems: ackley"),
        (["run", "--problem", "sphere", "--algorithm", "nope"], "unknown algorithm 'nope'; known algorithms:"),
        (["run", "--problem", "sphere", "--problem-set", "dim=0", "--algorithm", "random_search"], "dim = 0 is invalid"),
        (["run", "--problem", "sphere", "--algorithm", "random_search", "--set", "population_size=-2"], "population_size = -2"),
        (["run", "--problem", "sphere", "--algorithm", "random_search", "--set", "colour=red"], "unknown field 'colour'"),
        (["run", "--problem", "sphere", "--algorithm", "random_search", "--problem-set", "dim"], "KEY=VALUE"),
        (["run", "--config", "/no/such/file.toml"], "no such file"),
        (["run", "--problem", "sphere"], "--algorithm"),
        (["run", "--problem", "sphere", "--algorithm", "random_search", "--iterations", "0"], "must be >= 1"),
        (["run", "--problem", "sphere", "--algorithm", "random_search", "--seed", "x"], "not a whole number"),
        (["bogus"], "invalid choice"),
    ],
)
def test_bad_input_one_line_exit_2(args, message, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_unreadable_and_malformed_files_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["run", "--config", str(bad)]) == 2
    assert "invalid JSON" in capsys.readouterr().err
    binary = tmp_path / "bin.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    assert main(["run", "--config", str(binary)]) == 2
    assert "UTF-8" in capsys.readouterr().err
    assert main(["run", "--config", str(tmp_path)]) == 2
    assert "directory" in capsys.readouterr().err


def test_run_out_writes_json_and_plot_and_protects_earlier_results(tmp_path, capsys):
    out = tmp_path / "res"
    args = ["run", "--problem", "sphere", "--problem-set", "dim=3", "--algorithm", "random_search", "--iterations", "5", "--seed", "2", "--out", str(out)]
    assert main(args) == 0
    saved = json.loads((out / "result.json").read_text())
    assert saved["iterations"] == 5 and saved["seed"] == 2
    png = (out / "convergence.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    before = (out / "result.json").read_text()
    assert main(args[:-2] + ["--seed", "3", "--out", str(out)]) == 2
    assert "already holds result.json" in capsys.readouterr().err
    assert (out / "result.json").read_text() == before
    assert main(args + ["--overwrite"]) == 0
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(args[:-1] + [str(blocker)]) == 2


def test_run_config_file_with_overrides(tmp_path, capsys):
    f = tmp_path / "run.toml"
    f.write_text('seed = 4\n[problem]\nname = "sphere"\ndim = 2\n[algorithm]\nname = "random_search"\n[termination]\niterations = 3\n')
    assert main(["run", "--config", str(f), "--json"]) == 0
    a = json.loads(capsys.readouterr().out)
    assert a["iterations"] == 3 and a["seed"] == 4 and len(a["best_x"]) == 2
    assert main(["run", "--config", str(f), "--problem-set", "dim=5", "--evaluations", "120", "--seed", "9", "--json"]) == 0
    b = json.loads(capsys.readouterr().out)
    assert b["evaluations"] == 120 and b["seed"] == 9 and len(b["best_x"]) == 5 and b["stop_reason"] == "max_evaluations"


@pytest.mark.slow
def test_help_explains_commands():
    code, out, _ = cli("--help")
    assert code == 0 and "list" in out and "run" in out
    code, out, _ = cli("run", "--help")
    assert code == 0 and "--evaluations" in out and "never exceeded" in out


def test_the_readable_run_output_shows_what_the_json_has(capsys):
    import textwrap

    args = ["run", "--problem", "ucav-case1", "--algorithm", "pso", "--iterations", "2", "--set",
            "population_size=5", "--seed", "3"]
    assert main(args + ["--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["success"] is False and data["message"].startswith("Iteration budget reached")  # scipy's success
    assert main(args) == 0
    lines = capsys.readouterr().out.splitlines()
    shown = ", ".join(f"{v:.6g}" for v in data["best_x"][:8]) + ", …"
    assert lines[:3] == [f"pso on ucav-case1, seed 3", f"  best cost   {data['best_cost']:.10g}", f"  best x      [{shown}]"]
    assert lines[3].startswith(f"  spent       {data['evaluations']} evaluations, 2 iterations in ")
    assert lines[4] == "  stopped by  max_iterations"
    scalars = [f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in data["solution"].items()
               if isinstance(v, (int, float, bool))]
    block = lines[5:]
    assert block == textwrap.fill(", ".join(scalars), width=100, initial_indent="  solution    ",
                                  subsequent_indent=" " * 14).splitlines()
    assert len(block) > 1 and all(len(line) <= 100 for line in block)


def test_invalid_costs_are_counted_in_the_readable_output(tmp_path, capsys, monkeypatch):
    module = tmp_path / "nan_module.py"
    module.write_text("import numpy as np\n\ndef half_nan(X):\n    return np.where(X[:, 0] > 0, np.nan, 1.0)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert main(["run", "--problem", "nan_module:half_nan", "--problem-set", "bounds=[[-1,1],[-1,1]]",
                 "--problem-set", "vectorized=true", "--algorithm", "random_search", "--evaluations", "40",
                 "--seed", "1"]) == 0
    out = capsys.readouterr().out
    invalid = [line for line in out.splitlines() if line.startswith("  invalid     ")]
    assert len(invalid) == 1 and invalid[0].endswith(" NaN/inf costs (treated as worst)")
    assert 5 < int(invalid[0].split()[1]) < 35


def test_a_composed_algorithm_reports_its_parameters_without_its_label(tmp_path, capsys):
    f = tmp_path / "run.toml"
    f.write_text('seed = 4\n[problem]\nname = "sphere"\ndim = 2\n[algorithm]\nlabel = "mine"\npopulation_size = 6\n'
                 'steps = ["uniform_sample", "evaluate"]\n[termination]\niterations = 2\n')
    assert main(["run", "--config", str(f), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["algorithm"] == "mine" and data["params"]["population_size"] == 6 and "label" not in data["params"]
    assert [s["operator"] for s in data["params"]["phases"][0]["steps"]] == ["uniform_sample", "evaluate"]


def _parser():
    from metaswarm.cli.main import all_commands, build_parser
    from metaswarm.registry import get_registry

    return build_parser(all_commands(get_registry()))


def test_every_option_of_every_command_explains_itself():
    import argparse

    parser = _parser()
    assert parser.prog == "metaswarm"
    assert parser.description == "metaswarm: swarm and evolutionary optimisation from composable operators."
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert {"list", "run", "describe", "experiment", "reproduce"} <= set(sub.choices)
    for name, command in sub.choices.items():
        assert command.prog == f"metaswarm {name}" and command.description, name
        for action in command._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            assert action.help, f"{name} {action.option_strings or action.dest}: no help"
            if action.option_strings and action.nargs != 0:
                assert action.metavar, f"{name} {action.option_strings}: no metavar"


def test_run_options_and_their_defaults():
    import argparse

    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    run = {o: a for a in sub.choices["run"]._actions for o in a.option_strings}
    assert run["--checkpoint-every"].default == 10 and "(default: 10)" in run["--checkpoint-every"].help
    assert run["--checkpoint-every"].metavar == "K" and run["--iterations"].metavar == "N"
    assert run["--json"].default is False and run["--eval-workers"].metavar == "N"


def test_the_run_and_experiment_options_read_as_documented(capsys):
    import argparse

    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))

    def options(name):
        return {o: a for a in sub.choices[name]._actions for o in a.option_strings}

    run = options("run")
    assert run["--problem"].help.startswith("registered problem (see 'metaswarm list'), or your function as module:function")
    assert run["--algorithm"].help == "registered algorithm (see 'metaswarm list')"
    assert run["--seed"].help == "random seed (default: drawn at random and reported)" and run["--seed"].metavar == "S"
    assert run["--checkpoint"].help.startswith("save the run to FILE every --checkpoint-every iterations")
    assert run["--quiet"].help == "no progress report on stderr"
    for name in ("experiment", "reproduce"):
        opts = options(name)
        assert opts["--workers"].metavar == "N" and opts["--dask"].metavar == "ADDRESS|local", name
    assert "--full" in options("reproduce") and options("reproduce")["--full"].dest == "full"
    describe = {a.dest: a for a in sub.choices["describe"]._actions}
    assert describe["name"].metavar == "NAME"
    assert main(["run"]) == 2
    assert capsys.readouterr().err == "metaswarm: error: run: give --problem NAME (or --config FILE)\n"


def test_run_writes_its_checkpoint_and_resumes_from_it(tmp_path, capsys):
    ckpt = tmp_path / "run.ckpt"
    args = ["run", "--problem", "sphere", "--problem-set", "dim=2", "--algorithm", "pso", "--iterations", "6",
            "--seed", "2", "--checkpoint", str(ckpt), "--checkpoint-every", "2", "--json"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert ckpt.exists()
    from metaswarm.core.checkpoint import Checkpoint

    assert Checkpoint.load(ckpt).iteration == 4  # every 2 iterations, the last one before the end
    assert main(args) == 0  # resumed from iteration 4: the same result as the run in one go
    assert json.loads(capsys.readouterr().out)["best_x"] == first["best_x"]
