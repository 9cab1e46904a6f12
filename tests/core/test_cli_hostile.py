"""Every option of every command, fed a hostile value, ends in exit code 2 with one line on
stderr, or in success: never a traceback, never a hang, and nothing written outside ``--out``.

The options are read from the parsers the command line builds (each subcommand's actions), so
a new option is held to this automatically; an option that takes a value must have a kind here
(size, path, assignment, name) or be listed in :data:`NOT_FED` with the reason. Each command is
called in-process (``main(argv)``) in an empty working folder, under a deadline.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import re
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from metaswarm.cli.main import all_commands, build_parser, main
from metaswarm.registry import get_registry
from metaswarm.tools.cliargs import nonnegative_int, positive_int
from tests.core.test_cli_hardening import deadline

#: Options that take a value but are not fed hostile values, with the reason.
NOT_FED = {
    "--dask": "a scheduler address: any value but 'local' connects to the network, which a unit test must not do",
    "--eval-dask": "a scheduler address: any value but 'local' connects to the network, which a unit test must not do",
}

NUMBERS = ["-1", "0", "-1000000000000", "1000000000000", "1" + "0" * 40, "nan", "inf", "-inf", "1e-300", "-0.0",
           "abc", "", " ", "1,5", "x" * 5000, "a\x00b"]
NAMES = ["abc", "", " ", "-1", "1000000000000", "nan", "x" * 5000, "a\x00b", "../../etc/passwd", "a b;rm -rf ."]
ASSIGNMENTS = ["abc", "=", "a=", "=1", "population_size=1000000000000", "population_size=-1", "population_size=nan",
               "population_size=abc", "dim=1000000000000", "dim=0", "check_every=1e-300", "budget=0",
               "scenario={directory}", "scenario={missing}", "k=" + "[" * 5000, "x" * 5000, "a\x00b=1"]
PATHS = ["{directory}", "{missing}", "{garbage}", "{empty}", "", "x" * 5000, "a\x00b", "1000000000000"]

SIZE_TYPES = {positive_int, nonnegative_int, float, int}
SIZE_METAVARS = {"N", "K", "S", "T", "B", "D", "F", "MS", "LIST"}

EXPERIMENT = ('runs = 1\nseed = 1\n[[problems]]\nname = "sphere"\ndim = 2\n[[algorithms]]\nname = "random_search"\n'
              'population_size = 4\n[termination]\niterations = 2\n')

#: A valid, fast command line for each command, as (dest, tokens) items; a fed option replaces its
#: own item (an appended one is added) and the items of options exclusive with it.
BASES = {
    "list": [],
    "describe": [("name", ["pso"])],
    "run": [("problem", ["--problem", "sphere"]), ("algorithm", ["--algorithm", "random_search"]),
            ("iterations", ["--iterations", "2"]), ("algorithm_set", ["--set", "population_size=4"]),
            ("seed", ["--seed", "1"]), ("quiet", ["--quiet"])],
    "experiment": [("file", ["{spec}"]), ("out", ["--out", "{out}"]), ("workers", ["--workers", "1"]),
                   ("quiet", ["--quiet"])],
    "reproduce": [("name", ["spso"]), ("out", ["--out", "{out}"]), ("workers", ["--workers", "1"]),
                  ("quiet", ["--quiet"])],
    "coco": [("algorithms", ["cmaes"]), ("dims", ["--dims", "2"]), ("functions", ["--functions", "1"]),
             ("instances", ["--instances", "1"]), ("budget_multiplier", ["--budget-multiplier", "10"]),
             ("out", ["--out", "{out}"]), ("workers", ["--workers", "1"]), ("no_cocopp", ["--no-cocopp"]),
             ("quiet", ["--quiet"])],
    "evaluate": [("problem", ["--problem", "ucav-case1"]), ("path", ["--path", "{path}"])],
    "fly": [("problem", ["--problem", "ucav-case3"]), ("algorithm", ["--algorithm", "de"]),
            ("algorithm_set", ["--set", "population_size=10"]), ("replan_every", ["--replan-every", "40"]),
            ("budget", ["--budget", "150"]), ("flight_set", ["--flight-set", "check_every=2", "--flight-set",
                                                             "measure_step=0.5", "--flight-set", "warm_up=false"]),
            ("frames", ["--frames", "4"]), ("no_video", ["--no-video"]), ("seed", ["--seed", "1"])],
}
#: Environments a command is fed in (reason): ``reproduce`` runs a bundled study, minutes long; with
#: one run allowed it is refused once it is sized, after every option has been read and checked.
ENVIRONMENTS = {"reproduce": {"METASWARM_MAX_RUNS": "1"}}


def _parsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser(all_commands(get_registry()))
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def kind_of(action: argparse.Action) -> str | None:
    """How a value-taking option is fed: ``size``, ``path``, ``assignment`` or ``name``."""
    metavar = str(action.metavar or action.dest.upper())
    if action.type in (Path,) or getattr(action.type, "__name__", "") == "out_dir_argument" or "FILE" in metavar \
            or "DIR" in metavar:
        return "path"
    if metavar == "K=V":
        return "assignment"
    if action.type in SIZE_TYPES or getattr(action.type, "__name__", "") == "positive_step" or metavar in SIZE_METAVARS:
        return "size"
    if "NAME" in metavar or "ALGORITHM" in metavar or action.choices is not None:
        return "name"
    return None


def fed_options() -> list[tuple[str, str, str]]:
    """``(command, option, kind)`` of every value-taking option (and positional) of every command."""
    fed = []
    for command, parser in _parsers().items():
        for action in parser._actions:
            if action.nargs == 0 or isinstance(action, argparse._HelpAction) or action.dest in ("_command", "_parser"):
                continue
            name = action.option_strings[0] if action.option_strings else action.dest
            if name in NOT_FED:
                continue
            fed.append((command, name, kind_of(action)))
    return fed


FED = fed_options()


def test_every_option_that_takes_a_value_has_a_kind_and_every_command_a_base():
    assert {command for command, _, _ in FED} <= set(BASES) and set(_parsers()) == set(BASES)
    assert [(c, o) for c, o, kind in FED if kind is None] == []
    assert {("run", "--iterations", "size"), ("run", "--config", "path"), ("experiment", "file", "path"),
            ("coco", "--instances", "size"), ("fly", "--frames", "size"), ("evaluate", "--sample-step", "size"),
            ("run", "--out", "path"), ("fly", "--flight-set", "assignment")} <= set(FED)


def one_error_line(err: str) -> bool:
    """One line of error, ``metaswarm[ COMMAND]: error: ...``, last; before it only argparse's usage block."""
    lines = err.strip().splitlines()
    errors = [i for i, line in enumerate(lines) if re.match(r"metaswarm( [a-z-]+)?: error: ", line)]
    usage = lines[:-1]
    return errors == [len(lines) - 1] and (not usage or usage[0].startswith("usage: ")
                                          and all(line.startswith(" ") for line in usage[1:]))


