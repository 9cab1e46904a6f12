"""The ``metaswarm`` command line: the parser, the entry point, and one module per core command.

The core's commands reach the parser the way a plugin's do, through the ``metaswarm_commands``
hook; this is the top layer, and nothing below imports it.
"""

from metaswarm.cli.main import build_parser, console_main, main

__all__ = ["build_parser", "console_main", "main"]
