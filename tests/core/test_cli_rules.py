"""One command line: the same --set, --out/--overwrite, --seed and --quiet on every command that
runs something, did-you-mean for commands, options and choices, and Ctrl-C that says what was
reached, what was kept and how to continue (exit code 130)."""

import argparse
import io
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from metaswarm.cli.main import all_commands, build_parser, main
from metaswarm.registry import get_registry
from metaswarm.tools.cliargs import (
    EXIT_INTERRUPTED, Interrupted, InterruptSummary, SuggestingArgumentParser, add_out_options, add_seed_option,
    add_set_option, check_out_dir, command_line, on_interrupt, print_interrupt, resolve_seed, seed_note,
)

ROOT = Path(__file__).resolve().parents[2]


def options(command: str) -> dict[str, argparse.Action]:
    parser = build_parser(all_commands(get_registry()))
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {o: a for a in sub.choices[command]._actions for o in a.option_strings}


@pytest.mark.parametrize("command", ["run", "experiment", "reproduce", "coco"])
def test_every_running_command_has_the_same_out_overwrite_and_quiet(command):
    opts = options(command)
    assert opts["--out"].metavar == "DIR" and opts["--overwrite"].dest == "overwrite"
    assert opts["--overwrite"].help == "allow --out to replace the files of an earlier run (refused without it)"
    assert opts["--quiet"].help == "no progress report on stderr"


@pytest.mark.parametrize("command", ["run", "coco"])
def test_hyperparameters_take_set_on_every_command_that_names_an_algorithm(command):
    opts = options(command)
    assert opts["--set"].dest == "algorithm_set" and opts["--set"].metavar == "K=V"
    assert opts["--seed"].metavar == "S" and "--algorithm-set" not in opts


def test_the_shared_helpers_build_the_documented_options():
    parser = SuggestingArgumentParser(prog="fly")
    add_set_option(parser)
    add_out_options(parser, default="flight/")
    add_seed_option(parser)
    args = parser.parse_args(["--set", "population_size=20", "--set", "readings=literal", "--out", "o", "--seed", "4"])
    assert args.algorithm_set == ["population_size=20", "readings=literal"] and args.out == Path("o")
    assert args.overwrite is False and args.seed == 4
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["--seed", "-1"])
    assert exc.value.code == 2


def test_did_you_mean_for_a_command_an_option_and_a_choice(capsys):
    assert main(["rn"]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        "metaswarm: error: argument COMMAND: invalid choice: 'rn' (choose from 'list', 'run', 'describe', 'experiment', "
        "'reproduce', 'coco', 'evaluate', 'fly'); did you mean 'run'?")
    assert main(["run", "--problem", "sphere", "--algorithm", "pso", "--itertions", "5"]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        "metaswarm run: error: unrecognized arguments: --itertions 5; did you mean --iterations?")
    assert main(["experiment", "x.toml", "--resum"]) == 2
    assert capsys.readouterr().err.splitlines()[-1].endswith("unrecognized arguments: --resum; did you mean --resume?")
    parser = SuggestingArgumentParser(prog="p")
    parser.add_argument("--mode", choices=["auto", "bar", "lines"])
    with pytest.raises(SystemExit):
        parser.parse_args(["--mode", "line"])
    assert "invalid choice: 'line' (choose from 'auto', 'bar', 'lines'); did you mean 'lines'?" in capsys.readouterr().err
    assert main(["zzzzzz"]) == 2
    assert "did you mean" not in capsys.readouterr().err  # nothing close: no guess


def test_abbreviated_options_are_refused(capsys):
    assert main(["run", "--problem", "sphere", "--algorithm", "pso", "--iter", "5"]) == 2
    assert "unrecognized arguments: --iter 5; did you mean --iterations?" in capsys.readouterr().err


def test_a_seed_not_given_is_drawn_reported_and_repeats_the_run(capsys):
    base = ["run", "--problem", "sphere", "--problem-set", "dim=3", "--algorithm", "pso", "--iterations", "5", "--quiet"]
    assert main(base) == 0
    first = capsys.readouterr().out
    seed = int(re.search(r"seed (\d+) \(drawn; --seed \1 repeats it\)", first).group(1))
    assert main([*base, "--seed", str(seed)]) == 0
    again = capsys.readouterr().out
    assert again.splitlines()[0].endswith(f"seed {seed}")  # given: no note
    assert again.splitlines()[1:3] == first.splitlines()[1:3]  # best cost and best x (not the time spent)
    seeds = {resolve_seed(None)[0] for _ in range(20)}
    assert len(seeds) > 1 and all(0 <= s < 2**31 for s in seeds)
    assert resolve_seed(7) == (7, False) and seed_note(7, False) == "seed 7"
    assert seed_note(9, True) == "seed 9 (drawn; --seed 9 repeats it)"


