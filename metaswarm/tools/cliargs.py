"""Argument types, shared options and rules of the ``metaswarm`` commands.

Every command that runs something (``run``, ``experiment``, ``reproduce``, ``coco``, ``fly``)
builds its command line from these helpers, so that one flag means one thing everywhere:

================================  =========================================================================
:func:`add_set_option`            ``--set K=V`` (repeatable): an algorithm hyperparameter
:func:`add_out_options`           ``--out DIR`` and ``--overwrite``; :func:`check_out_dir` refuses to replace
                                  an earlier run's files unless ``--overwrite`` is given
:func:`add_seed_option`           ``--seed S``; :func:`resolve_seed` draws one when none is given, and
                                  :func:`seed_note` is the sentence that reports it
:func:`add_quiet_option`          ``--quiet``: no progress report on stderr (``--verbose`` where a command
                                  has a per-iteration log)
:func:`add_allow_module_option`   ``--allow-module NAME`` (repeatable): a module whose functions the
                                  run or experiment file may name (the trust model of docs/experiments.md)
:func:`on_interrupt`              Ctrl-C: what was reached, what was kept, the command that continues;
                                  the ``metaswarm`` entry point prints it and exits with code 130
================================  =========================================================================

:class:`SuggestingArgumentParser` is the parser of every command: abbreviations of long options
are refused (``--iter`` is not ``--iterations``), and a misspelled subcommand, option or choice
gets the closest valid one in its error message (``did you mean --iterations?``).

It sits below ``cli`` and ``experiments.command`` so that neither imports the other for its parsers.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from metaswarm.base.errors import UsageError  # also the CLI's: an inconsistent command line (neither --config nor --problem)

__all__ = [
    "EXIT_INTERRUPTED", "Interrupted", "InterruptSummary", "SuggestingArgumentParser", "UsageError",
    "add_allow_module_option", "add_out_options", "allowed_modules_of", "add_quiet_option", "add_seed_option", "add_set_option",
    "assignments", "check_out_dir", "closest",
    "command_line", "nonnegative_int", "on_interrupt", "positive_int", "print_interrupt", "resolve_seed", "seed_note",
]

#: The exit code after Ctrl-C (128 + SIGINT), as a shell reports it.
EXIT_INTERRUPTED = 130
#: Seeds drawn when none is given lie in [0, SEED_RANGE): short enough to read and type again.
SEED_RANGE = 2**31


def _whole_number_at_least(minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is invalid: must be >= {minimum}")
        return value

    return parse


positive_int = _whole_number_at_least(1)
nonnegative_int = _whole_number_at_least(0)


# ------------------------------------------------------------------------------ did you mean
def closest(word: str, candidates: Sequence[str]) -> str | None:
    """The candidate closest to ``word`` (:func:`difflib.get_close_matches`, cutoff 0.6), if any."""
    import difflib  # only when a command line is wrong

    matches = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return matches[0] if matches else None


class SuggestingArgumentParser(argparse.ArgumentParser):
    """:class:`argparse.ArgumentParser` that refuses abbreviated long options (``allow_abbrev``
    off) and names the closest valid subcommand, choice or option when one is misspelled::

        metaswarm: error: argument COMMAND: invalid choice: 'rn' (choose from ...); did you mean 'run'?
        metaswarm run: error: unrecognized arguments: --itertions 5; did you mean --iterations?

    Subparsers made through :meth:`add_subparsers` are of the same class. Errors exit with code 2.
    """

    def __init__(self, *args: Any, **kwargs: Any):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def _check_value(self, action: argparse.Action, value: Any) -> None:
        if action.choices is not None and value not in action.choices:
            choices = [str(c) for c in action.choices]
            message = f"invalid choice: {value!r} (choose from {', '.join(map(repr, choices))})"
            suggestion = closest(str(value), choices)
            if suggestion is not None:
                message += f"; did you mean {suggestion!r}?"
            raise argparse.ArgumentError(action, message)

    def parse_args(self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None):
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            parser = getattr(parsed, "_parser", None) or self  # the subcommand's parser, if one was chosen
            parser.error(parser.unrecognized_message(extras))
        return parsed

    def option_names(self) -> list[str]:
        """Every option string of this parser (``--iterations``, ``-h``...)."""
        return [name for action in self._actions for name in action.option_strings]

    def unrecognized_message(self, extras: Sequence[str]) -> str:
        """``unrecognized arguments: ...``, with the closest option to the first unknown one."""
        message = f"unrecognized arguments: {' '.join(extras)}"
        for word in extras:
            if word.startswith("-") and len(word) > 1:
                suggestion = closest(word.split("=", 1)[0], [o for o in self.option_names() if o.startswith("--")])
                if suggestion is not None:
                    return f"{message}; did you mean {suggestion}?"
        return message


# ------------------------------------------------------------------------------ shared options
def add_set_option(parser: argparse.ArgumentParser, *, dest: str = "algorithm_set",
                   what: str = "algorithm hyperparameter, e.g. population_size=30") -> None:
    """``--set K=V`` (repeatable), the one flag for hyperparameters on every command; the values
    are ``args.<dest>`` (a list of ``"K=V"`` strings, or ``None``): read them with :func:`assignments`."""
    parser.add_argument("--set", action="append", metavar="K=V", dest=dest, help=f"{what} (repeatable)")


def add_out_options(parser: argparse.ArgumentParser, *, default: str | None = None,
                    writes: str = "the results") -> None:
    """``--out DIR`` (``args.out``, a :class:`~pathlib.Path` or ``None``) and ``--overwrite``
    (``args.overwrite``). A command checks ``--out`` with :func:`check_out_dir` before any work:
    a folder holding an earlier run's files is refused unless ``--overwrite`` is given."""
    from metaswarm.base.io import out_dir_argument

    shown = f" (default: {default})" if default else ""
    parser.add_argument("--out", type=out_dir_argument, metavar="DIR", help=f"write {writes} here{shown}")
    parser.add_argument("--overwrite", action="store_true",
                        help="allow --out to replace the files of an earlier run (refused without it)")


