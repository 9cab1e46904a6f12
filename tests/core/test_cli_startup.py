"""Start-up: plugins are listed from their manifests and imported only when one of their names is
used; every built-in manifest says exactly what its plugin registers."""

import importlib.metadata
import json
import subprocess
import sys
import textwrap

import pytest

import metaswarm.registry.manager as registry_module
from metaswarm import PluginError
from metaswarm.registry.manager import MANIFEST_KINDS, DeclaredEntry, Registry
from metaswarm.registry.manifest import read_manifest

BUILT_IN = [ep for ep in importlib.metadata.entry_points(group="metaswarm.plugins")]


@pytest.mark.parametrize("ep", BUILT_IN, ids=[ep.name for ep in BUILT_IN])
def test_every_built_in_manifest_is_what_its_plugin_registers(ep):
    manifest = read_manifest(ep)
    assert manifest is not None, f"plugin '{ep.name}' ({ep.value}) declares no METASWARM_MANIFEST"
    plugin = ep.load()
    by_name = {e.name: e for e in BUILT_IN}
    required = [(name, by_name[name].load()) for name in getattr(plugin, "METASWARM_REQUIRES", ())]
    loaded = Registry.from_plugins(required + [(ep.name, plugin)])  # with the plugins it builds on
    registered = {}
    for kind in MANIFEST_KINDS:
        table = {name: r for name, r in getattr(loaded, kind).items() if r.provider == ep.name}
        if table:
            registered[kind] = {name: (r.obj.help if kind == "commands" else r.description) for name, r in table.items()}
    assert manifest == registered


def test_the_registry_lists_from_manifests_and_loads_a_plugin_on_first_use():
    registry = Registry.from_entry_points()
    assert registry.loaded_plugins == []  # every built-in plugin has a manifest
    assert isinstance(registry.algorithms["pppio"], DeclaredEntry) and registry.algorithms["pppio"].provider == "pio"
    listing = registry.listing()
    assert {"pppio", "pso", "cmaes"} <= {row["name"] for row in listing["algorithms"]}
    assert registry.loaded_plugins == []  # listing needs no import
    optimizer = registry.make_algorithm("pppio", population_size=10)
    assert optimizer.name == "pppio" and registry.loaded_plugins == ["predator-prey", "pio"]  # with what it requires
    assert not isinstance(registry.algorithms["pppio"], DeclaredEntry)
    assert registry.operators["map_compass"].obj.name == "map_compass"  # the same plugin: loaded once
    assert registry.loaded_plugins == ["predator-prey", "pio"]


def test_the_lazy_listing_equals_the_eager_one():
    lazy = Registry.from_entry_points()
    eager = Registry.from_entry_points()
    eager.load_all()
    assert sorted(eager.loaded_plugins) == sorted(ep.name for ep in BUILT_IN)
    assert lazy.listing() == eager.listing()
    assert list(lazy.commands) == list(eager.commands)


class ModuleEntryPoint:
    """An entry point naming a module on sys.path, as importlib.metadata gives it."""

    def __init__(self, name, module):
        self.name, self.value, self.dist = name, module, None

    def load(self):
        import importlib

        return importlib.import_module(self.value)


PLUGIN = '''
import metaswarm as ms
from metaswarm import AlgorithmEntry, hookimpl
LOADED = True


@hookimpl
def metaswarm_algorithms():
    return [AlgorithmEntry("{name}", lambda p: ms.get_registry().make_algorithm("random_search"),
                           description="a third party's search")]
'''


def _plugin(tmp_path, monkeypatch, module, manifest, name="third_search"):
    (tmp_path / f"{module}.py").write_text(PLUGIN.format(name=name) + manifest)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry_module, "_entry_points", lambda: [ModuleEntryPoint("third", module)])
    sys.modules.pop(module, None)


def test_a_third_party_manifest_defers_its_import(tmp_path, monkeypatch):
    _plugin(tmp_path, monkeypatch, "third_lazy",
            'METASWARM_MANIFEST = {"algorithms": {"third_search": "a third party\'s search"}}\n')
    registry = Registry.from_entry_points()
    assert "third_lazy" not in sys.modules and registry.listing()["algorithms"][0]["name"] == "third_search"
    assert registry.algorithm("third_search").description == "a third party's search"
    assert "third_lazy" in sys.modules


