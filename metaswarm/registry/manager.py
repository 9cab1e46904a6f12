"""Plugin manager and registry: everything named comes from plugins, through pluggy.

Plugins are found through the entry-point group ``metaswarm.plugins``. The core imports none
of them; the built-in ones are found the same way as a third party's.

**Lazy loading.** A plugin with a manifest (:mod:`metaswarm.registry.manifest`) is listed from it and
imported on the first use of one of its names; one without is imported at start. The hooks with
results (``solution_metrics``, ``solution_report``) load every plugin first: any may answer.

One module because collecting, lazy loading, conflicts, requirements and lookups all work on the
same tables and plugin manager; the manifest reading and the hook specifications are apart.
"""

from __future__ import annotations

import argparse
import importlib.metadata as importlib_metadata
import os
import threading
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import pluggy

from metaswarm.registry import hookspecs
from metaswarm.registry.entries import AlgorithmEntry, Command, ExperimentEntry, ProblemEntry, RunKind
from metaswarm.registry.manifest import MANIFEST_KINDS, MANIFEST_NAME, read_manifest
from metaswarm.base.errors import ConfigError, PluginError, UnknownNameError, shorten
from metaswarm.constraints.rule import ConstraintMethod
from metaswarm.core.operator import Operator

ENTRY_POINT_GROUP = "metaswarm.plugins"
#: The plugin name of the core's own commands (:mod:`metaswarm.cli.builtin`): in a name conflict
#: with it, only the other plugin is disabled.
CORE_PLUGIN = "core"
#: Environment variable listing plugins (entry-point names) not to load, e.g. to settle a name conflict.
SKIP_VARIABLE = "METASWARM_DISABLE_PLUGINS"
#: What a plugin may raise and still be contained (a warning; everything else keeps working):
#: also ``sys.exit()`` and a ``KeyboardInterrupt`` raised by its code at import.
CONTAINED = (Exception, SystemExit, KeyboardInterrupt)


class PluginLoadWarning(UserWarning):
    """A plugin failed to load; everything else keeps working."""


@dataclass(frozen=True)
class Registered:
    """A registered object and the plugin that provides it."""

    name: str
    obj: Any
    provider: str
    description: str


class DeclaredEntry(Registered):
    """A name a plugin declares in its manifest (``name``, ``provider``, ``description`` read without
    any import); ``obj`` imports the plugin on first use."""

    def __init__(self, name: str, provider: str, description: str, registry: "Registry", kind: str):
        for field, value in (("name", name), ("provider", provider), ("description", description),
                             ("_registry", registry), ("_kind", kind)):
            object.__setattr__(self, field, value)

    @property
    def obj(self) -> Any:
        return self._registry._resolve(self._kind, self.name, self.provider)

    def __repr__(self) -> str:
        return f"DeclaredEntry(name={self.name!r}, provider={self.provider!r}, description={self.description!r})"


