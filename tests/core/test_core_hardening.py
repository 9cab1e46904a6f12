"""Adversarial input to `metaswarm run` and the plugin loader: one clear line and exit 2, no hang,
no silent acceptance, no partial file; broken plugins contained."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

import metaswarm.registry.manager as registry_module
from metaswarm import hookimpl
from metaswarm.cli.main import main
from metaswarm.base.io import write_text_atomic
from metaswarm.registry.manager import PluginLoadWarning, Registry

RUN = ["run", "--problem", "sphere", "--problem-set", "dim=2", "--algorithm", "random_search", "--iterations", "2",
       "--seed", "1"]
UCAV = ["run", "--problem", "ucav", "--algorithm", "random_search", "--iterations", "1"]


def fails(capsys, argv, *messages, usage=False):
    """``main(argv)`` exits 2 with one short line holding every message, and no traceback
    (``usage``: argparse's usage lines come first)."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    if usage:
        assert err.startswith("usage:")
        err = err.splitlines(keepends=True)[-1]
    assert err.count("\n") == 1 and "Traceback" not in err and len(err) < 1200, err
    for message in messages:
        assert message in err, err
    return err


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text) if isinstance(text, str) else text)
    return str(path)


# ----------------------------------------------------------------------------------- tracebacks
@pytest.mark.parametrize("suffix, text", [
    (".json", '{"a": ' * 5000 + "1" + "}" * 5000),
    (".toml", "a = " + "[" * 5000 + "]" * 5000),
    (".json", '{"problem": ' + "[" * 100 + "]" * 100 + "}"),  # deep, but not deep enough to crash a parser
])
def test_deeply_nested_files_are_refused(tmp_path, capsys, suffix, text):
    fails(capsys, ["run", "--config", write(tmp_path, "deep" + suffix, text)], "nested", "64 levels")


def test_deeply_nested_scenario_and_path_files_are_refused(tmp_path, capsys):
    deep = write(tmp_path, "deep.json", '{"x": ' + "[" * 3000 + "]" * 3000 + "}")
    fails(capsys, UCAV + ["--problem-set", f"scenario={deep}"], "deep.json", "nested")
    fails(capsys, ["evaluate", "--problem", "ucav-case1", "--path", deep], "deep.json", "nested")


def test_a_scalar_where_a_table_belongs(tmp_path, capsys):
    cfg = write(tmp_path, "run.toml", """
        [problem]
        name = "sphere"
        [algorithm]
        name = "pso"
        params = 5
    """)
    fails(capsys, ["run", "--config", cfg], "run.toml: algorithm: params must be a table", "not int 5")


def test_null_for_a_number_in_a_run_file(tmp_path, capsys):
    cfg = write(tmp_path, "run.json", json.dumps({"problem": {"name": "sphere"}, "algorithm": "pso", "seed": None,
                                                   "termination": {"iterations": None}}))
    # null means "not given" for these optional fields: a normal run
    assert main(["run", "--config", cfg, "--json"]) == 0
    capsys.readouterr()
    cfg = write(tmp_path, "bad.json", json.dumps({"problem": {"name": "sphere", "dim": None}, "algorithm": {"name": "pso"}}))
    fails(capsys, ["run", "--config", cfg, "--iterations", "1"], "dim = None is invalid")


def test_memory_bombs_are_refused_with_the_estimate_and_the_limit(tmp_path, capsys, monkeypatch):
    err = fails(capsys, RUN + ["--set", "population_size=1e9"], "population_size = 1,000,000,000",
                "needs about", "METASWARM_MAX_MEMORY_MB")
    assert "GB" in err
    monkeypatch.setenv("METASWARM_MAX_MEMORY_MB", "1")  # the limit is the user's to change
    fails(capsys, RUN + ["--set", "population_size=2000", "--problem-set", "dim=100"], "over the limit of 1 MB")
    monkeypatch.delenv("METASWARM_MAX_MEMORY_MB")
    scenario = (registry_module.get_registry().problem("ucav").examples[0]["scenario"])
    text = open(scenario).read().replace("grid_step = 1.0", "grid_step = 1e-9")
    assert "grid_step = 1e-9" in text
    fails(capsys, UCAV + ["--problem-set", f"scenario={write(tmp_path, 's.toml', text)}"],
          "terrain grid at grid_step = 1e-09", "needs about", "METASWARM_MAX_MEMORY_MB")


def test_endless_input_files_are_refused(tmp_path, capsys, monkeypatch):
    fails(capsys, ["run", "--config", "/dev/zero"], "/dev/zero: larger than the 64 MB limit", "METASWARM_MAX_INPUT_MB")
    monkeypatch.setenv("METASWARM_MAX_INPUT_MB", "1")
    big = write(tmp_path, "big.json", '{"problem": "sphere", "x": "' + "a" * 2_000_000 + '"}')
    fails(capsys, ["run", "--config", big], "big.json: larger than the 1 MB limit")
    monkeypatch.setenv("METASWARM_MAX_INPUT_MB", "lots")
    fails(capsys, ["run", "--config", big], "METASWARM_MAX_INPUT_MB='lots' is invalid")


