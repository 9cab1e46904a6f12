"""Exceptions raised by metaswarm.

Every error caused by user input (a bad name, value or file) derives from
:class:`MetaswarmError`; the CLI turns those into a one-line message and exit code 2.
"""

from __future__ import annotations

import re

from collections.abc import Iterable


class MetaswarmError(Exception):
    """Base class of errors caused by input: names, values, files, plugins."""


class ConfigError(MetaswarmError, ValueError):
    """A configuration value is invalid. The message names the field, the value and what is allowed."""


class UnknownNameError(ConfigError, KeyError):
    """A name (algorithm, operator, problem) is not registered."""

    def __init__(self, kind: str, name: str, known: Iterable[str]):
        self.kind, self.name, self.known = kind, name, sorted(known)
        super().__init__(f"unknown {kind} '{name}'{did_you_mean(name, self.known)}; known {kind}s: "
                         f"{', '.join(self.known) or '(none)'}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class UsageError(MetaswarmError, RuntimeError):
    """An object or a command is used out of order or with the wrong arguments (``tell`` before
    ``ask``, a run without a problem, a command line with neither ``--config`` nor
    ``--problem``...). The message says what was expected."""


class PluginError(MetaswarmError):
    """Plugins conflict, e.g. two of them register the same name."""


class OutputError(MetaswarmError):
    """A result file or directory cannot be written (full disk, size limit, a directory in the way...)."""


class LimitError(ConfigError):
    """The input asks for more than a documented limit allows (memory, runs, file size); see :mod:`metaswarm.base.limits`."""


#: Longest piece of user input a message repeats; the rest is elided (never echo a 1 MB input back).
MAX_ECHO = 200


def shorten(text: str, limit: int = MAX_ECHO) -> str:
    """``text`` if it is at most ``limit`` characters, else its start, an ellipsis and its length."""
    text = str(text)
    if len(text) <= limit:
        return text
    return f"{text[: max(1, limit - 30)]}… ({len(text):,} characters)"


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """``" (did you mean 'pppio'?)"`` for the known names closest to a misspelled one, else ``""``."""
    import difflib

    close = difflib.get_close_matches(str(name), list(known), n=3, cutoff=0.6)
    if not close:
        return ""
    names = [repr(c) for c in close]
    return f" (did you mean {', '.join(names[:-1]) + ' or ' if len(names) > 1 else ''}{names[-1]}?)"


def _valid_fields(fields, loc: tuple) -> list[str] | None:
    """The field names valid where ``loc`` points: ``fields`` is a list of names or a pydantic
    model class, whose nested models are followed along ``loc``."""
    import typing

    if fields is None:
        return None
    if not hasattr(fields, "model_fields"):
        return list(fields)
    model = fields
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        candidates = [field.annotation, *typing.get_args(field.annotation)]
        candidates += [a for c in list(candidates) for a in typing.get_args(c)]
        nested = [c for c in candidates if isinstance(c, type) and hasattr(c, "model_fields")]
        if not nested:
            return None
        model = nested[0]
    return list(model.model_fields)


def format_validation_error(owner: str, error, fields=None) -> str:
    """One line per problem of a pydantic ``ValidationError``: field, value given, what is allowed.

    With ``fields`` (the model's field names, or the model class), an unknown field gets the
    closest valid names and the list of valid ones."""
    parts = []
    non_finite = {}  # a field given NaN or inf: one line for it, not one per member type of a union
    for item in error.errors():
        if item.get("type") == "finite_number":
            union, shown = _union_field(item.get("loc", ()))
            non_finite.setdefault(union, (shown, item.get("input")))
    reported = set()
    for item in error.errors():
        union, _ = _union_field(item.get("loc", ()))
        if union in non_finite:
            if union not in reported:
                reported.add(union)
                shown, given = non_finite[union]
                parts.append(f"{owner}: {shorten('.'.join(map(str, shown)) or '(value)')} = {_as_number(given)} "
                             f"is invalid: numbers must be finite")
            continue
        field = shorten(".".join(str(p) for p in item.get("loc", ())) or "(value)")
        value = shorten(repr(item.get("input")))
        msg = shorten(str(item.get("msg", "invalid")).removeprefix("Value error, "))
        cause = (item.get("ctx") or {}).get("error")
        if isinstance(cause, ConfigError):  # raised by a nested validator: already names field and value
            parts.append(f"{owner}: {shorten(str(cause), 4 * MAX_ECHO)}")
        elif item.get("type") == "value_error" and not item.get("loc"):
            parts.append(f"{owner}: {msg}")
        elif item.get("type") == "missing":
            parts.append(f"{owner}: missing required field '{field}'")
        elif item.get("type") == "extra_forbidden":
            hint = ""
            valid = _valid_fields(fields, tuple(item.get("loc", ())))
            if valid is not None:
                name = str(item.get("loc", (field,))[-1])
                hint = did_you_mean(name, valid) + f"; valid fields: {', '.join(valid) or '(none)'}"
            parts.append(f"{owner}: unknown field '{field}'{hint}")
        else:
            parts.append(f"{owner}: {field} = {value} is invalid: {msg}")
    return "; ".join(parts)


_UNION_MEMBER = re.compile(r"^(?:int|float|str|bool|none|[a-z_]+\[.*\]|function-[a-z]+\[.*\])$")


def _union_field(loc) -> tuple[tuple, tuple]:
    """A pydantic error location as ``(the field up to its first union member tag, the location
    without member tags)``: ``('shift', 'list[float]', 1)`` → ``(('shift',), ('shift', 1))``."""
    loc = tuple(loc)
    tags = [i for i, part in enumerate(loc) if isinstance(part, str) and _UNION_MEMBER.match(part)]
    union = loc[:tags[0]] if tags else loc
    return union, tuple(part for i, part in enumerate(loc) if i not in tags)


def _as_number(value) -> str:
    try:
        return repr(float(value))
    except (TypeError, ValueError, OverflowError):
        return shorten(repr(value))


def config_error(owner: str, error, fields=None) -> ConfigError:
    """Turn a pydantic ``ValidationError`` into a :class:`ConfigError` with a readable message."""
    return ConfigError(format_validation_error(owner, error, fields))
