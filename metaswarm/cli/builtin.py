"""The core's commands, registered as the plugin ``core`` through the ``metaswarm_commands`` hook,
exactly as a plugin registers its own (entry point ``core`` in the ``metaswarm.plugins`` group)."""

from __future__ import annotations

from metaswarm.cli.describe import describe_command
from metaswarm.cli.list import list_command
from metaswarm.cli.run import run_command
from metaswarm.experiments.command import experiment_command, reproduce_command
from metaswarm.registry.hookspecs import hookimpl


@hookimpl
def metaswarm_commands():
    return [list_command, run_command, describe_command, experiment_command, reproduce_command]