def test_out_names_too_long_or_in_the_way(tmp_path, capsys):
    fails(capsys, RUN + ["--out", str(tmp_path / ("x" * 300))], "cannot write there", "File name too long")
    (tmp_path / "d" / "result.json").mkdir(parents=True)
    fails(capsys, RUN + ["--out", str(tmp_path / "d")], "result.json is a directory")
    (tmp_path / "e" / "convergence.png").mkdir(parents=True)
    fails(capsys, RUN + ["--out", str(tmp_path / "e")], "convergence.png: cannot write (Is a directory)")
    assert (tmp_path / "e" / "result.json").is_file()  # written before, kept
    assert not [p for p in (tmp_path / "e").iterdir() if p.name.endswith(".tmp")]


@pytest.mark.slow
def test_a_file_size_limit_leaves_no_partial_file(tmp_path):
    out = tmp_path / "out"
    code = ("import resource, sys; resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000)); "
            "from metaswarm.cli.main import main; sys.exit(main(sys.argv[1:]))")
    proc = subprocess.run([sys.executable, "-c", code, *RUN, "--out", str(out)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "convergence.png: cannot write (File too large)" in proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["result.json"]  # no truncated PNG, no temporary file
    json.loads((out / "result.json").read_text())


# ------------------------------------------------------------------------------ silently wrong
@pytest.mark.parametrize("argv, message", [
    (["--problem-set", "shift=NaN"], "command line: shift = nan is invalid: numbers must be finite"),
    (["--problem-set", "shift=nan"], "problem 'sphere': shift = nan is invalid: numbers must be finite"),
    (["--problem-set", "shift=[1, Infinity]"], "command line: shift.1 = inf is invalid"),
    (["--set", "population_size=true"], "population_size = True is invalid: must be a number, not true/false"),
    (["--problem-set", "shift=[true, 0]"], "must be numbers, not true/false"),
    (["--target", "nan"], "target = nan is invalid"),
])
def test_silently_wrong_values_are_refused(capsys, argv, message):
    fails(capsys, RUN + argv, message)


def test_an_empty_out_is_refused(capsys):
    fails(capsys, RUN + ["--out", ""], "argument --out: must not be empty", usage=True)


def test_nan_in_a_file_is_refused_not_saved_as_null(tmp_path, capsys):
    cfg = write(tmp_path, "run.toml", """
        [problem]
        name = "sphere"
        dim = 2
        shift = nan
        [algorithm]
        name = "pso"
    """)
    fails(capsys, ["run", "--config", cfg], "run.toml: problem.shift = nan is invalid: numbers must be finite")
    cfg = write(tmp_path, "run.json", '{"problem": {"name": "sphere"}, "algorithm": "pso", "termination": {"target": -Infinity}}')
    fails(capsys, ["run", "--config", cfg], "termination.target = -inf is invalid")


def test_a_huge_value_is_not_echoed_back(capsys):
    err = fails(capsys, RUN + ["--set", "population_size=" + "9" * 100_000 + "x"], "population_size", "characters)")
    assert len(err) < 600


# ------------------------------------------------------------------------------ hangs
def test_a_pipeline_that_never_evaluates_is_refused(tmp_path, capsys):
    cfg = write(tmp_path, "noeval.toml", """
        [problem]
        name = "sphere"
        [algorithm]
        label = "no-eval"
        steps = ["uniform_sample"]
        [termination]
        evaluations = 1000
    """)
    fails(capsys, ["run", "--config", cfg], "phase 1 has no evaluation step", "'evaluate'")


# ------------------------------------------------------------------------------ faults
def test_figures_never_follow_a_planted_symlink(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (out / "convergence.png").symlink_to(victim)
    assert main(RUN + ["--out", str(out)]) == 0
    assert victim.read_text() == "precious"
    assert not (out / "convergence.png").is_symlink()
    assert (out / "convergence.png").read_bytes()[:4] == b"\x89PNG"


def test_atomic_write_failure_names_the_file_and_leaves_nothing(tmp_path):
    from metaswarm.base.errors import OutputError

    (tmp_path / "taken").mkdir()
    with pytest.raises(OutputError, match=r"taken: cannot write \(Is a directory\); nothing was left there"):
        write_text_atomic(tmp_path / "taken", "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


class FakeEntryPoint:
    def __init__(self, name, load):
        self.name, self.value, self._load, self.dist = name, f"fake_{name}", load, None

    def load(self):
        return self._load()


def plugin(*operator_names):
    from metaswarm import Operator

    class Mod:
        pass

    ops = []
    for name in operator_names:
        ops.append(type(f"Op_{name}", (Operator,), {"name": name, "step": lambda self, s, c: {}}))
    Mod.metaswarm_operators = staticmethod(hookimpl(lambda: ops))
    return Mod


def raise_(exc):
    def load():
        raise exc
    return load


@pytest.mark.parametrize("exc", [SystemExit(3), KeyboardInterrupt(), RuntimeError("boom")])
def test_a_plugin_that_exits_or_interrupts_at_import_is_contained(monkeypatch, exc):
    eps = [FakeEntryPoint("rude", raise_(exc)), FakeEntryPoint("good", lambda: plugin("good_op"))]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    with pytest.warns(PluginLoadWarning, match=rf"plugin 'rude' \(fake_rude\) failed to load and is skipped: {type(exc).__name__}"):
        reg = Registry.from_entry_points()
    assert "good_op" in reg.operators


def test_a_duplicate_name_disables_only_the_two_plugins(monkeypatch):
    eps = [FakeEntryPoint("one", lambda: plugin("same", "mine")), FakeEntryPoint("two", lambda: plugin("same")),
           FakeEntryPoint("other", lambda: plugin("fine"))]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    with pytest.warns(PluginLoadWarning) as caught:
        reg = Registry.from_entry_points()
    text = " ".join(str(w.message) for w in caught)
    assert "plugin 'one' is disabled: it and plugin 'two' both register operator 'same'" in text
    assert "plugin 'two' is disabled" in text and "METASWARM_DISABLE_PLUGINS" in text
    assert set(reg.operators) == {"fine"} and reg.pm.get_plugin("one") is None
    monkeypatch.setenv("METASWARM_DISABLE_PLUGINS", "two")  # the way to choose
    reg = Registry.from_entry_points()
    assert set(reg.operators) == {"same", "mine", "fine"} and reg.operators["same"].provider == "one"


def test_every_name_a_plugin_shares_with_another_is_found(monkeypatch):
    # 'three' collides with 'one' on its first name and with 'two' on its second: all three go
    eps = [FakeEntryPoint("one", lambda: plugin("a")), FakeEntryPoint("two", lambda: plugin("b")),
           FakeEntryPoint("three", lambda: plugin("a", "b", "c")), FakeEntryPoint("other", lambda: plugin("d"))]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    with pytest.warns(PluginLoadWarning) as caught:
        reg = Registry.from_entry_points()
    text = " ".join(str(w.message) for w in caught)
    assert "plugin 'two' is disabled: it and plugin 'three' both register operator 'b'" in text
    assert set(reg.operators) == {"d"}


def test_a_command_whose_configure_raises_is_skipped(monkeypatch, capsys):
    from metaswarm.cli.main import build_parser
    from metaswarm.registry.entries import Command

    def configure(parser):
        raise ValueError("cannot configure")

    bad = Command("broken", "a broken command", configure, lambda args: 0)
    good = Command("fine", "a good command", lambda p: p.add_argument("--x"), lambda args: 7)
    with pytest.warns(PluginLoadWarning, match="command 'broken' failed in configure\\(\\) and is skipped: ValueError"):
        parser = build_parser([bad, good])
    args = parser.parse_args(["fine", "--x", "1"])
    assert args._command.run(args) == 7
    with pytest.raises(SystemExit):
        parser.parse_args(["broken"])


def test_true_and_false_are_refused_for_number_fields_of_every_shape():
    import typing

    from metaswarm.base.validation import bool_problem

    Positive = typing.Annotated[float, "gt 0"]
    for annotation in (int, float, float | None, typing.Optional[int], Positive, Positive | None):
        assert bool_problem(annotation, True) == "must be a number, not true/false", annotation
        assert bool_problem(annotation, 1.5) is None
    for annotation in (list[float], list[Positive], tuple[int, ...], list[float] | None):
        assert bool_problem(annotation, [1.0, False]) == "must be numbers, not true/false", annotation
        assert bool_problem(annotation, [1.0, 2.0]) is None
    for annotation in (bool, bool | None, int | bool, str, list[str], list[bool]):
        assert bool_problem(annotation, True) is None and bool_problem(annotation, [True]) is None, annotation


@pytest.mark.parametrize("value, message", [
    ("nan", "shift = nan is invalid: numbers must be finite"),
    (float("-inf"), "shift = -inf is invalid: numbers must be finite"),
    ([0.0, float("nan")], "shift.1 = nan is invalid: numbers must be finite"),
])
def test_a_non_finite_value_of_a_union_field_is_one_line_naming_the_field(value, message):
    """``shift: float | list[float] | None``: pydantic reports each member type; the message names the field once."""
    from metaswarm import ConfigError
    from metaswarm.registry import get_registry

    with pytest.raises(ConfigError) as info:
        get_registry().make_problem("sphere", shift=value)
    assert str(info.value) == f"problem 'sphere': {message}"


def test_a_nul_character_in_a_data_file_is_refused_where_it_is_read(tmp_path, capsys):
    """The reader of every data file names the key; nothing reaches the OS layer with a NUL in a path."""
    from metaswarm.cli.main import main

    spec = tmp_path / "nul.toml"
    spec.write_text('[problem]\nname = "ucav"\n[problem.params]\nscenario = "a\\u0000b"\n[algorithm]\nname = "de"\n')
    assert main(["run", "--config", str(spec)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"metaswarm: error: {spec}: problem.params.scenario holds a NUL character (\\x00), which no name "
                   f"or path may hold"]