class Registry:
    """Named operators, algorithms, problems, constraint-handling methods and commands, with their providers.

    Build one with :func:`get_registry` (all installed plugins) or :meth:`from_plugins`
    (explicit plugin objects, e.g. in tests).
    """

    def __init__(self, pm: pluggy.PluginManager, distributions: dict[str, str] | None = None, *,
                 strict: bool = True, declared: Iterable[tuple[Any, dict[str, dict[str, str]]]] = ()):
        self.pm = pm
        #: plugins listed from their manifest and not imported yet: name -> (entry point, manifest)
        self._declared: dict[str, tuple[Any, dict[str, dict[str, str]]]] = {ep.name: (ep, m) for ep, m in declared}
        self._loading = threading.RLock()  # a plugin is imported once, even from several threads
        self.distributions = dict(distributions or {})
        #: strict: a name registered twice raises PluginError; else both plugins are disabled, with a warning
        self.strict = strict
        self.disabled: dict[str, str] = {}  # plugin name -> why
        self.operators: dict[str, Registered] = {}
        self.algorithms: dict[str, Registered] = {}
        self.problems: dict[str, Registered] = {}
        self.commands: dict[str, Registered] = {}
        self.experiments: dict[str, Registered] = {}
        self.run_kinds: dict[str, Registered] = {}
        self.constraint_methods: dict[str, Registered] = {}
        self._collect()

    # ------------------------------------------------------------------ construction
    @staticmethod
    def new_plugin_manager() -> pluggy.PluginManager:
        pm = pluggy.PluginManager(hookspecs.PROJECT)
        pm.add_hookspecs(hookspecs)
        return pm

    @classmethod
    def from_entry_points(cls, extra_plugins: Iterable[tuple[str, Any]] = ()) -> "Registry":
        pm = cls.new_plugin_manager()
        distributions: dict[str, str] = {}
        declared, labels = {}, {}  # plugin -> (entry point, manifest); distribution -> "name version"
        for name in skipped_plugins():
            pm.set_blocked(name)
        entry_points = list(_entry_points())
        unknown = unknown_skipped_plugins([ep.name for ep in entry_points] + [name for name, _ in extra_plugins])
        if unknown:
            warnings.warn(f"{SKIP_VARIABLE} names {', '.join(repr(shorten(n, 40)) for n in unknown[:10])}, which "
                          f"{'is no installed plugin' if len(unknown) == 1 else 'are no installed plugins'}; installed: "
                          f"{', '.join(sorted(ep.name for ep in entry_points))}", PluginLoadWarning, stacklevel=2)
        for ep in entry_points:
            if pm.get_plugin(ep.name) is not None or pm.is_blocked(ep.name) or ep.name in declared:
                continue
            manifest = read_manifest(ep)
            if manifest is not None:
                declared[ep.name] = (ep, manifest)
                if (dist := getattr(ep, "dist", None)) is not None:  # once per distribution: a read parses its metadata
                    key = str(getattr(dist, "_path", id(dist)))
                    distributions[ep.name] = labels[key] = labels.get(key) or f"{dist.name} {dist.version}"
                continue
            try:
                plugin = ep.load()
                pm.register(plugin, name=ep.name)
                if ep.dist is not None:
                    distributions[ep.name] = f"{ep.dist.name} {ep.dist.version}"
            except CONTAINED as exc:  # a broken plugin must not break the others, even one that exits
                warnings.warn(
                    f"metaswarm plugin '{ep.name}' ({ep.value}) failed to load and is skipped: "
                    f"{type(exc).__name__}: {exc}",
                    PluginLoadWarning,
                    stacklevel=2,
                )
        for name, plugin in extra_plugins:
            pm.register(plugin, name=name)
        return cls(pm, distributions, strict=False, declared=declared.values())

    @classmethod
    def from_plugins(cls, plugins: Iterable[tuple[str, Any]]) -> "Registry":
        """A registry of exactly these ``(name, plugin)`` pairs, without entry points."""
        pm = cls.new_plugin_manager()
        for name, plugin in plugins:
            pm.register(plugin, name=name)
        return cls(pm)

    def distribution(self, plugin_name: str) -> str | None:
        """``"name version"`` of the distribution whose entry point provided a plugin, if any."""
        return self.distributions.get(plugin_name)

    def _tables(self) -> tuple[dict[str, Registered], ...]:
        return (self.operators, self.algorithms, self.problems, self.commands, self.experiments, self.run_kinds,
                self.constraint_methods)

    def _kinds(self):  # (hook, table, kind in messages, describe) for every kind of registered name
        return (
            ("metaswarm_operators", self.operators, "operator", _operator_info),
            ("metaswarm_algorithms", self.algorithms, "algorithm", _entry_info(AlgorithmEntry)),
            ("metaswarm_problems", self.problems, "problem", _entry_info(ProblemEntry)),
            ("metaswarm_commands", self.commands, "command", _entry_info(Command)),
            ("metaswarm_experiments", self.experiments, "experiment", _entry_info(ExperimentEntry)),
            ("metaswarm_run_kinds", self.run_kinds, "run kind", _entry_info(RunKind)),
            ("metaswarm_constraint_methods", self.constraint_methods, "constraint handling method", _constraint_method_info),
        )

    def _missing_requirements(self, plugin: Any) -> list[str]:
        """The plugins ``plugin`` names in ``METASWARM_REQUIRES`` (entry-point names) that are neither
        loaded nor listed from a manifest (blocked, failed, not installed)."""
        return [r for r in getattr(plugin, "METASWARM_REQUIRES", ())
                if self.pm.get_plugin(r) is None and r not in self._declared]

    def _drop_plugins_missing_what_they_require(self) -> None:
        """A plugin that builds on another (``METASWARM_REQUIRES``) is left out, with a warning, when
        that one is not there, rather than half working."""
        changed = True
        while changed:
            changed = False
            for name, plugin in list(self.pm.list_name_plugin()):
                missing = self._missing_requirements(plugin)
                if missing:
                    self.disabled[name] = f"it requires plugin(s) {', '.join(missing)}, which are not loaded"
                    self.pm.unregister(name=name)
                    warnings.warn(f"metaswarm plugin '{name}' is disabled: {self.disabled[name]}", PluginLoadWarning,
                                  stacklevel=4)
                    changed = True

    def _collect(self) -> None:
        self._drop_plugins_missing_what_they_require()
        required_missing = dict(self.disabled)
        self._conflicts: list[tuple[str, str, str, str]] = []  # (kind, name, first plugin, second plugin)
        for hook_name, table, kind, info in self._kinds():
            self._gather(hook_name, table, kind, info)
            attr = hook_name.removeprefix("metaswarm_")
            for plugin_name, (_, manifest) in self._declared.items():
                for name, description in manifest.get(attr, {}).items():
                    if name in table:
                        if self.strict:
                            raise PluginError(f"{kind} '{name}' is registered twice: by plugin "
                                              f"'{table[name].provider}' and by plugin '{plugin_name}'")
                        self._conflicts.append((kind, name, table[name].provider, plugin_name))
                        continue
                    table[name] = DeclaredEntry(name, plugin_name, description, self, attr)
        for kind, name, first, second in self._conflicts:
            for plugin_name, other in ((first, second), (second, first)):
                if plugin_name == CORE_PLUGIN:
                    continue  # the core's commands stay; the plugin that collides with them goes
                self.disabled.setdefault(plugin_name, f"it and plugin '{other}' both register {kind} '{name}'")
        for plugin_name, why in self.disabled.items():
            if plugin_name in required_missing:
                continue  # warned already
            warnings.warn(
                f"metaswarm plugin '{plugin_name}' is disabled: {why}. To use one of the two, name the other in "
                f"the environment variable {SKIP_VARIABLE} (comma-separated plugin names)",
                PluginLoadWarning,
                stacklevel=4,
            )
            self._drop(plugin_name)
            if self.pm.get_plugin(plugin_name) is not None:
                self.pm.unregister(name=plugin_name)
            self._declared.pop(plugin_name, None)

    def _gather(self, hook_name: str, table: dict[str, Registered], kind: str, info, only: str | None = None) -> None:
        hook = getattr(self.pm.hook, hook_name)
        for impl in hook.get_hookimpls():  # registration order
            if only is not None and impl.plugin_name != only:
                continue
            try:
                items = impl.function() or ()
                described = [info(item) for item in items]
            except CONTAINED as exc:
                warnings.warn(
                    f"metaswarm plugin '{impl.plugin_name}' failed in {hook_name}() and its {kind}s are "
                    f"skipped: {type(exc).__name__}: {exc}",
                    PluginLoadWarning,
                    stacklevel=3,
                )
                continue
            for name, obj, description in described:
                if only is not None and name in table and table[name].provider != only:
                    warnings.warn(f"metaswarm plugin '{only}' registers {kind} '{name}', which plugin "
                                  f"'{table[name].provider}' already provides; its own is ignored",
                                  PluginLoadWarning, stacklevel=4)
                    continue
                if name in table and only is None:
                    if self.strict:
                        raise PluginError(
                            f"{kind} '{name}' is registered twice: by plugin '{table[name].provider}' "
                            f"and by plugin '{impl.plugin_name}'"
                        )
                    self._conflicts.append((kind, name, table[name].provider, impl.plugin_name))
                    continue
                table[name] = Registered(name, obj, impl.plugin_name, description)

    # ------------------------------------------------------------------ lazy loading
    def _load_declared(self, plugin_name: str) -> None:
        """Import a plugin listed from its manifest and put what it registers in the tables."""
        ep, manifest = self._declared.pop(plugin_name)
        try:
            plugin = ep.load()
        except CONTAINED as exc:  # its names go: the others keep working
            self._drop(plugin_name)
            raise PluginError(f"metaswarm plugin '{plugin_name}' ({ep.value}) failed to load: "
                              f"{type(exc).__name__}: {exc}") from None
        missing = self._missing_requirements(plugin)
        if missing:
            self._drop(plugin_name)
            self.disabled[plugin_name] = f"it requires plugin(s) {', '.join(missing)}, which are not loaded"
            raise PluginError(f"metaswarm plugin '{plugin_name}' is disabled: {self.disabled[plugin_name]}")
        for required in getattr(plugin, "METASWARM_REQUIRES", ()):
            if required in self._declared:
                self._load_declared(required)
        self.pm.register(plugin, name=plugin_name)
        for hook_name, table, kind, info in self._kinds():
            self._gather(hook_name, table, kind, info, only=plugin_name)
        self._drop(plugin_name, only_declared=True)  # declared in the manifest, not registered by the plugin

    def _drop(self, plugin_name: str, only_declared: bool = False) -> None:
        for table in self._tables():
            for key in [k for k, r in table.items() if r.provider == plugin_name
                        and (isinstance(r, DeclaredEntry) or not only_declared)]:
                del table[key]

    def _resolve(self, attr: str, name: str, provider: str) -> Any:
        with self._loading:
            if provider in self._declared:
                self._load_declared(provider)
        found = getattr(self, attr).get(name)
        if found is None or isinstance(found, DeclaredEntry):
            raise PluginError(f"metaswarm plugin '{provider}' declares {attr.rstrip('s').replace('_', ' ')} "
                              f"'{name}' in its {MANIFEST_NAME} but does not register it")
        return found.obj

    def load_all(self) -> None:
        """Import every plugin still listed only from its manifest."""
        with self._loading:
            for plugin_name in list(self._declared):
                if plugin_name not in self._declared:  # loaded meanwhile, as another plugin's requirement
                    continue
                try:
                    self._load_declared(plugin_name)
                except PluginError as exc:
                    warnings.warn(str(exc), PluginLoadWarning, stacklevel=2)

    @property
    def loaded_plugins(self) -> list[str]:
        """The plugins imported so far (the others are listed from their manifests)."""
        return [name for name, _ in self.pm.list_name_plugin()]

    # ------------------------------------------------------------------ lookup
    def _get(self, table: dict[str, Registered], kind: str, name: str) -> Registered:
        try:
            return table[name]
        except KeyError:
            raise UnknownNameError(kind, name, table) from None

    def operator_class(self, name: str) -> type[Operator]:
        return self._get(self.operators, "operator", name).obj

    def make_operator(self, name: str, **params: Any) -> Operator:
        return self.operator_class(name)(**params)

    def algorithm(self, name: str) -> AlgorithmEntry:
        return self._get(self.algorithms, "algorithm", name).obj

    def make_algorithm(self, name: str, **params: Any):
        return self.algorithm(name).create(**params)

    def problem(self, name: str) -> ProblemEntry:
        return self._get(self.problems, "problem", name).obj

    def make_problem(self, name: str, **params: Any):
        return self.problem(name).create(**params)

    def constraint_method_class(self, name: str) -> type[ConstraintMethod]:
        return self._get(self.constraint_methods, "constraint handling method", name).obj

    def make_constraint_method(self, name: str, **params: Any) -> ConstraintMethod:
        """The registered constraint-handling method ``name`` with these hyperparameters (validated)."""
        return self.constraint_method_class(name)(**params)

    def constraint_method(self, method: "ConstraintMethod | str | None", params: dict[str, Any] | None = None):
        """``method`` as a :class:`ConstraintMethod`: a registered name (with ``params``), an instance
        (``params`` must then be empty), or ``None`` (the run's default, see
        :func:`metaswarm.core.optimizer.constraint_method_for`)."""
        if method is None or isinstance(method, ConstraintMethod):
            if params:
                what = "a constraint handling name" if method is None else "a name; a ConstraintMethod is already built"
                raise ConfigError(f"constraint_params go with {what}")
            return method
        if isinstance(method, str):
            return self.make_constraint_method(method, **dict(params or {}))
        raise ConfigError(f"constraint_handling = {shorten(repr(method), 60)} is invalid: give a registered name "
                          f"({', '.join(sorted(self.constraint_methods))}) or a ConstraintMethod")

    def command(self, name: str) -> Command:
        return self._get(self.commands, "command", name).obj

    def experiment(self, name: str) -> ExperimentEntry:
        return self._get(self.experiments, "experiment", name).obj

    def run_kind(self, name: str) -> RunKind:
        return self._get(self.run_kinds, "run kind", name).obj

    # ------------------------------------------------------------------ hooks with results
    def solution_metrics(self, problem, x) -> dict[str, Any]:
        self.load_all()
        return dict(self.call_first("metaswarm_solution_metrics", problem=problem, x=x) or {})

    def solution_report(self, problem, solutions, out_dir) -> list:
        self.load_all()
        return list(self.call_first("metaswarm_solution_report", problem=problem, solutions=solutions,
                                    out_dir=out_dir) or [])

    def call_first(self, hook_name: str, **kwargs: Any) -> Any:
        """The first non-``None`` answer of a ``firstresult`` hook, in pluggy's call order; a
        plugin whose implementation raises is named in a :class:`PluginError` (with what it
        raised), so a broken plugin ends a command with one line, never a traceback."""
        hook = getattr(self.pm.hook, hook_name)
        impls = hook.get_hookimpls()
        if any(getattr(i, "hookwrapper", False) or getattr(i, "wrapper", False) for i in impls):
            try:
                return hook(**kwargs)
            except (Exception, SystemExit) as exc:
                raise PluginError(f"a plugin failed in {hook_name}: {type(exc).__name__}: {shorten(str(exc))}") from None
        for impl in reversed(impls):  # pluggy's order: trylast .. tryfirst, called from the end
            try:
                answer = impl.function(*(kwargs[name] for name in impl.argnames))
            except (Exception, SystemExit) as exc:
                raise PluginError(f"plugin '{impl.plugin_name}' failed in {hook_name}: {type(exc).__name__}: "
                                  f"{shorten(str(exc))}") from None
            if answer is not None:
                return answer
        return None

    def listing(self) -> dict[str, list[dict[str, str]]]:
        """Everything registered, as plain data (``metaswarm list --json``)."""

        def rows(table: dict[str, Registered]) -> list[dict[str, str]]:
            return [
                {"name": r.name, "plugin": r.provider, "distribution": self.distribution(r.provider) or "",
                 "description": r.description}
                for r in sorted(table.values(), key=lambda r: r.name)
            ]

        return {"algorithms": rows(self.algorithms), "operators": rows(self.operators), "problems": rows(self.problems),
                "constraint_methods": rows(self.constraint_methods)}