def add_seed_option(parser: argparse.ArgumentParser, *, default_text: str = "drawn at random and reported") -> None:
    """``--seed S`` (``args.seed``, a whole number >= 0 or ``None``); resolve it with :func:`resolve_seed`
    and report a drawn one with :func:`seed_note`."""
    parser.add_argument("--seed", type=nonnegative_int, metavar="S", help=f"random seed (default: {default_text})")


def add_quiet_option(parser: argparse.ArgumentParser, *, verbose: str | None = None) -> None:
    """``--quiet`` (``args.quiet``): no progress report on stderr. With ``verbose`` (its help text),
    also ``--verbose`` (``args.verbose``), exclusive with ``--quiet``. Progress otherwise follows
    :class:`~metaswarm.tools.progress.ProgressReport`'s ``"auto"`` mode: a bar on a terminal, a line
    every few seconds when piped, an ETA only once a rate is known."""
    group = parser.add_mutually_exclusive_group() if verbose else parser
    if verbose:
        group.add_argument("--verbose", action="store_true", help=verbose)
    group.add_argument("--quiet", action="store_true", help="no progress report on stderr")


def add_allow_module_option(parser: argparse.ArgumentParser) -> None:
    """``--allow-module NAME`` (repeatable; ``args.allow_module``, a list of names or ``None``): the
    modules besides those next to the file whose ``module:function`` a run or experiment file may
    name; pass them as ``allowed_modules=`` to :func:`~metaswarm.tools.config.load_run_spec` or
    :func:`~metaswarm.experiments.spec.loading.load_experiment` (``METASWARM_ALLOW_MODULES`` adds to them)."""
    parser.add_argument("--allow-module", action="append", metavar="NAME", dest="allow_module",
                        help="let the file name functions of module (or package) NAME, repeatable: a run or "
                             "experiment file is data, and names only registered plugins and modules in its own "
                             "folder unless a module is allowed here or in METASWARM_ALLOW_MODULES (docs/experiments.md)")


def allowed_modules_of(args: argparse.Namespace) -> tuple[str, ...]:
    """The names of ``--allow-module`` (:func:`add_allow_module_option`), each checked to be a module
    name even when the file names no module, so that a typo is never ignored silently."""
    from metaswarm.core.problem import allowed_modules

    names = tuple(getattr(args, "allow_module", None) or ())
    allowed_modules(names)
    return names


