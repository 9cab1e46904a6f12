"""``metaswarm list``: every registered algorithm, operator and problem, with its plugin."""

from __future__ import annotations

import argparse
import json

from metaswarm.registry.entries import Command

def _configure_list(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")

def _run_list(args: argparse.Namespace) -> int:
    from metaswarm.registry import get_registry

    registry = get_registry()
    if args.json:
        from metaswarm.tools.describe import listing as full_listing

        listing = full_listing(registry)
        print(json.dumps(listing, indent=2, default=str))
        return 0
    listing = registry.listing()
    for kind in ("algorithms", "operators", "problems", "constraint_methods"):
        rows = listing[kind]
        print(f"{kind.replace('_', ' ')} ({len(rows)}):")
        width = max((len(r["name"]) for r in rows), default=4)
        pwidth = max((len(r["plugin"]) for r in rows), default=6)
        for r in rows:
            print(f"  {r['name']:<{width}}  [{r['plugin']:<{pwidth}}]  {r['description']}")
        print()
    return 0

list_command = Command("list", "list algorithms, operators and problems with their plugins", _configure_list, _run_list,
            "List every registered algorithm, operator and problem, with its providing plugin.")
