"""Checks on input data that parsers and pydantic's lax mode let through.

* :func:`check_plain_data`: nesting deeper than :data:`~metaswarm.base.limits.MAX_DEPTH`,
  non-finite numbers (``nan``, ``inf``) and text holding a NUL character anywhere in data read
  from a file or a command line; a NaN would otherwise become ``null`` when a run spec is saved,
  so the report and the runs would disagree, and a NUL cannot be part of any name or path.
* :func:`reject_bools`: ``true``/``false`` given for a number (pydantic reads ``true`` as 1).
"""

from __future__ import annotations

import math
import types
import typing
from typing import Any

from pydantic import BaseModel

from metaswarm.base.errors import ConfigError, shorten
from metaswarm.base.limits import MAX_DEPTH


def _key_path(parts: list) -> str:
    """``zones.0.radius``: the same spelling as pydantic's field locations in other messages."""
    return shorten(".".join(str(p) for p in parts), 120)


def check_plain_data(data: Any, where: str) -> None:
    """Refuse nesting deeper than ``MAX_DEPTH``, NaN/inf numbers and text with a NUL character;
    the message names the key."""
    stack: list[tuple[Any, list, int]] = [(data, [], 0)]
    while stack:
        value, path, depth = stack.pop()
        if isinstance(value, float) and not math.isfinite(value):
            named = f"{_key_path(path)} = " if path else ""
            raise ConfigError(f"{where}: {named}{value} is invalid: numbers must be finite")
        if isinstance(value, str) and "\x00" in value:
            named = f"{_key_path(path)} " if path else "a text "
            raise ConfigError(f"{where}: {named}holds a NUL character (\\x00), which no name or path may hold")
        if isinstance(value, dict) and any(isinstance(k, str) and "\x00" in k for k in value):
            named = f"{_key_path(path)}: a key" if path else "a key"
            raise ConfigError(f"{where}: {named} holds a NUL character (\\x00), which no name or path may hold")
        if isinstance(value, dict):
            items = value.items()
        elif isinstance(value, (list, tuple)):
            items = enumerate(value)
        else:
            continue
        if depth >= MAX_DEPTH:
            raise ConfigError(f"{where}: {_key_path(path)} is nested deeper than {MAX_DEPTH} levels")
        for k, v in items:
            stack.append((v, path + [k], depth + 1))


def _admits_bool(annotation: Any) -> bool:
    if annotation is bool or annotation is Any or annotation is object:
        return True
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return any(isinstance(a, bool) for a in typing.get_args(annotation))
    if origin is typing.Annotated:
        return _admits_bool(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        return any(_admits_bool(a) for a in typing.get_args(annotation))
    return False


def _is_number(annotation: Any) -> bool:
    """Whether the annotation (or one of a union's members) is int or float."""
    if annotation in (int, float):
        return True
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _is_number(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        return any(_is_number(a) for a in typing.get_args(annotation))
    return False


def _element(annotation: Any) -> Any:
    """The element type of ``list[X]``/``tuple[X, ...]`` (or of such a union member), else None."""
    origin = typing.get_origin(annotation)
    if origin in (list, tuple, typing.Sequence):
        args = typing.get_args(annotation)
        return args[0] if args else None
    if origin in (typing.Union, types.UnionType):
        for a in typing.get_args(annotation):
            e = _element(a)
            if e is not None:
                return e
    return None


def bool_problem(annotation: Any, value: Any) -> str | None:
    """What is wrong when ``value`` is ``true``/``false`` (or holds one) for a number field, else None."""
    if _admits_bool(annotation):
        return None
    if isinstance(value, bool) and _is_number(annotation):
        return "must be a number, not true/false"
    element = _element(annotation)
    if (isinstance(value, list) and element is not None and not _admits_bool(element) and _is_number(element)
            and any(isinstance(v, bool) for v in value)):
        return "must be numbers, not true/false"
    return None


def reject_bools(model: type[BaseModel], values: Any, owner: str) -> None:
    """Refuse ``true``/``false`` for a field of ``model`` that is a number (or a list of numbers)."""
    if not isinstance(values, dict):
        return
    for key, value in values.items():
        info = model.model_fields.get(key)
        problem = bool_problem(info.annotation, value) if info is not None else None
        if problem:
            raise ConfigError(f"{owner}: {shorten(key, 80)} = {shorten(repr(value))} is invalid: {problem}")


def no_bool_numbers(cls, value: Any, info) -> Any:
    """Body of a ``field_validator("*", mode="before")``: :func:`bool_problem` as a field error."""
    field = cls.model_fields.get(info.field_name)
    problem = bool_problem(field.annotation, value) if field is not None else None
    if problem:
        raise ValueError(problem)
    return value