@pytest.mark.parametrize("manifest", [
    "",  # none
    "METASWARM_MANIFEST = dict(algorithms={})\n",  # not a literal
    'METASWARM_MANIFEST = {"widgets": {"x": "y"}}\n',  # not a kind
])
def test_a_plugin_without_a_well_formed_manifest_is_imported_at_start(tmp_path, monkeypatch, manifest):
    _plugin(tmp_path, monkeypatch, "third_eager", manifest)
    registry = Registry.from_entry_points()
    assert "third_eager" in sys.modules and registry.loaded_plugins == ["third"]
    assert registry.algorithms["third_search"].description == "a third party's search"


def test_a_name_the_manifest_declares_but_the_plugin_lacks_is_a_clear_error(tmp_path, monkeypatch):
    _plugin(tmp_path, monkeypatch, "third_wrong", 'METASWARM_MANIFEST = {"algorithms": {"promised": "x"}}\n')
    registry = Registry.from_entry_points()
    with pytest.raises(PluginError, match="plugin 'third' declares algorithm 'promised' in its METASWARM_MANIFEST "
                                          "but does not register it"):
        registry.algorithm("promised")
    assert "promised" not in registry.algorithms and "third_search" in registry.algorithms  # added when it loaded


def test_a_declared_plugin_that_fails_to_import_names_itself(tmp_path, monkeypatch):
    (tmp_path / "third_broken.py").write_text('METASWARM_MANIFEST = {"algorithms": {"x": "y"}}\nraise ImportError("no gpu")\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(registry_module, "_entry_points", lambda: [ModuleEntryPoint("broken", "third_broken")])
    registry = Registry.from_entry_points()
    with pytest.raises(PluginError, match=r"plugin 'broken' \(third_broken\) failed to load: ImportError: no gpu"):
        registry.algorithm("x")
    assert "x" not in registry.algorithms


def test_a_manifest_is_read_without_running_the_plugin(tmp_path, monkeypatch):
    package = tmp_path / "third_pkg"
    package.mkdir()
    (package / "__init__.py").write_text("raise RuntimeError('the package must not be imported')\n")
    (package / "plugin.py").write_text('METASWARM_MANIFEST = {"problems": {"p": "a problem"}}\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert read_manifest(ModuleEntryPoint("x", "third_pkg.plugin")) == {"problems": {"p": "a problem"}}
    assert read_manifest(ModuleEntryPoint("x", "third_pkg.plugin:attribute")) is None  # an object, not a module
    assert read_manifest(ModuleEntryPoint("x", "no_such_module_anywhere")) is None
    assert "third_pkg" not in sys.modules


PROBE = textwrap.dedent("""
    import contextlib, io, json, sys
    from metaswarm.cli.main import main
    with contextlib.redirect_stdout(io.StringIO()):
        code = main(sys.argv[1:])
    plugins = sorted(m for m in sys.modules if m.startswith(("metaswarm_",)) and "." not in m)
    heavy = sorted({m.split('.')[0] for m in sys.modules} & {"scipy", "matplotlib", "numba", "tqdm"})
    print(json.dumps([code, plugins, heavy]))
""")


@pytest.mark.parametrize("argv, plugins", [
    (["list"], []),
    (["--help"], []),
    (["describe", "pppio"], ["metaswarm_pio", "metaswarm_predator_prey"]),  # and the plugin it requires
    (["reproduce", "--list"], []),
])
def test_listing_commands_import_only_the_plugins_they_show(argv, plugins):
    out = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, timeout=120, check=True)
    code, imported, heavy = json.loads(out.stdout.strip().splitlines()[-1])
    assert code == 0 and imported == plugins and heavy == []


def test_import_metaswarm_imports_no_matplotlib_scipy_or_numba():
    probe = "import sys, metaswarm; print(sorted({m.split('.')[0] for m in sys.modules} & {'matplotlib', 'scipy', 'numba'}))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "[]"


def test_the_help_lists_every_command_with_its_help():
    out = subprocess.run([sys.executable, "-m", "metaswarm", "--help"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0
    shown = " ".join(out.stdout.split())
    for ep in BUILT_IN:
        for name, help_text in (read_manifest(ep) or {}).get("commands", {}).items():
            assert f"{name} {' '.join(help_text.split())}" in shown


ENGINE = ("metaswarm.core.engine", "metaswarm.core.optimizer", "metaswarm.core.checkpoint")

DESCRIBE_PROBE = textwrap.dedent("""
    import contextlib, io, json, sys
    from metaswarm.cli.main import main
    codes = {}
    for name in sys.argv[1:]:
        with contextlib.redirect_stdout(io.StringIO()):
            codes[name] = main(["describe", name])
    print(json.dumps([codes, sorted(m for m in sys.modules if m in %r)]))
""" % (ENGINE,))


def _describe_in_a_fresh_interpreter(*names):
    out = subprocess.run([sys.executable, "-c", DESCRIBE_PROBE, *names], capture_output=True, text=True, timeout=300,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_describe_pppio_does_not_import_the_engine():
    codes, engine = _describe_in_a_fresh_interpreter("pppio")
    assert codes == {"pppio": 0} and engine == []


def _algorithm_plugins():
    """The plugins of plugins/ (algorithms, operators, constraint methods), by entry-point name."""
    return [ep for ep in BUILT_IN if ep.value.split(".")[0] in
            {"metaswarm_standard", "metaswarm_predator_prey", "metaswarm_pio", "metaswarm_pso", "metaswarm_de",
             "metaswarm_cmaes"}]


def test_describing_every_name_of_the_algorithm_plugins_imports_no_engine():
    names = sorted(name for ep in _algorithm_plugins()
                   for kind in ("algorithms", "operators", "constraint_methods")
                   for name in (read_manifest(ep) or {}).get(kind, {}))
    assert {"pppio", "pio", "pso", "pp-pso", "spso", "de", "jade", "cmaes", "random_search", "clip"} <= set(names)
    codes, engine = _describe_in_a_fresh_interpreter(*names)
    assert codes == {name: 0 for name in names} and engine == []


def test_a_deferred_builder_reads_its_docstring_without_importing_and_builds_as_the_function():
    from metaswarm.registry.entries import DeferredBuild

    registry = Registry.from_entry_points()
    deferred = {name: r.obj.build for name, r in registry.algorithms.items()
                if isinstance(r.obj.build, DeferredBuild)}
    assert {"pppio", "pio", "pso", "pp-pso", "spso", "de", "jade", "cmaes", "random_search"} <= set(deferred)
    for name, build in deferred.items():
        fresh = DeferredBuild(build.module, build.function)
        source_doc = fresh.__doc__  # read from the source
        function = fresh.resolve()
        assert source_doc == function.__doc__, name
        assert fresh == build and hash(fresh) == hash(build)
    optimizer = registry.make_algorithm("de", population_size=8)
    assert optimizer.name == "de" and type(optimizer).__name__ == "Optimizer"
    assert registry.algorithm("de").build.resolve() is sys.modules["metaswarm_de.algorithms"].build_de


def test_a_deferred_builder_that_cannot_be_loaded_is_a_plugin_error(tmp_path, monkeypatch):
    from metaswarm.registry.entries import DeferredBuild

    with pytest.raises(PluginError, match=r"the builder no_such_module_here\.build cannot be loaded: "
                                          r"ModuleNotFoundError"):
        DeferredBuild("no_such_module_here", "build")(None)
    (tmp_path / "third_builders.py").write_text("NOT_A_FUNCTION = 3\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(PluginError, match=r"third_builders\.missing cannot be loaded: AttributeError"):
        DeferredBuild("third_builders", "missing").resolve()
    with pytest.raises(PluginError, match=r"third_builders\.NOT_A_FUNCTION is not a function"):
        DeferredBuild("third_builders", "NOT_A_FUNCTION").resolve()


def test_a_deferred_builder_without_readable_source_takes_the_docstring_from_the_import(tmp_path, monkeypatch):
    from metaswarm.registry.entries import DeferredBuild

    (tmp_path / "third_docs.py").write_text('def build(p):\n    """Cites A8."""\n    return p\n\n'
                                            'def bare(p):\n    return p\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("third_docs", None)
    assert DeferredBuild("third_docs", "build").__doc__ == "Cites A8." and "third_docs" not in sys.modules
    assert DeferredBuild("third_docs", "bare").__doc__ is None and "third_docs" not in sys.modules
    monkeypatch.setattr("metaswarm.registry.entries.module_source", lambda module: None)
    assert DeferredBuild("third_docs", "build").__doc__ == "Cites A8." and "third_docs" in sys.modules
    assert DeferredBuild("third_docs", "build")(7) == 7
