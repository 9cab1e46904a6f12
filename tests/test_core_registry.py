"""Plugin discovery through entry points: duplicates, broken plugins, lookups."""

import types
import warnings

import pytest

import metaswarm.registry as registry_module
from metaswarm import AlgorithmEntry, ConfigError, Operator, Optimizer, Pipeline, EVALUATE, PluginError, UnknownNameError, hookimpl
from metaswarm.registry import PluginLoadWarning, Registry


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


def test_core_imports_no_plugin():
    import subprocess
    import sys

    code = "import sys, metaswarm, metaswarm.cli, metaswarm.testing; print(sorted(m for m in sys.modules if m.startswith('metaswarm_')))"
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