def test_run_out_refuses_an_earlier_result_unless_overwrite(tmp_path, capsys):
    base = ["run", "--problem", "sphere", "--problem-set", "dim=2", "--algorithm", "pso", "--iterations", "3",
            "--seed", "1", "--quiet", "--out", str(tmp_path)]
    assert main(base) == 0
    capsys.readouterr()
    assert main(base) == 2
    assert capsys.readouterr().err == (f"metaswarm: error: --out {tmp_path}: already holds result.json from an earlier "
                                       f"run; choose another directory or pass --overwrite\n")
    assert main([*base, "--overwrite"]) == 0


def test_run_overwrite_removes_what_the_earlier_run_wrote_and_this_one_does_not(tmp_path, capsys):
    out = tmp_path / "o"
    ucav = ["run", "--problem", "ucav-case1", "--algorithm", "random_search", "--evaluations", "100", "--seed", "1",
            "--quiet", "--out", str(out), "--json"]
    assert main(ucav) == 0
    first = json.loads(capsys.readouterr().out)
    assert {"path.json", "plan.png", "convergence.png"} <= set(first["out_files"])
    (out / "notes.txt").write_text("mine")                    # not the run's: kept
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    record = json.loads((out / "result.json").read_text())
    record["out_files"] += ["../outside.txt", str(outside)]  # a listing that points out of --out: ignored
    (out / "result.json").write_text(json.dumps(record))
    sphere = ["run", "--problem", "sphere", "--problem-set", "dim=2", "--algorithm", "pso", "--iterations", "3",
              "--seed", "1", "--quiet", "--out", str(out), "--overwrite", "--json"]
    assert main(sphere) == 0
    second = json.loads(capsys.readouterr().out)
    assert sorted(p.name for p in out.iterdir() if p.name != ".metaswarm.lock") == sorted(
        second["out_files"] + ["notes.txt"])
    assert outside.read_text() == "keep" and "path.json" not in second["out_files"]
    assert json.loads((out / "result.json").read_text())["out_files"] == second["out_files"]


EXPERIMENT = """
title = "rules"
seed = 3
runs = 2
[termination]
evaluations = 200
[[problems]]
name = "sphere"
dim = 2
[[algorithms]]
name = "random_search"
population_size = 10
"""


def test_experiment_out_keeps_or_discards_earlier_records_only_when_told(tmp_path, capsys):
    spec = tmp_path / "rules.toml"
    spec.write_text(EXPERIMENT)
    out = tmp_path / "out"
    base = ["experiment", str(spec), "--out", str(out), "--workers", "1", "--quiet"]
    assert main(base) == 0
    records = sorted(p.name for p in (out / "records").rglob("run-*.json"))
    assert len(records) == 2
    capsys.readouterr()
    assert main(base) == 2
    assert "already holds run records; pass --resume" in capsys.readouterr().err
    assert main([*base, "--overwrite", "--resume"]) == 2
    assert "--overwrite discards the records that --resume keeps" in capsys.readouterr().err
    stale = next((out / "records").rglob("run-*.json"))
    stale.write_text("{}")  # would be redone by --resume; --overwrite starts afresh
    assert main([*base, "--overwrite"]) == 0
    assert "2 executed" in capsys.readouterr().out
    assert sorted(p.name for p in (out / "records").rglob("run-*.json")) == records