def _snapshot(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*")
            if p.is_file() and ".hypothesis" not in p.parts}


def _argv(command: str, option: str, value: str, files: dict[str, str]) -> tuple[list[str], list[str]]:
    """The command line with ``option`` set to ``value``, and the paths it may write (--out, --checkpoint)."""
    parser = _parsers()[command]
    action = next(a for a in parser._actions if (a.option_strings[:1] or [a.dest])[0] == option)
    exclusive = {a.dest for g in parser._mutually_exclusive_groups if action in g._group_actions
                 for a in g._group_actions}
    items = [(dest, [t.format(**files) for t in tokens]) for dest, tokens in BASES[command]
             if dest not in exclusive and (dest != action.dest or isinstance(action, argparse._AppendAction))]
    positionals = [tokens for dest, tokens in items if not tokens[0].startswith("-")]
    options = [tokens for dest, tokens in items if tokens[0].startswith("-")]
    if action.option_strings:
        options.append([f"{option}={value}"])
    else:
        positionals.insert(0, [value])
    argv = [command] + [t for tokens in positionals for t in tokens] + [t for tokens in options for t in tokens]
    writable = []
    for flag in ("--out", "--checkpoint"):
        for i, token in enumerate(argv):
            if token == flag and i + 1 < len(argv):
                writable.append(argv[i + 1])
            elif token.startswith(flag + "="):
                writable.append(token.split("=", 1)[1])
    return argv, writable


def _values(kind: str) -> st.SearchStrategy[str]:
    listed = {"size": NUMBERS, "path": PATHS, "assignment": ASSIGNMENTS, "name": NAMES}[kind]
    huge_or_negative = st.one_of(st.integers(max_value=0), st.integers(min_value=10**12))  # never a valid long job
    return st.one_of(st.sampled_from(listed), huge_or_negative.map(str),
                     st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=30))


@pytest.mark.slow  # a drawn --workers or --eval-workers of a few is valid, and runs on that many processes
@pytest.mark.parametrize("command, option, kind", FED, ids=[f"{c} {o}" for c, o, _ in FED])
@settings(max_examples=8, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_hostile_value_is_refused_in_one_line_or_run_safely(command, option, kind, data, monkeypatch):
    if command == "coco":
        pytest.importorskip("cocoex")
    value = data.draw(_values(kind), label="value")
    for name, setting in ENVIRONMENTS.get(command, {}).items():
        monkeypatch.setenv(name, setting)
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        cwd, directory = root / "cwd", root / "a-directory"
        cwd.mkdir()
        directory.mkdir()
        (directory / "inside.txt").write_text("kept")
        (root / "garbage.toml").write_bytes(b"\xff\xfe[[[ not toml \x00")
        (root / "empty.json").write_text("")
        (root / "spec.toml").write_text(EXPERIMENT)
        (root / "path.json").write_text(json.dumps({"waypoints": [[10, 16, 0], [30, 50, 3], [55, 100, 0]]}))
        files = {"directory": str(directory), "missing": str(root / "missing" / "deeper.toml"),
                 "garbage": str(root / "garbage.toml"), "empty": str(root / "empty.json"),
                 "spec": str(root / "spec.toml"), "path": str(root / "path.json"), "out": str(root / "out")}
        for placeholder, path in files.items():
            value = value.replace("{" + placeholder + "}", path)
        argv, writable = _argv(command, option, value, files)
        before = _snapshot(root)
        stdout, stderr = io.StringIO(), io.StringIO()
        here = os.getcwd()
        os.chdir(cwd)
        try:
            with deadline(90), contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
                code = main(argv)
        finally:
            os.chdir(here)
        out, err = stdout.getvalue(), stderr.getvalue()
        shown = f"{argv!r}: exit {code}\n{err[-2000:]}"
        assert "Traceback" not in out + err, shown
        assert code in (0, 2), shown
        if code == 2:
            assert one_error_line(err), shown
        allowed = [Path(p if os.path.isabs(p) else cwd / p) for p in writable]
        after = _snapshot(root)
        changed = {p for p in set(before) | set(after) if before.get(p) != after.get(p)}
        outside = [p for p in changed if not any(Path(p) == a or a in Path(p).parents for a in allowed)]
        assert outside == [], f"{shown}\nwritten outside --out: {outside}"
        assert (directory / "inside.txt").read_text() == "kept"
