"""The expansion of a section into cells: problem × algorithm for a comparison; for a
``[sweep]``, one parameter varied at a time around the base problem and algorithm (the base
cell shared by every sweep). Runs of a cell are planned by :mod:`..runner`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from metaswarm.tools.config import ComposedAlgorithmSpec

if TYPE_CHECKING:
    from metaswarm.experiments.spec.models import AlgorithmItem, ProblemItem, SectionSpec


@dataclass(frozen=True)
class Cell:
    """One problem × algorithm pair of a section; ``group`` names the table it belongs in."""

    problem: "ProblemItem"
    algorithm: "AlgorithmItem"
    group: str
    row: str  # the row label inside the group (the algorithm, or the swept value)


def _fmt(value: Any) -> str:
    """A swept value as it appears in labels: strings quoted, floats in ``g`` form."""
    return repr(value) if isinstance(value, str) else f"{value:g}" if isinstance(value, float) else str(value)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b)
    return a == b


#: A sweepable field of an algorithm item itself rather than of its parameters.
ITEM_FIELDS = ("constraint_handling",)


def _param_of(spec, param: str, item=None) -> Any:
    if param in ITEM_FIELDS and item is not None:
        return getattr(item, param)
    if isinstance(spec, ComposedAlgorithmSpec):
        return getattr(spec, param)
    return spec.params[param]


def _with_param(spec, param: str, value: Any):
    if isinstance(spec, ComposedAlgorithmSpec):
        return spec.model_copy(update={param: value})
    return type(spec)(name=spec.name, params={**spec.params, param: value})


def section_cells(section: "SectionSpec") -> list[Cell]:
    """The cells in report order: problem-major for comparisons, parameter-major for sweeps."""
    if not section.sweep:
        return [Cell(p, a, p.label, a.label) for p in section.problems for a in section.algorithms]
    base_p, base_a = section.problems[0], section.algorithms[0]
    cells = []
    for target, param, values in section.sweep:
        group = f"{target}.{param}"
        for value in values:
            p, a = base_p, base_a
            base_item = base_p if target == "problem" else base_a
            if not _same(value, _param_of(base_item.spec, param, base_item if target == "algorithm" else None)):
                if target == "algorithm" and param in ITEM_FIELDS:
                    a = base_a.model_copy(update={"label": f"{base_a.label} {param}={_fmt(value)}", param: value,
                                                  "constraint_params": {}})
                elif target == "problem":
                    p = type(base_p)(label=f"{base_p.label} {param}={_fmt(value)}",
                                     spec=_with_param(base_p.spec, param, value), run=base_p.run)
                else:
                    a = type(base_a)(label=f"{base_a.label} {param}={_fmt(value)}",
                                     spec=_with_param(base_a.spec, param, value), termination=base_a.termination,
                                     run=base_a.run)
            cells.append(Cell(p, a, group, f"{param}={_fmt(value)}"))
    return cells


def base_row(section: "SectionSpec", group: str) -> str:
    """The row of a sweep's group that holds the base value of its parameter."""
    target, param = group.split(".", 1)
    item = section.problems[0] if target == "problem" else section.algorithms[0]
    return f"{param}={_fmt(_param_of(item.spec, param, item if target == 'algorithm' else None))}"
