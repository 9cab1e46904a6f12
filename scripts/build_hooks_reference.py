"""Write docs/hooks.md from the hook specifications' docstrings, which are the contract.

    python scripts/build_hooks_reference.py          # rewrite docs/hooks.md
    python scripts/build_hooks_reference.py --check  # exit 1 if docs/hooks.md is not up to date

tests/docs/test_docs.py runs the check, so the page never drifts from ``metaswarm.registry.hookspecs``.
"""

from __future__ import annotations

import inspect
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "hooks.md"

INTRO = """# Hook reference

A plugin implements any of these hooks as module-level functions decorated with
`@metaswarm.hookimpl` and is registered under the entry-point group `metaswarm.plugins`
(see [writing a plugin](writing-a-plugin.md)). The core's own commands and the built-in
plugins use the same hooks. This page is generated from the docstrings of
`metaswarm/registry/hookspecs.py` by `python scripts/build_hooks_reference.py`; edit those.
"""


def _markdown(text: str) -> str:
    """reST roles and literals to Markdown: ``x`` → `x`, :class:`~a.b.C` → `C`."""
    text = re.sub(r":\w+:`~?([\w.]+)`", lambda m: f"`{m.group(1).rsplit('.', 1)[-1]}`", text)
    text = re.sub(r":\w+:`([^`<]+) <[^`]+>`", r"`\1`", text)
    return re.sub(r"``([^`]+)``", r"`\1`", text)


def render() -> str:
    from metaswarm.registry import hookspecs

    parts = [INTRO]
    for name, fn in inspect.getmembers(hookspecs, inspect.isfunction):
        if not name.startswith("metaswarm_"):
            continue
        opts = getattr(fn, "metaswarm_spec", {}) or {}
        params = ", ".join(inspect.signature(fn).parameters)
        ret = inspect.signature(fn).return_annotation
        ret = str(ret).strip("'\"") if ret is not inspect.Signature.empty else "None"
        ret = re.sub(r"\b[\w.]+\.(\w+)", r"\1", ret)
        first = " (first result)" if opts.get("firstresult") else ""
        parts.append(f"## `{name}({params}) -> {ret}`{first}\n\n{_markdown(inspect.cleandoc(fn.__doc__ or ''))}\n")
    return "\n".join(parts)


def main(argv: list[str]) -> int:
    text = render()
    if "--check" in argv:
        if not PAGE.exists() or PAGE.read_text(encoding="utf-8") != text:
            print(f"{PAGE.relative_to(ROOT)} is out of date: run python scripts/build_hooks_reference.py",
                  file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
