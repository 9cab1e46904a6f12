"""The layers of docs/architecture.md: every import inside metaswarm/ runs down (or within its own
package), never up. Imports under ``if TYPE_CHECKING:`` count too: a type name that needs an upper
layer is a sign the code sits in the wrong layer."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "metaswarm"

ROOT = PACKAGE.parent
DOC = ROOT / "docs" / "architecture.md"


def layers_of_the_doc() -> dict[str, int]:
    """The rank table of docs/architecture.md: ``| rank | units | what |`` rows; the facade is ``""``."""
    import re

    ranks = {}
    for rank, units in re.findall(r"^\|\s*(\d+)\s*\|([^|]+)\|", DOC.read_text(encoding="utf-8"), re.M):
        for unit in re.findall(r"`([\w]+)`", units):
            ranks["" if unit == "metaswarm" else unit] = int(rank)
    return ranks


#: unit -> rank; a module may import its own unit and the units of lower ranks.
RANK = layers_of_the_doc()


def unit_of(module: str) -> str:
    parts = module.split(".")
    assert parts[0] == "metaswarm"
    if len(parts) == 1 or parts[1] in ("__init__", "__main__"):
        return ""
    return parts[1]


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    return ".".join(rel.parts)


def imports_of(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "metaswarm"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                found.append((node.lineno, f"<relative import level {node.level}>"))
            elif node.module and node.module.split(".")[0] == "metaswarm":
                if node.module == "metaswarm":  # from metaswarm import x: x is a unit or a name of the facade
                    found += [(node.lineno, f"metaswarm.{a.name}" if a.name in RANK else "metaswarm")
                              for a in node.names]
                else:
                    found.append((node.lineno, node.module))
    return found


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_every_unit_has_a_layer():
    units = {unit_of(module_name(p)) for p in MODULES}
    assert units <= set(RANK), f"units without a layer in LAYERS: {sorted(units - set(RANK))}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_imports_run_down_the_layers(path):
    own = unit_of(module_name(path))
    wrong = []
    for line, target in imports_of(path):
        if target.startswith("<relative"):
            wrong.append(f"line {line}: {target} (write the absolute module)")
            continue
        unit = unit_of(target)
        if unit != own and RANK[unit] >= RANK[own]:
            wrong.append(f"line {line}: {target} (layer {RANK[unit]}) from layer {RANK[own]}")
    assert not wrong, f"{module_name(path)} imports up or across its layer:\n" + "\n".join(wrong)


def test_the_walk_sees_an_upward_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from metaswarm.cli.main import main\n")
    assert [t for _, t in imports_of(bad)] == ["metaswarm.cli.main"]
    assert RANK[unit_of("metaswarm.cli.main")] > RANK[unit_of("metaswarm.core.state")]


def test_the_page_names_every_module_and_the_tree_has_every_module_it_names():
    import re

    text = DOC.read_text(encoding="utf-8")
    for path in MODULES:
        rel = path.relative_to(PACKAGE)
        if rel.name in ("__init__.py", "__main__.py"):
            continue
        assert rel.name in text, f"docs/architecture.md does not name {rel}"
    for folder in re.findall(r"`metaswarm/(\w+)/`", text):
        assert (PACKAGE / folder).is_dir(), f"docs/architecture.md names metaswarm/{folder}/, which does not exist"


LONG = 400


@pytest.mark.parametrize("top", ["metaswarm", "plugins", "problems"])
def test_no_module_is_long_without_saying_why(top):
    """A module over ~400 lines states at its top why it is one module ("One module because ...")."""
    long = []
    for path in sorted((ROOT / top).rglob("*.py")):
        lines = path.read_text(encoding="utf-8").splitlines()
        if len(lines) > LONG and "One module because" not in "\n".join(lines[:30]):
            long.append(f"{path.relative_to(ROOT)} ({len(lines)} lines)")
    assert not long, "modules over 400 lines without a reason at their top: " + ", ".join(long)