def resolve_seed(seed: int | None) -> tuple[int, bool]:
    """``(seed, drawn)``: the given seed, or one drawn at random in ``[0, 2**31)`` (``drawn`` true)."""
    import random

    if seed is not None:
        return int(seed), False
    return random.SystemRandom().randrange(SEED_RANGE), True


def seed_note(seed: int, drawn: bool) -> str:
    """``"seed 12345"``, or for a drawn one ``"seed 12345 (drawn; --seed 12345 repeats it)"``."""
    return f"seed {seed}" + (f" (drawn; --seed {seed} repeats it)" if drawn else "")


def command_line(argv: Sequence[str], *, add: Sequence[str] = (), drop: Sequence[str] = ()) -> str:
    """``metaswarm ARGV...`` as one shell-quoted line, with the flags ``add`` appended when absent and
    the flags ``drop`` (without values) removed: the command that continues an interrupted run."""
    parts = [a for a in argv if a not in drop]
    parts += [a for a in add if a not in parts]
    return shlex.join(["metaswarm", *parts])


def assignments(items: Sequence[str] | None) -> dict[str, Any]:
    """``K=V`` options (``--set``, ``--problem-set``) as a mapping."""
    from metaswarm.tools.config import parse_assignment

    return dict(parse_assignment(item) for item in items or ())


def check_out_dir(out: Path, protected: Sequence[str], overwrite: bool) -> None:
    """Fail early, before any work, if ``out`` cannot take the results or would lose earlier ones."""
    from metaswarm.base.io import prepare_out_dir

    prepare_out_dir(out, files=protected)
    if not overwrite:
        for name in protected:
            if (out / name).exists():
                raise UsageError(f"--out {out}: already holds {name} from an earlier run; choose another directory or pass --overwrite")


# ------------------------------------------------------------------------------ Ctrl-C
@dataclass
class InterruptSummary:
    """What a command tells after Ctrl-C: how far it got, what it kept, and how to go on.

    ``reached``: e.g. ``"iteration 120 of 200, best cost 41.27"``; ``kept``: what is on disk
    (``"checkpoint case1.ckpt (iteration 120)"``, ``"37 run records in results/x"``), empty if
    nothing; ``resume``: the exact command that continues, or ``None``; ``hint``: a sentence
    for when nothing can be continued (``"add --checkpoint FILE to be able to resume"``).
    """

    reached: str = ""
    kept: list[str] = field(default_factory=list)
    resume: str | None = None
    hint: str = ""

    def lines(self) -> list[str]:
        out = [f"interrupted{': ' + self.reached if self.reached else ''}"]
        out.append("kept: " + "; ".join(self.kept) if self.kept else "kept: nothing")
        if self.resume:
            out.append(f"to continue: {self.resume}")
        elif self.hint:
            out.append(self.hint)
        return out


class Interrupted(KeyboardInterrupt):
    """A Ctrl-C with its :class:`InterruptSummary`; the ``metaswarm`` entry point prints
    ``summary.lines()`` on stderr and exits with :data:`EXIT_INTERRUPTED`."""

    def __init__(self, summary: InterruptSummary):
        super().__init__(summary.reached)
        self.summary = summary


@contextmanager
def on_interrupt(summarize: Callable[[], InterruptSummary]) -> Iterator[None]:
    """Turn a Ctrl-C inside the block into :class:`Interrupted` with ``summarize()``, called then
    (so it sees the latest best cost and what was saved)::

        with on_interrupt(lambda: InterruptSummary(f"step {step}", kept, resume_line)):
            ...

    Outside the ``metaswarm`` entry point, catch :class:`KeyboardInterrupt` as usual.
    """
    try:
        yield
    except Interrupted:
        raise
    except KeyboardInterrupt:
        raise Interrupted(summarize()) from None


def print_interrupt(exc: KeyboardInterrupt, prog: str = "metaswarm", stream=None) -> int:
    """Print what an interruption left (its summary, if any) and return :data:`EXIT_INTERRUPTED`."""
    stream = stream if stream is not None else sys.stderr
    lines = exc.summary.lines() if isinstance(exc, Interrupted) else ["interrupted"]
    print(f"{prog}: {lines[0]}", file=stream)
    for line in lines[1:]:
        print(f"  {line}", file=stream)
    return EXIT_INTERRUPTED
