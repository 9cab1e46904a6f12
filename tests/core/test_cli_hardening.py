"""The command line applies the hardening of issue 24 before any work: ``--allow-module`` (the
trust model of docs/experiments.md), the environment check, and the size of every command's work
(:mod:`metaswarm.tools.sizing`), each refusal one line with exit code 2."""

import json
import signal
from contextlib import contextmanager

import pytest

from metaswarm.cli.main import main

RUN = ('[problem]\nname = "{name}"\n{params}\n[algorithm]\nname = "random_search"\npopulation_size = 4\n'
       '[termination]\niterations = 2\n')
EXPERIMENT = ('runs = 2\nseed = 1\n[[problems]]\nname = "{name}"\n{params}\n[[algorithms]]\nname = "random_search"\n'
              'population_size = 4\n[termination]\niterations = 2\n')


class Hung(BaseException):
    """Not an Exception, so that no containment of user code (callbacks, plugins) can swallow it."""


@contextmanager
def deadline(seconds: float):
    """Fail instead of hanging: a command refused before its work returns well within ``seconds``."""
    def expire(signum, frame):
        raise Hung(f"no answer within {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def refused(argv, capsys, seconds=30.0) -> str:
    """The one line a refused command prints on stderr (exit code 2, no traceback)."""
    with deadline(seconds):
        code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, captured
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    return lines[0]


# ------------------------------------------------------------------------------------- --allow-module
@pytest.mark.parametrize("command", ["run", "experiment", "reproduce"])
def test_help_states_the_trust_model_of_allow_module(command, capsys):
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--allow-module NAME" in text
    assert ("a run or experiment file is data, and names only registered plugins and modules in its own folder "
            "unless a module is allowed here or in METASWARM_ALLOW_MODULES") in text


@pytest.mark.parametrize("kind", ["run", "experiment"])
def test_a_file_naming_library_functions_is_refused_even_beside_an_allowed_module(tmp_path, capsys, monkeypatch,
                                                                                 kind):
    monkeypatch.delenv("METASWARM_ALLOW_MODULES", raising=False)
    canary = tmp_path / "canary"
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "keep.txt").write_text("keep")
    template = RUN if kind == "run" else EXPERIMENT
    for name, params in [("os:system", f'command = "touch {canary}"'), ("shutil:rmtree", f'path = "{victim}"'),
                         ("subprocess:check_call", f'args = ["touch", "{canary}"]')]:
        spec = tmp_path / f"{kind}.toml"
        spec.write_text(template.format(name=name, params=params))
        head = ["run", "--config", str(spec), "--quiet"] if kind == "run" else \
            ["experiment", str(spec), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]
        line = refused(head + ["--allow-module", "numpy"], capsys)  # allowing another module allows not this one
        assert f"module '{name.split(':')[0]}' is a standard-library module and not allowed" in line
    assert not canary.exists() and (victim / "keep.txt").read_text() == "keep"
    assert not (tmp_path / "out").exists()


def test_an_allowed_module_must_be_a_module_name(tmp_path, capsys):
    spec = tmp_path / "run.toml"
    spec.write_text(RUN.format(name="sphere", params=""))
    line = refused(["run", "--config", str(spec), "--allow-module", "os;rm -rf", "--quiet"], capsys)
    assert "--allow-module: 'os;rm -rf' is not a module name" in line


@pytest.mark.parametrize("kind", ["run", "experiment"])
def test_a_module_elsewhere_is_used_only_with_allow_module(tmp_path, capsys, monkeypatch, kind):
    monkeypatch.delenv("METASWARM_ALLOW_MODULES", raising=False)
    library, study = tmp_path / "library", tmp_path / "study"
    library.mkdir()
    study.mkdir()
    module = f"elsewhere_bowl_{kind}"
    (library / f"{module}.py").write_text("import numpy as np\n\ndef cost(X):\n    return np.sum((X - 1) ** 2, axis=1)\n")
    monkeypatch.syspath_prepend(str(library))
    params = ('' if kind == "run" else 'label = "bowl"\n') + 'bounds = [[-2, 2], [-2, 2]]\nvectorized = true'
    spec = study / f"{kind}.toml"
    spec.write_text((RUN if kind == "run" else EXPERIMENT).format(name=f"{module}:cost", params=params))
    head = ["run", "--config", str(spec), "--json", "--quiet", "--seed", "1"] if kind == "run" else \
        ["experiment", str(spec), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]
    line = refused(head, capsys)
    assert f"module '{module}' is not in" in line and f"--allow-module {module}" in line
    with deadline(120):
        assert main(head + ["--allow-module", module]) == 0
    out = capsys.readouterr().out
    if kind == "run":
        result = json.loads(out)
        assert result["problem"] == f"{module}:cost" and result["evaluations"] == 12
    else:
        assert "bowl" in (tmp_path / "out" / "REPORT.md").read_text()


