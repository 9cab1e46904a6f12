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

#: The names this plugin registers, read from this file without importing it, so that 'metaswarm list',
#: '--help' and 'describe' import only the plugins they use (metaswarm.registry.manager); the test suite
#: checks it against the hooks above.
METASWARM_MANIFEST = {
    "commands": {
        'list': 'list algorithms, operators and problems with their plugins',
        'run': 'run one algorithm on one problem',
        'describe': 'show the parameters of an algorithm, operator or problem',
        'experiment': 'run an experiment file: problems × algorithms × runs, with a statistical report',
        'reproduce': "run a bundled experiment (default: the paper's comparison)",
    },
}
