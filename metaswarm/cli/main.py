"""The ``metaswarm`` command line: the parser over every registered command, and the entry point.

Bad input (an unknown name, a bad value, an unreadable file) gives a one-line message on
stderr and exit code 2, never a traceback; a misspelled command or option gets the closest valid
one (:class:`~metaswarm.tools.cliargs.SuggestingArgumentParser`). Ctrl-C prints what the command
reached, what it kept and how to continue, and exits with code 130.

Only the command being run is configured, and so only its plugin imported: the others are
listed from their plugins' manifests (:mod:`metaswarm.registry.manager`), which keeps
``metaswarm --help`` and ``metaswarm list`` fast.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from pydantic import ValidationError

from metaswarm.base.errors import MAX_ECHO, ConfigError, MetaswarmError, UsageError, format_validation_error, shorten
from metaswarm.registry.entries import Command
from metaswarm.registry.manager import CORE_PLUGIN, DeclaredEntry
from metaswarm.tools.cliargs import SuggestingArgumentParser, closest, print_interrupt

PROG = "metaswarm"


def _ordered_entries(registry) -> list:
    registered = list(registry.commands.values())
    return [r for r in registered if r.provider == CORE_PLUGIN] + [r for r in registered if r.provider != CORE_PLUGIN]


def all_commands(registry) -> list[Command]:
    """Every registered command (every plugin that provides one imported): the core's (plugin
    ``core``, :mod:`metaswarm.cli.builtin`) first, then the plugins' in registration order."""
    return [r.obj for r in _ordered_entries(registry)]


def _listed_only(entry) -> Command:
    """A stand-in for a command not run this time: its name and help, no options (nothing imported)."""
    return Command(entry.name, entry.description, lambda parser: None, lambda args: 0)


def commands_for(registry, argv: Sequence[str]) -> list[Command]:
    """The commands of the parser for ``argv``: the one ``argv`` names, in full (its plugin
    imported), and every other one as its name and help only."""
    chosen = next((a for a in argv if not a.startswith("-")), None)
    return [r.obj if r.name == chosen or not isinstance(r, DeclaredEntry) else _listed_only(r)
            for r in _ordered_entries(registry)]


def build_parser(commands: Sequence[Command]) -> argparse.ArgumentParser:
    parser = SuggestingArgumentParser(
        prog=PROG,
        description="metaswarm: swarm and evolutionary optimisation from composable operators.",
        epilog="Run 'metaswarm COMMAND --help' for a command's options.",
    )
    from importlib.metadata import version

    __version__ = version("metaswarm")

    parser.add_argument("--version", action="version", version=f"metaswarm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    from metaswarm.registry.manager import configures_cleanly

    for command in filter(configures_cleanly, commands):  # a plugin command whose configure() raises is skipped
        p = sub.add_parser(command.name, help=command.help, description=command.description or command.help,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        command.configure(p)
        p.set_defaults(_command=command, _parser=p)
    return parser


def one_line(message: str) -> str:
    """``message`` with every character that is not printable escaped (``\\x1e``, ``\\n``), so that a
    value echoed from the input cannot break the one line of an error message or forge another."""
    return message if message.isprintable() else "".join(c if c.isprintable() else repr(c)[1:-1] for c in message)


def check_command_environment() -> None:
    """Refuse, before any command starts, an invalid ``METASWARM_*`` variable
    (:func:`~metaswarm.base.limits.check_environment`) and a name in ``METASWARM_DISABLE_PLUGINS``
    that is no installed plugin's (a typo there would disable nothing; the library only warns)."""
    from metaswarm.base.limits import check_environment
    from metaswarm.registry.manager import ENTRY_POINT_GROUP, SKIP_VARIABLE, unknown_skipped_plugins

    check_environment()
    if not os.environ.get(SKIP_VARIABLE, "").strip():
        return
    from importlib.metadata import entry_points

    installed = sorted({ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)})
    unknown = unknown_skipped_plugins(installed)
    if unknown:
        names = ", ".join(repr(shorten(n, 40)) for n in unknown[:10])
        raise ConfigError(f"environment variable {SKIP_VARIABLE} names {names}, which "
                          f"{'is no installed plugin' if len(unknown) == 1 else 'are no installed plugins'}; "
                          f"installed: {', '.join(installed)}")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``metaswarm`` console script; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        from metaswarm.registry import get_registry

        check_command_environment()
        for position, word in enumerate(argv, 1):
            if "\x00" in word:  # no shell can pass one; a path or name holding it is refused by the OS mid-command
                raise UsageError(f"argument {position} ({shorten(repr(word), 60)}) contains a NUL character")
        parser = build_parser(commands_for(get_registry(), argv))
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:
            return int(exc.code or 0)
        if getattr(args, "_command", None) is None:
            parser.print_help()
            return 2
        args.argv = argv  # the command line as given: what an interruption message repeats
        return int(args._command.run(args) or 0)
    except MetaswarmError as exc:
        print(f"{PROG}: error: {one_line(shorten(str(exc), 4 * MAX_ECHO))}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"{PROG}: error: out of memory; see METASWARM_MAX_MEMORY_MB in docs/experiments.md", file=sys.stderr)
        return 2
    except ValidationError as exc:
        print(f"{PROG}: error: {one_line(format_validation_error('input', exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        return print_interrupt(exc, PROG)
    except BrokenPipeError:  # output piped into e.g. `head`, which closed early
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except ValueError as exc:
        if str(exc) != "embedded null byte":  # what the OS layer raises for a path holding NUL, e.g. read from a file
            raise
        print(f"{PROG}: error: a path given in the input contains a NUL character", file=sys.stderr)
        return 2
    except OSError as exc:  # a path the operating system refuses (too long, not permitted) that no check named first
        where = f"{shorten(str(exc.filename), MAX_ECHO)}: " if exc.filename is not None else ""
        print(f"{PROG}: error: {one_line(where + (exc.strerror or str(exc)))}", file=sys.stderr)
        return 2


def console_main() -> None:
    sys.exit(main())


if __name__ == "__main__":
    console_main()
