"""Plugin discovery through entry points: duplicates, broken plugins, lookups."""

import types
import warnings
from pathlib import Path

import pytest

import metaswarm.registry.manager as registry_module
from metaswarm import (
    EVALUATE, AlgorithmEntry, Command, ConfigError, ExperimentEntry, Operator, Optimizer, Pipeline, PluginError,
    ProblemEntry, UnknownNameError, hookimpl,
)
from metaswarm.registry.manager import PluginLoadWarning, Registered, Registry


class Nudge(Operator):
    name = "nudge"
    description = "test operator"

    def step(self, state, ctx):
        return {"X": state.X}


def plugin_with(name="nudge"):
    mod = types.ModuleType(f"fake_{name}")

    class Op(Nudge):
        pass

    Op.name = name

    @hookimpl
    def metaswarm_operators():
        return [Op]

    mod.metaswarm_operators = metaswarm_operators
    return mod


def test_duplicate_name_names_both_providers():
    with pytest.raises(PluginError, match=r"operator 'nudge' is registered twice: by plugin 'first' and by plugin 'second'"):
        Registry.from_plugins([("first", plugin_with()), ("second", plugin_with())])


def test_unknown_name_lists_known_ones(registry):
    with pytest.raises(UnknownNameError) as exc:
        registry.make_problem("spherre")
    assert "known problems:" in str(exc.value) and "sphere" in str(exc.value)


class FakeEntryPoint:
    def __init__(self, name, target, dist=None):
        self.name, self.value, self._target, self.dist = name, f"fake_{name}", target, dist

    def load(self):
        if isinstance(self._target, Exception):
            raise self._target
        return self._target


def test_broken_plugin_warns_and_others_keep_working(monkeypatch):
    eps = [FakeEntryPoint("broken", ImportError("no module named nowhere")), FakeEntryPoint("good", plugin_with("good_op"))]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    with pytest.warns(PluginLoadWarning, match=r"plugin 'broken' \(fake_broken\) failed to load"):
        reg = Registry.from_entry_points()
    assert "good_op" in reg.operators
    assert reg.operators["good_op"].provider == "good"


def test_plugin_whose_hook_raises_warns_and_is_skipped():
    mod = types.ModuleType("bad_hook")

    @hookimpl
    def metaswarm_algorithms():
        raise RuntimeError("boom")

    mod.metaswarm_algorithms = metaswarm_algorithms
    with pytest.warns(PluginLoadWarning, match="plugin 'bad' failed in metaswarm_algorithms"):
        reg = Registry.from_plugins([("bad", mod), ("ok", plugin_with())])
    assert "nudge" in reg.operators and not reg.algorithms


def test_hook_returning_wrong_type_warns():
    mod = types.ModuleType("wrong")

    @hookimpl
    def metaswarm_operators():
        return ["not an operator"]

    mod.metaswarm_operators = metaswarm_operators
    with pytest.warns(PluginLoadWarning, match="not an Operator"):
        Registry.from_plugins([("wrong", mod)])


def test_builtins_come_through_entry_points_with_distribution(registry):
    listing = registry.listing()
    names = {r["name"]: r for r in listing["algorithms"] + listing["problems"] + listing["operators"]}
    assert names["random_search"]["plugin"] == "standard"
    assert names["sphere"]["plugin"] == "benchmarks"
    assert names["clip"]["distribution"].startswith("metaswarm ")