def test_a_module_beside_the_experiment_file_needs_no_allowance(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("METASWARM_ALLOW_MODULES", raising=False)
    (tmp_path / "beside_bowl_cli.py").write_text("def cost(x):\n    return float((x ** 2).sum())\n")
    spec = tmp_path / "exp.toml"
    spec.write_text(EXPERIMENT.format(name="beside_bowl_cli:cost", params='label = "beside"\nbounds = [[-1, 1]]'))
    with deadline(120):
        assert main(["experiment", str(spec), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]) == 0
    assert "beside" in (tmp_path / "out" / "REPORT.md").read_text()


def test_the_resume_line_of_an_experiment_repeats_its_allowed_modules():
    import argparse

    from metaswarm.experiments.command import _command_line

    args = argparse.Namespace(out="o", runs=None, workers=None, dask=None, resume=False, allow_module=["mymodel"])
    assert _command_line("experiment", "e.toml", args, []) == "metaswarm experiment e.toml --out o --allow-module mymodel"


# ------------------------------------------------------------------------------------- the environment
@pytest.mark.parametrize("variable, value, words", [
    ("METASWARM_MAX_RUNS", "lots", "environment variable METASWARM_MAX_RUNS='lots' is invalid: must be a whole number"),
    ("METASWARM_MAX_MEMORY_MB", "-5", "environment variable METASWARM_MAX_MEMORY_MB=-5 is invalid: must be >= 1"),
    ("METASWARM_MAX_INPUT_MB", "1e3", "environment variable METASWARM_MAX_INPUT_MB='1e3' is invalid"),
    ("METASWARM_PROGRESS_SECONDS", "inf", "environment variable METASWARM_PROGRESS_SECONDS='inf' is invalid"),
    ("METASWARM_PROGRESS_SECONDS", "later", "environment variable METASWARM_PROGRESS_SECONDS='later' is invalid"),
    ("METASWARM_ALLOW_MODULES", "ok, ../evil", "environment variable METASWARM_ALLOW_MODULES: '../evil' is not a module"),
    ("METASWARM_DISABLE_PLUGINS", "pso, no_such_plugin",
     "environment variable METASWARM_DISABLE_PLUGINS names 'no_such_plugin', which is no installed plugin; installed: "),
    ("METASWARM_MAX_MEMORY", "100", "environment variable METASWARM_MAX_MEMORY is not one metaswarm reads"),
])
@pytest.mark.parametrize("argv", [["list"], ["run", "--problem", "sphere", "--algorithm", "random_search",
                                             "--iterations", "2", "--quiet"], ["describe", "pso"]])
def test_every_command_refuses_a_bad_environment_first(variable, value, words, argv, capsys, monkeypatch):
    monkeypatch.setenv(variable, value)
    line = refused(argv, capsys)
    assert line.startswith(f"metaswarm: error: {words}")
    assert capsys.readouterr().out == ""


def test_a_valid_environment_changes_nothing(capsys, monkeypatch):
    monkeypatch.setenv("METASWARM_DISABLE_PLUGINS", "pso")
    monkeypatch.setenv("METASWARM_PROGRESS_SECONDS", "0.5")
    monkeypatch.setenv("METASWARM_MAX_RUNS", "10")
    argv = ["run", "--problem", "sphere", "--algorithm", "random_search", "--iterations", "2", "--quiet", "--json",
            "--seed", "3", "--set", "population_size=5"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["evaluations"] == 15


# ------------------------------------------------------------------------------------- sizes of run, experiment
@pytest.mark.parametrize("options, words", [
    (["--iterations", "1000000000000"], "--iterations 1,000,000,000,000: the convergence history of the run "
                                        "(1,000,000,000,000 iterations) needs about"),
    (["--evaluations", "1000000000000"], "--evaluations 1,000,000,000,000: the convergence history of the run "
                                         "(250,000,000,000 iterations) needs about"),
    (["--iterations", "2", "--eval-workers", "100000000"], "--eval-workers 100,000,000: the run would do"),
    (["--iterations", "2", "--set", "population_size=1000000000000"], "population_size = 1,000,000,000,000"),
])
def test_run_is_sized_before_it_starts(options, words, capsys, tmp_path):
    out = tmp_path / "out"
    line = refused(["run", "--problem", "sphere", "--algorithm", "random_search", "--set", "population_size=4",
                    "--quiet", "--out", str(out), *options], capsys)
    assert words in line and ("METASWARM_MAX_MEMORY_MB" in line or "METASWARM_MAX_RUNS" in line)
    assert not out.exists()


def test_the_run_history_limit_follows_metaswarm_max_memory_mb(capsys, monkeypatch):
    argv = ["run", "--problem", "sphere", "--algorithm", "random_search", "--set", "population_size=4", "--quiet",
            "--iterations", "20000"]
    monkeypatch.setenv("METASWARM_MAX_MEMORY_MB", "1")
    assert "over the limit of 1 MB; reduce it, or set METASWARM_MAX_MEMORY_MB to allow more" in refused(argv, capsys)
    monkeypatch.setenv("METASWARM_MAX_MEMORY_MB", "64")
    assert main(argv + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["iterations"] == 20000


@pytest.mark.parametrize("command", ["experiment", "reproduce"])
def test_experiment_and_reproduce_are_sized_after_loading(command, tmp_path, capsys, monkeypatch):
    spec = tmp_path / "exp.toml"
    spec.write_text(EXPERIMENT.format(name="sphere", params="dim = 2"))
    target = [str(spec)] if command == "experiment" else []
    out = tmp_path / "out"
    line = refused([command, *target, "--out", str(out), "--runs", "1000000000000", "--quiet"], capsys)
    assert "plans " in line and "runs, over the limit of 1,000,000; lower runs, or set METASWARM_MAX_RUNS" in line
    line = refused([command, *target, "--out", str(out), "--workers", "1000000000", "--quiet"], capsys)
    assert "--workers 1,000,000,000: the experiment would do" in line
    monkeypatch.setenv("METASWARM_MAX_RUNS", "3")
    if command == "experiment":  # 1 cell x 2 runs fits; --runs 4 does not
        assert "plans 4 runs, over the limit of 3" in refused([command, *target, "--out", str(out), "--runs", "4",
                                                               "--quiet"], capsys)
    assert not out.exists()


# ------------------------------------------------------------------------------------- found by the hostile options
def test_an_echoed_control_character_cannot_break_or_forge_the_error_line(capsys):
    line = refused(["run", "--problem", "bad\x1e\nmetaswarm ok", "--algorithm", "random_search", "--iterations", "2"],
                   capsys)
    assert "unknown problem 'bad\\x1e\\nmetaswarm ok'" in line


def test_a_nul_character_in_an_argument_is_refused_before_any_path_is_opened(capsys):
    line = refused(["run", "--config", "a\x00b.toml"], capsys)
    assert line == "metaswarm: error: argument 3 ('a\\x00b.toml') contains a NUL character"


def test_a_path_the_operating_system_refuses_is_one_line(capsys):
    line = refused(["fly", "--problem", "ucav-case1", "--algorithm", "de", "--truth", "t" * 5000], capsys)
    assert line.startswith("metaswarm: error: ttttt") and line.endswith("File name too long")


def test_a_nul_character_in_a_path_inside_a_file_is_one_line(tmp_path, capsys):
    spec = tmp_path / "run.toml"
    spec.write_text('[problem]\nname = "ucav"\nscenario = "a\\u0000b.toml"\n[algorithm]\nname = "de"\n'
                    '[termination]\niterations = 2\n')
    line = refused(["run", "--config", str(spec), "--quiet"], capsys)
    assert line == (f"metaswarm: error: {spec}: problem.scenario holds a NUL character (\\x00), which no name or path "
                    f"may hold")


def test_a_planned_length_too_long_to_record_is_refused_at_once(capsys, tmp_path):
    """Without a budget a run lasts its algorithm's planned length: that is sized too, in a run and in each
    cell of an experiment."""
    words = "planned_iterations 1,000,000,000,000: the convergence history of "
    line = refused(["run", "--problem", "sphere", "--algorithm", "pso", "--set", "planned_iterations=1000000000000",
                    "--quiet"], capsys, seconds=10)
    assert words + "the run (its planned length)" in line and "METASWARM_MAX_MEMORY_MB" in line
    spec = tmp_path / "e.toml"
    spec.write_text('name = "t"\nruns = 1\n[[problems]]\nname = "sphere"\n[[algorithms]]\nname = "pso"\n'
                    'planned_iterations = 1000000000000\n')
    out = tmp_path / "out"
    line = refused(["experiment", str(spec), "--out", str(out)], capsys, seconds=10)
    assert words + "a run of 'pso' on 'sphere' (its planned length)" in line
    assert not out.exists()