def test_overwrite_deletes_nothing_before_the_checks_and_the_lock(tmp_path, capsys):
    """``--overwrite`` discards an earlier experiment's records, figures and report only once the
    new experiment has been checked and the output directory's lock is held: a spec that cannot
    run, or another process on the same ``--out``, leaves the earlier results as they were."""
    from metaswarm.base.io import out_dir_lock

    spec = tmp_path / "rules.toml"
    spec.write_text(EXPERIMENT)
    out = tmp_path / "out"
    base = ["--out", str(out), "--workers", "1", "--quiet"]
    assert main(["experiment", str(spec), *base]) == 0
    (out / "figures").mkdir(exist_ok=True)
    (out / "figures" / "old.png").write_bytes(b"x")
    before = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and p.name != ".metaswarm.lock")
    assert any(name.startswith("records") for name in before) and "REPORT.md" in before
    capsys.readouterr()
    broken = tmp_path / "broken.toml"
    broken.write_text(EXPERIMENT.replace('name = "random_search"', 'name = "no_such_algorithm"'))
    assert main(["experiment", str(broken), *base, "--overwrite"]) == 2
    assert "no_such_algorithm" in capsys.readouterr().err
    with out_dir_lock(out):                      # another metaswarm process on this --out
        assert main(["experiment", str(spec), *base, "--overwrite"]) == 2
    assert "in use by another metaswarm process" in capsys.readouterr().err
    after = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file() and p.name != ".metaswarm.lock")
    assert after == before
    assert main(["experiment", str(spec), *base, "--overwrite"]) == 0
    assert not (out / "figures" / "old.png").exists() and (out / "REPORT.md").is_file()


def test_coco_set_applies_to_the_named_algorithms_only():
    from metaswarm import ConfigError
    from metaswarm_coco.command import suite_from_args

    parser = build_parser(all_commands(get_registry()))
    suite = suite_from_args(parser.parse_args(["coco", "cmaes", "pso", "--set", "population_size=12"]))
    assert [(label, spec.params) for label, spec in suite.algorithms] == [
        ("cmaes", {"population_size": 12}), ("pso", {"population_size": 12})]
    assert suite_from_args(parser.parse_args(["coco", "pso"])).algorithms[0][1].params == {}
    with pytest.raises(ConfigError, match="--set applies to the algorithms named on the command line"):
        suite_from_args(parser.parse_args(["coco", "--suite", "bbob-paper", "--set", "population_size=12"]))


def test_interrupt_summary_lines_and_exit_code():
    summary = InterruptSummary("iteration 12, best cost so far 0.5", ["checkpoint c.ckpt (iteration 10)"],
                               "metaswarm run --checkpoint c.ckpt")
    stream = io.StringIO()
    with pytest.raises(Interrupted) as exc:
        with on_interrupt(lambda: summary):
            raise KeyboardInterrupt
    assert print_interrupt(exc.value, stream=stream) == EXIT_INTERRUPTED == 130
    assert stream.getvalue() == ("metaswarm: interrupted: iteration 12, best cost so far 0.5\n"
                                 "  kept: checkpoint c.ckpt (iteration 10)\n"
                                 "  to continue: metaswarm run --checkpoint c.ckpt\n")
    plain = io.StringIO()
    assert print_interrupt(KeyboardInterrupt(), stream=plain) == 130 and plain.getvalue() == "metaswarm: interrupted\n"
    nothing = InterruptSummary("runs", [], None, "no run had finished: nothing to resume").lines()
    assert nothing == ["interrupted: runs", "kept: nothing", "no run had finished: nothing to resume"]
    assert command_line(["run", "--out", "a b"], add=["--resume"]) == "metaswarm run --out 'a b' --resume"
    assert command_line(["run", "--resume"], add=["--resume"]) == "metaswarm run --resume"


