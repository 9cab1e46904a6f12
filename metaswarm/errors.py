"""Exceptions raised by metaswarm.

Every error caused by user input (a bad name, value or file) derives from
:class:`MetaswarmError`; the CLI turns those into a one-line message and exit code 2.
"""

from __future__ import annotations

from collections.abc import Iterable


class MetaswarmError(Exception):
    """Base class of errors caused by input: names, values, files, plugins."""


class ConfigError(MetaswarmError, ValueError):
    """A configuration value is invalid. The message names the field, the value and what is allowed."""


class UnknownNameError(ConfigError, KeyError):
    """A name (algorithm, operator, problem) is not registered."""

    def __init__(self, kind: str, name: str, known: Iterable[str]):
        self.kind, self.name, self.known = kind, name, sorted(known)
        super().__init__(f"unknown {kind} '{name}'; known {kind}s: {', '.join(self.known) or '(none)'}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class PluginError(MetaswarmError):
    """Plugins conflict, e.g. two of them register the same name."""


class OutputError(MetaswarmError):
    """A result file or directory cannot be written (full disk, size limit, a directory in the way...)."""


class LimitError(ConfigError):
    """The input asks for more than a documented limit allows (memory, runs, file size); see :mod:`metaswarm.limits`."""


#: Longest piece of user input a message repeats; the rest is elided (never echo a 1 MB input back).
MAX_ECHO = 200


def shorten(text: str, limit: int = MAX_ECHO) -> str:
    """``text`` if it is at most ``limit`` characters, else its start, an ellipsis and its length."""
    text = str(text)
    if len(text) <= limit:
        return text
    return f"{text[: max(1, limit - 30)]}… ({len(text):,} characters)"


def format_validation_error(owner: str, error) -> str:
    """One line per problem of a pydantic ``ValidationError``: field, value given, what is allowed."""
    parts = []
    for item in error.errors():
        field = shorten(".".join(str(p) for p in item.get("loc", ())) or "(value)")
        value = shorten(repr(item.get("input")))
        msg = shorten(str(item.get("msg", "invalid")).removeprefix("Value error, "))
        error = (item.get("ctx") or {}).get("error")
        if isinstance(error, ConfigError):  # raised by a nested validator: already names field and value
            parts.append(f"{owner}: {shorten(str(error), 4 * MAX_ECHO)}")
        elif item.get("type") == "value_error" and not item.get("loc"):
            parts.append(f"{owner}: {msg}")
        elif item.get("type") == "missing":
            parts.append(f"{owner}: missing required field '{field}'")
        elif item.get("type") == "extra_forbidden":
            parts.append(f"{owner}: unknown field '{field}'")
        else:
            parts.append(f"{owner}: {field} = {value} is invalid: {msg}")
    return "; ".join(parts)


def config_error(owner: str, error) -> ConfigError:
    """Turn a pydantic ``ValidationError`` into a :class:`ConfigError` with a readable message."""
    return ConfigError(format_validation_error(owner, error))
