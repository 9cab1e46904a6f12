"""``metaswarm describe NAME``: what a registered name is and every parameter it takes."""

from __future__ import annotations

import json

from metaswarm.registry.entries import Command
from metaswarm.registry import get_registry
from metaswarm.tools.describe import describe, format_description


def _configure(p) -> None:
    p.add_argument("name", metavar="NAME",
                   help="a registered algorithm, operator, problem or constraint method (see 'metaswarm list')")
    p.add_argument("--json", action="store_true", help="print one JSON object (a list if the name is in several kinds)")


def _run(args) -> int:
    found = describe(get_registry(), args.name)
    if args.json:
        print(json.dumps(found[0] if len(found) == 1 else found, indent=2, default=str))
    else:
        print("\n\n".join(format_description(info) for info in found))
    return 0


describe_command = Command(
        "describe", "show the parameters of an algorithm, operator or problem", _configure, _run,
        "Show what a registered algorithm, operator or problem is and every parameter it takes: type,\n"
        "default, allowed range, description and the spec items it cites. Examples:\n"
        "  metaswarm describe pppio\n"
        "  metaswarm describe predator_prey --json",
)
