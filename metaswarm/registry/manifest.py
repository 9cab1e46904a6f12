"""Plugin manifests: the names a plugin registers, read from its source without importing it.

A plugin may declare its names in a module-level literal ``METASWARM_MANIFEST`` in the module
its entry point (group ``metaswarm.plugins``) names. It maps a kind (``"operators"``,
``"algorithms"``, ``"problems"``, ``"commands"``, ``"experiments"``, ``"run_kinds"``,
``"constraint_methods"``) to ``{name: description}`` (for a command, its one-line help)::

    METASWARM_MANIFEST = {
        "algorithms": {"pio": "basic pigeon-inspired optimisation"},
        "operators": {"map_compass": "map and compass operator (Eqs. 16-17)"},
    }

:func:`read_manifest` finds that module's file without importing it or its packages and
evaluates only that literal (:func:`ast.literal_eval`: no code of the plugin runs). The
registry (:mod:`metaswarm.registry.manager`) lists the names from it and imports the plugin on
the first use of one, so ``metaswarm list``, ``--help`` and ``describe NAME`` import only what
they show. A plugin without a manifest, or whose manifest is not a plain literal of that shape,
is imported at start as before. A name the manifest declares and the plugin does not register
is an error when it is used; a name the plugin registers beyond its manifest is added when the
plugin loads.

``describe NAME`` loads the plugin, since it shows the parameter model; a plugin keeps that light
by registering its algorithms with a :class:`~metaswarm.registry.entries.DeferredBuild` (the
builder's module and name): the module that composes the engine's pipelines is then imported on
the first build, and the builder's docstring is read from its source.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path

#: The module-level name of a plugin's manifest.
MANIFEST_NAME = "METASWARM_MANIFEST"
#: The kinds a manifest may declare, each the name of a :class:`~metaswarm.registry.manager.Registry` table.
MANIFEST_KINDS = ("operators", "algorithms", "problems", "commands", "experiments", "run_kinds",
                  "constraint_methods")


def module_source(module: str) -> Path | None:
    """The source file of ``module`` (``a.b.c``), found without importing it or its packages."""
    top, *rest = module.split(".")
    try:
        spec = sys.modules[top].__spec__ if top in sys.modules else importlib.util.find_spec(top)
    except (ImportError, ValueError, AttributeError):
        return None
    if spec is None:
        return None
    if not rest:
        return Path(spec.origin) if spec.origin and spec.origin.endswith(".py") else None
    for folder in spec.submodule_search_locations or ():
        path = Path(folder, *rest[:-1])
        for candidate in (path / rest[-1] / "__init__.py", path / f"{rest[-1]}.py"):
            if candidate.is_file():
                return candidate
    return None


def read_manifest(entry_point) -> dict[str, dict[str, str]] | None:
    """The ``METASWARM_MANIFEST`` literal of the module an entry point names, read from its source
    without executing anything; ``None`` if there is none or it is not a well-formed literal
    (the plugin is then imported at start)."""
    value = str(getattr(entry_point, "value", "") or "")
    if ":" in value or "[" in value or not value.strip():  # an attribute, not a module: no manifest
        return None
    path = module_source(value.strip())
    if path is None:
        return None
    try:
        source = path.read_bytes()
    except OSError:
        return None
    # the source from the manifest's line on is parsed first (the whole module only if that fails):
    # a plugin's module can be long, and parsing it all is most of the cost of listing it
    at = source.find(b"\n" + MANIFEST_NAME.encode())
    for text in ([source[at + 1:]] if at >= 0 else []) + [source]:
        try:
            tree = ast.parse(text, filename=str(path))
        except (SyntaxError, ValueError):
            continue
        return _manifest_in(tree)
    return None


def _manifest_in(tree: ast.Module) -> dict[str, dict[str, str]] | None:
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
        if any(isinstance(t, ast.Name) and t.id == MANIFEST_NAME for t in targets) and node.value is not None:
            try:
                manifest = ast.literal_eval(node.value)
            except ValueError:
                return None
            well_formed = isinstance(manifest, dict) and all(
                kind in MANIFEST_KINDS and isinstance(names, dict)
                and all(isinstance(k, str) and isinstance(v, str) for k, v in names.items())
                for kind, names in manifest.items())
            return manifest if well_formed else None
    return None
