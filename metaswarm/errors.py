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


class UsageError(MetaswarmError, RuntimeError):
    """An object is used out of order or with the wrong arguments (``tell`` before ``ask``,
    a run without a problem...). The message says what was expected."""


class PluginError(MetaswarmError):
    """Plugins conflict, e.g. two of them register the same name."""


def format_validation_error(owner: str, error) -> str:
    """One line per problem of a pydantic ``ValidationError``: field, value given, what is allowed."""
    parts = []
    for item in error.errors():
        field = ".".join(str(p) for p in item.get("loc", ())) or "(value)"
        value = item.get("input")
        msg = item.get("msg", "invalid")
        if item.get("type") == "missing":
            parts.append(f"{owner}: missing required field '{field}'")
        elif item.get("type") == "extra_forbidden":
            parts.append(f"{owner}: unknown field '{field}'")
        else:
            parts.append(f"{owner}: {field} = {value!r} is invalid: {msg}")
    return "; ".join(parts)


def config_error(owner: str, error) -> ConfigError:
    """Turn a pydantic ``ValidationError`` into a :class:`ConfigError` with a readable message."""
    return ConfigError(format_validation_error(owner, error))
