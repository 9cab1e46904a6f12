"""What ``metaswarm describe NAME`` and ``metaswarm list --json`` say about a registered name.

Every parameter of an algorithm, operator, problem or constraint-handling method comes from its pydantic ``Params`` model,
so the description is never out of step with what the code accepts: type, default, allowed
range, the field's description and the spec items (``A1``..., ``U1``..., ``C1``...) it cites.
"""

from __future__ import annotations

import re
import typing
from typing import Any

from pydantic import BaseModel

from metaswarm.base.errors import UnknownNameError

SPEC_ITEM = re.compile(r"\b[ACU]\d{1,2}[a-i]?\b")
KINDS = (("algorithm", "algorithms"), ("operator", "operators"), ("problem", "problems"),
         ("constraint method", "constraint_methods"))
#: Kinds whose registered object is a class with a ``Params`` model and a docstring of its own.
CLASS_KINDS = ("operator", "constraint method")


def spec_items(*texts: str | None) -> list[str]:
    """The spec items (``A8``, ``U12``...) cited in ``texts``, in order of first mention."""
    found: list[str] = []
    for text in texts:
        for item in SPEC_ITEM.findall(text or ""):
            if item not in found:
                found.append(item)
    return found


def type_name(annotation: Any) -> str:
    """A short readable type: ``int``, ``float | None``, ``str``, ``list[float]``."""
    if typing.get_origin(annotation) is typing.Literal:
        values = typing.get_args(annotation)
        return type(values[0]).__name__ if values else "literal"
    args = typing.get_args(annotation)
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return " | ".join(type_name(a) for a in args)
    if origin is not None and args:
        return f"{getattr(origin, '__name__', str(origin))}[{', '.join(type_name(a) for a in args)}]"
    if annotation is type(None):
        return "None"
    return getattr(annotation, "__name__", str(annotation).replace("typing.", ""))


def value_range(field) -> str:
    """The allowed values of a field: ``> 0, < 1``, ``one of 'clip', 'reflect'``, or ``""``."""
    parts = []
    annotation = field.annotation
    for arg in (annotation, *typing.get_args(annotation)):
        if typing.get_origin(arg) is typing.Literal:
            parts.append("one of " + ", ".join(repr(v) for v in typing.get_args(arg)))
    for item in field.metadata:
        for attr, symbol in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="), ("multiple_of", "multiple of"),
                             ("min_length", "length >="), ("max_length", "length <=")):
            value = getattr(item, attr, None)
            if value is not None:
                parts.append(f"{symbol} {value}")
    return ", ".join(parts)


def parameter_rows(model: type[BaseModel]) -> list[dict[str, Any]]:
    """One row per field of a ``Params`` model: name, type, default, range, description, spec."""
    rows = []
    for name, field in model.model_fields.items():
        if field.is_required():
            default: Any = "(required)"
        elif field.default_factory is not None:
            default = field.default_factory()
        else:
            default = field.default
        rows.append({
            "name": name, "type": type_name(field.annotation), "default": default, "range": value_range(field),
            "description": field.description or "", "spec": spec_items(field.description),
        })
    return rows


def _model_of(kind: str, obj: Any) -> type[BaseModel]:
    return obj.Params if kind in CLASS_KINDS else obj.params


def describe_entry(registry, kind: str, registered) -> dict[str, Any]:
    """Everything about one registered name, as plain data."""
    model = _model_of(kind, registered.obj)
    build = getattr(registered.obj, "build", None)
    doc = (model.__doc__ or "") if model.__doc__ != BaseModel.__doc__ else ""
    obj_doc = registered.obj.__doc__ if kind in CLASS_KINDS else getattr(build, "__doc__", "")
    rows = parameter_rows(model)
    return {
        "kind": kind, "name": registered.name, "plugin": registered.provider,
        "distribution": registry.distribution(registered.provider) or "",
        "description": registered.description,
        "spec": spec_items(registered.description, doc, obj_doc, *(r["description"] for r in rows)),
        "parameters": rows,
    }


def describe(registry, name: str) -> list[dict[str, Any]]:
    """The descriptions of every algorithm, operator, problem and constraint method called ``name`` (usually one).

    An unknown name raises :class:`~metaswarm.base.errors.UnknownNameError` with the closest names.
    """
    found = []
    for kind, attr in KINDS:
        table = getattr(registry, attr)
        if name in table:
            found.append(describe_entry(registry, kind, table[name]))
    if not found:
        known = [n for _, attr in KINDS for n in getattr(registry, attr)]
        raise UnknownNameError("name", name, known)
    return found


def listing(registry) -> dict[str, list[dict[str, Any]]]:
    """:meth:`Registry.listing` with each name's parameters and spec items (``list --json``)."""
    out = registry.listing()
    for kind, attr in KINDS:
        table = getattr(registry, attr)
        for row in out[attr]:
            full = describe_entry(registry, kind, table[row["name"]])
            row["spec"] = full["spec"]
            row["parameters"] = full["parameters"]
    return out


def format_description(info: dict[str, Any], width: int = 100) -> str:
    """The text ``metaswarm describe`` prints for one entry."""
    import textwrap

    where = info["plugin"] + (f", {info['distribution']}" if info["distribution"] else "")
    lines = [f"{info['kind']} {info['name']}  [plugin {where}]"]
    if info["description"]:
        lines += textwrap.wrap(info["description"], width=width, initial_indent="  ", subsequent_indent="  ")
    if info["spec"]:
        lines.append(f"  spec items: {', '.join(info['spec'])}")
    rows = info["parameters"]
    if not rows:
        lines.append("  parameters: none")
        return "\n".join(lines)
    lines.append("  parameters:")
    for row in rows:
        required = isinstance(row["default"], str) and row["default"] == "(required)"
        head = f"    {row['name']}: {row['type']}" + (" (required)" if required else f" = {_text(row['default'])}")
        if row["range"]:
            head += f"  ({row['range']})"
        lines.append(head)
        lines += textwrap.wrap(row["description"] or "-", width=width, initial_indent=" " * 8,
                               subsequent_indent=" " * 8)
    return "\n".join(lines)


def _text(value: Any) -> str:
    if isinstance(value, str) and value != "(required)":
        return repr(value)
    return str(value)