def _default_ctrl_c():
    """In the child before it starts: Ctrl-C's default action, even where the suite itself runs with
    SIGINT ignored (a background job of a shell without job control), which Python would inherit."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt(cmd, cwd, ready):
    """Start ``metaswarm CMD`` in ``cwd``, wait until ``ready(stderr so far)``, press Ctrl-C;
    returns (exit code, stdout, stderr). The process is killed if it outlives the test."""
    env = dict(os.environ, METASWARM_PROGRESS_SECONDS="3600", MPLBACKEND="Agg")
    err_path = Path(cwd) / f"stderr-{time.monotonic_ns()}.txt"
    with err_path.open("w") as err_file:
        proc = subprocess.Popen([sys.executable, "-m", "metaswarm", *cmd], cwd=cwd, stdout=subprocess.PIPE,
                                stderr=err_file, text=True, env=env, preexec_fn=_default_ctrl_c)
        try:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and proc.poll() is None and not ready(err_path.read_text()):
                time.sleep(0.05)
            assert proc.poll() is None, err_path.read_text()[-2000:]
            time.sleep(0.3)
            proc.send_signal(signal.SIGINT)
            out, _ = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    return proc.returncode, out, err_path.read_text()


def _readme_block(marker: str) -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```console\n(\$ metaswarm run --problem rastrigin.*?)```", text, re.S).group(1)
    assert marker in block
    return block.splitlines()


def _pattern(line: str) -> str:
    parts = re.split(r"(\d+(?:\.\d+)?(?:e[-+]?\d+)?)", line)
    return "^" + "".join(r"[0-9.e+-]+" if i % 2 else re.escape(p) for i, p in enumerate(parts)) + "$"


@pytest.mark.slow
def test_ctrl_c_on_run_prints_the_best_the_checkpoint_and_the_command_that_resumes(tmp_path):
    readme = _readme_block("^C")
    cmd = readme[0].removeprefix("$ metaswarm ").split()
    code, out, err = _interrupt(cmd, tmp_path, lambda err: (tmp_path / "r.ckpt").exists())
    assert code == 130 and out == ""
    lines = err.splitlines()
    expected = readme[2:]  # after the command and the ^C
    assert len(lines) == len(expected), err
    for line, shown in zip(lines, expected):
        assert re.match(_pattern(shown), line), (line, shown)
    seed = re.search(r"--seed (\d+)$", lines[-1]).group(1)
    assert f"(seed {seed})" in lines[0]
    resume = lines[-1].split("to continue: ", 1)[1]
    assert resume.startswith("metaswarm run ") and "--checkpoint r.ckpt" in resume
    saved = int(re.search(r"kept: checkpoint r\.ckpt \(iteration (\d+),", lines[1]).group(1))
    # the command it gives continues from the checkpoint
    code, _, err = _interrupt(resume.split()[1:], tmp_path, lambda err: "resuming from" in err)
    assert code == 130
    first, interrupted = err.splitlines()[0], err.splitlines()[1]
    assert re.fullmatch(r"resuming from r\.ckpt \(iteration (\d+), \d+ evaluations\)", first)
    assert int(re.search(r"\(iteration (\d+)", first).group(1)) >= saved
    assert re.match(r"metaswarm: interrupted: iteration (\d+), ", interrupted)


@pytest.mark.slow
def test_ctrl_c_on_run_without_a_checkpoint_says_how_to_keep_one(tmp_path):
    cmd = ["run", "--problem", "rastrigin", "--algorithm", "pso", "--iterations", "100000000", "--seed", "5",
           "--verbose"]
    code, out, err = _interrupt(cmd, tmp_path, lambda err: "iteration " in err)
    assert code == 130
    tail = [line for line in err.splitlines() if not line.startswith("iteration ")]
    assert re.fullmatch(r"metaswarm: interrupted: iteration \d+, \d+ evaluations, best cost so far \S+ \(seed 5\)",
                        tail[0]), err[-500:]
    assert tail[1:] == ["  kept: nothing",
                        "  nothing to resume from: add --checkpoint FILE to be able to continue a run"]


@pytest.mark.slow
def test_ctrl_c_on_an_experiment_names_the_records_and_the_resume_command(tmp_path):
    spec = tmp_path / "long.toml"
    spec.write_text(EXPERIMENT.replace("runs = 2", "runs = 400").replace("evaluations = 200", "evaluations = 20000"))
    out = tmp_path / "out"
    records = out / "records"
    code, _, err = _interrupt(["experiment", str(spec), "--out", str(out), "--workers", "1", "--quiet"], tmp_path,
                              lambda err: records.exists() and len(list(records.rglob("run-*.json"))) >= 2)
    assert code == 130
    lines = err.splitlines()[-3:]
    assert lines[0] == "metaswarm: interrupted: rules"
    assert re.fullmatch(rf"  kept: \d+ run records in {re.escape(str(records))}", lines[1])
    assert lines[2] == f"  to continue: metaswarm experiment {spec} --out {out} --workers 1 --resume"


def test_the_readme_did_you_mean_is_what_the_command_prints(capsys):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```console\n\$ metaswarm (run --problem sphere --algorithm pso --itertions 5)\n(.*?)\n```", text, re.S)
    assert main(block.group(1).split()) == 2
    assert capsys.readouterr().err.splitlines()[-1] == block.group(2)
