"""Plugin plumbing: the hook specifications, the entries plugins register, and the registry that
collects them from the entry-point group ``metaswarm.plugins`` through pluggy.

It imports :mod:`metaswarm.core` and :mod:`metaswarm.base`; the built-in plugins reach it the
way a third party's do, and it imports none of them by name.
"""

from metaswarm.registry.entries import AlgorithmEntry, Command, ExperimentEntry, ProblemEntry, RunKind
from metaswarm.registry.hookspecs import hookimpl
from metaswarm.registry.manager import (
    CORE_PLUGIN, ENTRY_POINT_GROUP, SKIP_VARIABLE, PluginLoadWarning, Registered, Registry, configures_cleanly, get_registry,
    skipped_plugins,
)

__all__ = [
    "AlgorithmEntry", "CORE_PLUGIN", "Command", "ENTRY_POINT_GROUP", "ExperimentEntry", "PluginLoadWarning", "ProblemEntry",
    "Registered", "Registry", "RunKind", "SKIP_VARIABLE", "configures_cleanly", "get_registry", "hookimpl",
    "skipped_plugins",
]