def _operator_info(cls):
    if not (isinstance(cls, type) and issubclass(cls, Operator)) or not cls.name:
        raise TypeError(f"{cls!r} is not an Operator subclass with a name")
    return cls.name, cls, cls.description


def _constraint_method_info(cls):
    if not (isinstance(cls, type) and issubclass(cls, ConstraintMethod)) or not cls.name:
        raise TypeError(f"{cls!r} is not a ConstraintMethod subclass with a name")
    return cls.name, cls, cls.description


def _entry_info(kind):
    def info(entry):
        if not isinstance(entry, kind):
            raise TypeError(f"expected {kind.__name__}, got {type(entry).__name__}")
        return entry.name, entry, getattr(entry, "description", "") or getattr(entry, "help", "")

    return info


def _entry_points():
    return importlib_metadata.entry_points(group=ENTRY_POINT_GROUP)


def skipped_plugins() -> list[str]:
    """Plugin names listed in ``METASWARM_DISABLE_PLUGINS`` (comma-separated): never loaded."""
    return [n.strip() for n in os.environ.get(SKIP_VARIABLE, "").split(",") if n.strip()]


def configures_cleanly(command: Command) -> bool:
    """Whether a command's ``configure(parser)`` works; if not, a warning names it (it is then left out)."""
    try:
        command.configure(argparse.ArgumentParser(prog=command.name))
        return True
    except CONTAINED as exc:
        warnings.warn(f"metaswarm command '{command.name}' failed in configure() and is skipped: "
                      f"{type(exc).__name__}: {exc}", PluginLoadWarning, stacklevel=2)
        return False


_REGISTRY: Registry | None = None


def get_registry(refresh: bool = False) -> Registry:
    """The registry of all installed plugins (built once, cached)."""
    global _REGISTRY
    if _REGISTRY is None or refresh:
        _REGISTRY = Registry.from_entry_points()
    return _REGISTRY


def unknown_skipped_plugins(known: Iterable[str]) -> list[str]:
    """The names in ``METASWARM_DISABLE_PLUGINS`` that are no installed plugin's (a typo disables nothing)."""
    known = set(known)
    return [name for name in skipped_plugins() if name not in known]