@pytest.mark.slow
def test_core_imports_no_plugin():
    import subprocess
    import sys

    code = "import sys, metaswarm, metaswarm.cli.main, metaswarm.testing; print(sorted(m for m in sys.modules if m.startswith('metaswarm_')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_algorithm_entry_validates_and_labels():
    from pydantic import BaseModel, Field

    class P(BaseModel):
        population_size: int = Field(5, ge=2)

    entry = AlgorithmEntry("tiny", lambda p: Optimizer(Pipeline(EVALUATE), population_size=p.population_size), P, "tiny")
    opt = entry.create(population_size=3)
    assert opt.name == "tiny" and opt.params == {"population_size": 3}
    with pytest.raises(ConfigError, match=r"algorithm 'tiny': population_size = 1 is invalid"):
        entry.create(population_size=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert entry.validate({}).population_size == 5


# ------------------------------------------------------------------------------ every table
def _algorithm(params):
    return Optimizer(Pipeline(EVALUATE), population_size=2)


def full_plugin(prefix=""):
    """A plugin with one entry of every kind, and both hooks with results."""
    mod = types.ModuleType(f"plugin{prefix}")
    calls = []

    class Op(Nudge):
        name = prefix + "nudge"

    mod.metaswarm_operators = hookimpl(lambda: [Op])
    mod.metaswarm_algorithms = hookimpl(lambda: [AlgorithmEntry(prefix + "alg", _algorithm, description="an algorithm")])
    mod.metaswarm_problems = hookimpl(lambda: [ProblemEntry(prefix + "prob", lambda p: None, description="a problem")])
    mod.metaswarm_commands = hookimpl(
        lambda: [Command(prefix + "cmd", "does a thing", lambda parser: None, lambda args: 0)]
    )
    mod.metaswarm_experiments = hookimpl(
        lambda: [ExperimentEntry(prefix + "exp", Path("exp.toml"), description="an experiment")]
    )

    @hookimpl
    def metaswarm_solution_metrics(problem, x):
        calls.append(("metrics", problem, x))
        return {"feasible": True}

    @hookimpl
    def metaswarm_solution_report(problem, solutions, out_dir):
        calls.append(("report", problem, solutions, out_dir))
        return [Path(out_dir) / "figure.png"]

    mod.metaswarm_solution_metrics = metaswarm_solution_metrics
    mod.metaswarm_solution_report = metaswarm_solution_report
    mod.calls = calls
    mod.Op = Op
    return mod


def test_every_kind_is_registered_with_its_provider_and_description():
    plugin = full_plugin()
    reg = Registry.from_plugins([("mine", plugin)])
    assert reg.operators == {"nudge": Registered("nudge", plugin.Op, "mine", "test operator")}
    assert reg.algorithms["alg"].provider == "mine" and reg.algorithms["alg"].description == "an algorithm"
    assert reg.problems["prob"].description == "a problem" and reg.problems["prob"].name == "prob"
    assert reg.commands["cmd"].description == "does a thing"  # a command's help stands in for a description
    assert reg.experiments["exp"].description == "an experiment"
    assert reg.operator_class("nudge") is plugin.Op and reg.make_operator("nudge") == plugin.Op()
    assert reg.algorithm("alg") is reg.algorithms["alg"].obj and reg.make_algorithm("alg").name == "alg"
    assert reg.problem("prob") is reg.problems["prob"].obj
    assert reg.command("cmd").name == "cmd" and reg.experiment("exp").path == Path("exp.toml")


@pytest.mark.parametrize(
    "lookup, kind",
    [("operator_class", "operator"), ("algorithm", "algorithm"), ("problem", "problem"), ("command", "command"),
     ("experiment", "experiment")],
)
def test_unknown_names_name_their_kind_and_the_known_ones(lookup, kind):
    reg = Registry.from_plugins([("mine", full_plugin())])
    with pytest.raises(UnknownNameError) as exc:
        getattr(reg, lookup)("missing")
    assert exc.value.kind == kind and exc.value.name == "missing" and len(exc.value.known) == 1
    assert str(exc.value).startswith(f"unknown {kind} 'missing'; known {kind}s: ")


def test_hooks_with_results_pass_their_arguments_and_collect():
    plugin = full_plugin()
    reg = Registry.from_plugins([("mine", plugin)])
    assert reg.solution_metrics("P", [1.0]) == {"feasible": True}
    assert reg.solution_report("P", {"a": [1.0]}, "out") == [Path("out") / "figure.png"]
    assert plugin.calls == [("metrics", "P", [1.0]), ("report", "P", {"a": [1.0]}, "out")]
    empty = Registry.from_plugins([])
    assert empty.solution_metrics("P", [1.0]) == {} and empty.solution_report("P", {}, "out") == []


def test_listing_is_sorted_plain_data_with_distributions():
    reg = Registry.from_plugins([("b", full_plugin("b_")), ("a", full_plugin("a_"))])
    reg.distributions["a"] = "metaswarm-a 1.0"
    listing = reg.listing()
    assert set(listing) == {"algorithms", "operators", "problems", "constraint_methods"}
    assert [r["name"] for r in listing["operators"]] == ["a_nudge", "b_nudge"]
    assert listing["algorithms"][0] == {
        "name": "a_alg", "plugin": "a", "distribution": "metaswarm-a 1.0", "description": "an algorithm",
    }
    assert listing["algorithms"][1]["distribution"] == ""
    assert Registry.from_plugins([]).distribution("a") is None


@pytest.mark.parametrize(
    "hook, wrong, message",
    [
        ("metaswarm_algorithms", "pso", "failed in metaswarm_algorithms\\(\\) and its algorithms are skipped: TypeError: expected AlgorithmEntry, got str"),
        ("metaswarm_problems", 3, "its problems are skipped: TypeError: expected ProblemEntry, got int"),
        ("metaswarm_commands", None, "its commands are skipped: TypeError: expected Command, got NoneType"),
        ("metaswarm_experiments", "x", "its experiments are skipped: TypeError: expected ExperimentEntry, got str"),
        ("metaswarm_operators", "x", "its operators are skipped: TypeError: 'x' is not an Operator subclass with a name"),
    ],
)
def test_a_hook_returning_the_wrong_type_is_skipped_and_the_next_plugin_still_counts(hook, wrong, message):
    bad = types.ModuleType("bad")
    setattr(bad, hook, hookimpl(lambda: [wrong]))
    with pytest.warns(PluginLoadWarning, match=f"metaswarm plugin 'bad' {message}" if "failed" in message else message):
        reg = Registry.from_plugins([("good", full_plugin()), ("bad", bad), ("later", full_plugin("later_"))])
    kind = message.split("its ")[1].split(" are")[0]
    table = getattr(reg, kind)
    assert set(table) == {n for n in table if not n.startswith("x")} and len(table) == 2


def test_an_operator_without_a_name_is_refused():
    class Nameless(Nudge):
        name = ""

    bad = types.ModuleType("bad")
    bad.metaswarm_operators = hookimpl(lambda: [Nameless])
    with pytest.warns(PluginLoadWarning, match="is not an Operator subclass with a name"):
        assert not Registry.from_plugins([("bad", bad)]).operators


class FakeDistribution:
    name, version = "metaswarm-fake", "2.5"


def test_entry_points_record_distributions_skip_repeats_and_add_extra_plugins(monkeypatch):
    eps = [
        FakeEntryPoint("first", full_plugin("first_"), FakeDistribution()),
        FakeEntryPoint("first", full_plugin("again_")),          # the same name again: skipped, no conflict
        FakeEntryPoint("second", full_plugin("second_")),        # no distribution
    ]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    reg = Registry.from_entry_points(extra_plugins=[("extra", full_plugin("extra_"))])
    assert sorted(reg.operators) == ["extra_nudge", "first_nudge", "second_nudge"]
    assert reg.operators["extra_nudge"].provider == "extra" and reg.operators["first_nudge"].provider == "first"
    assert reg.distribution("first") == "metaswarm-fake 2.5" and reg.distribution("second") is None
    assert reg.distributions == {"first": "metaswarm-fake 2.5"}


def test_a_blocked_entry_point_is_skipped(monkeypatch):
    eps = [FakeEntryPoint("blocked", full_plugin("blocked_")), FakeEntryPoint("kept", full_plugin("kept_"))]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    real = Registry.new_plugin_manager

    def blocking():
        pm = real()
        pm.set_blocked("blocked")
        return pm

    monkeypatch.setattr(Registry, "new_plugin_manager", staticmethod(blocking))
    reg = Registry.from_entry_points()
    assert sorted(reg.operators) == ["kept_nudge"]


def test_a_plugin_that_fails_to_load_is_named_with_its_error(monkeypatch):
    eps = [FakeEntryPoint("broken", ValueError("bad value")), FakeEntryPoint("good", full_plugin())]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    with pytest.warns(PluginLoadWarning, match=r"^metaswarm plugin 'broken' \(fake_broken\) failed to load and is skipped: ValueError: bad value$"):
        reg = Registry.from_entry_points()
    assert set(reg.operators) == {"nudge"}


def test_get_registry_is_cached_until_refreshed():
    a = registry_module.get_registry()
    assert registry_module.get_registry() is a
    b = registry_module.get_registry(refresh=True)
    assert b is not a and set(b.algorithms) == set(a.algorithms)


def test_the_core_commands_come_through_the_commands_hook_as_plugin_core(registry):
    from metaswarm.cli.main import all_commands

    core = {name for name, r in registry.commands.items() if r.provider == "core"}
    assert core == {"list", "run", "describe", "experiment", "reproduce"}
    names = [c.name for c in all_commands(registry)]
    assert names[:5] == ["list", "run", "describe", "experiment", "reproduce"]
    assert {"fly", "coco", "evaluate"} <= set(names[5:])


def test_a_plugin_command_named_like_a_core_one_disables_only_the_plugin(monkeypatch):
    import metaswarm.cli.builtin as builtin

    rogue = types.ModuleType("rogue")

    @hookimpl
    def metaswarm_commands():
        return [Command("run", "a rogue run", lambda p: None, lambda a: 0)]

    rogue.metaswarm_commands = metaswarm_commands
    eps = [FakeEntryPoint("core", builtin), FakeEntryPoint("rogue", rogue)]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    with pytest.warns(PluginLoadWarning, match="plugin 'rogue' is disabled: it and plugin 'core' both register command 'run'"):
        reg = Registry.from_entry_points()
    assert reg.commands["run"].provider == "core" and "rogue" in reg.disabled and "core" not in reg.disabled


def test_a_plugin_whose_required_plugin_is_not_loaded_is_disabled_with_a_warning(monkeypatch):
    needs = plugin_with("needs_op")
    needs.METASWARM_REQUIRES = ("base",)
    eps = [FakeEntryPoint("needs", needs), FakeEntryPoint("other", plugin_with("other_op"))]
    monkeypatch.setattr(registry_module, "_entry_points", lambda: eps)
    with pytest.warns(PluginLoadWarning, match="plugin 'needs' is disabled: it requires plugin\\(s\\) base, which are not loaded"):
        reg = Registry.from_entry_points()
    assert set(reg.operators) == {"other_op"} and "needs" in reg.disabled
    eps.append(FakeEntryPoint("base", plugin_with("base_op")))
    reg = Registry.from_entry_points()
    assert set(reg.operators) == {"needs_op", "other_op", "base_op"}


def test_pio_and_pso_declare_the_predator_prey_plugin_they_build_on(registry):
    import metaswarm_pio
    import metaswarm_pso

    assert metaswarm_pio.METASWARM_REQUIRES == metaswarm_pso.METASWARM_REQUIRES == ("predator-prey",)
    assert registry.operators["predator_prey"].provider == "predator-prey"
    assert registry.operators["prey_selection"].provider == "predator-prey"


def test_every_registered_parameter_model_inherits_params(registry):
    """Operators, algorithms, problems, constraint methods and run kinds: one base, one validation."""
    from metaswarm.base.params import Params

    models = {}
    for kind in ("operators", "algorithms", "problems", "constraint_methods", "run_kinds"):
        for name, registered in getattr(registry, kind).items():
            obj = registered.obj
            model = obj.Params if isinstance(obj, type) else obj.params
            models[f"{kind[:-1]} {name}"] = model
    assert len(models) > 40
    outside = sorted(label for label, model in models.items() if not issubclass(model, Params))
    assert outside == []
