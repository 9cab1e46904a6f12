"""The docs stay true: every hook is documented, the README's commands are the CI's."""

import re
from pathlib import Path

import pytest

from metaswarm.registry import hookspecs
from tests.scripts import load_script

ROOT = Path(__file__).resolve().parents[2]


def test_the_hook_reference_is_generated_from_the_hookspecs():
    """docs/hooks.md is what scripts/build_hooks_reference.py renders from the docstrings."""
    module = load_script("scripts/build_hooks_reference.py")
    assert (ROOT / "docs" / "hooks.md").read_text(encoding="utf-8") == module.render(), (
        "docs/hooks.md is out of date: run python scripts/build_hooks_reference.py")
    for name in dir(hookspecs):
        if name.startswith("metaswarm_"):
            doc = getattr(hookspecs, name).__doc__ or ""
            assert len(doc.split()) >= 12, f"the docstring of hook {name} is too thin to be its contract"


def test_every_hook_is_in_the_reference():
    text = (ROOT / "docs" / "hooks.md").read_text()
    hooks = [name for name in dir(hookspecs) if name.startswith("metaswarm_")]
    assert hooks
    for name in hooks:
        assert f"`{name}(" in text, f"docs/hooks.md does not document {name}"


def test_ci_runs_the_readme_test_command_verbatim():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    blocks = re.findall(r"```(?:bash|console|sh)?\n(.*?)```", readme, re.S)
    test_cmds = [b.strip() for b in blocks if "pytest" in b]
    assert test_cmds, "README has no test command"
    assert test_cmds[0] in ci


def test_docs_link_targets_exist():
    for md in list((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]:
        for target in re.findall(r"\]\(([^)#:]+\.md)\)", md.read_text()):
            assert (md.parent / target).exists(), f"{md.name} links to missing {target}"


def test_api_reference_builds_for_the_core_and_every_plugin(tmp_path):
    """The rendered API reference (scripts/build_api_reference.py, pdoc) builds from the docstrings,
    with a page for the core and for every installed plugin package."""
    module = load_script("scripts/build_api_reference.py")
    modules = module.build(tmp_path)
    assert modules[0] == "metaswarm" and "metaswarm_ucav" in modules and "metaswarm_pio" in modules
    for name in modules:
        assert (tmp_path / f"{name}.html").is_file(), f"no API page for {name}"
    core = (tmp_path / "metaswarm.html").read_text(encoding="utf-8")
    assert "Optimizer" in core and "minimize" in core


def test_no_page_or_docstring_points_outside_the_repository():
    """The readings are written up in docs/readings.md; nothing cites the source material's own
    files (spec/…, paper/…), which are not part of the project."""
    import re as _re

    pattern = _re.compile(r"(?<![\w/])(?:\.\./)*(?:shared/)?(?:spec/(?:algorithms|ucav-problem|spso-benchmark)\.md|paper/pppio-ucav-paper\.md)")
    roots = [ROOT / d for d in ("metaswarm", "plugins", "problems", "docs", "benchmarks", "scripts", "examples")]
    files = [ROOT / "README.md"] + [p for r in roots for p in r.rglob("*") if p.suffix in (".py", ".md", ".toml")]
    offenders = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in files for m in pattern.finditer(p.read_text(encoding="utf-8"))]
    assert not offenders, offenders
    readings = (ROOT / "docs" / "readings.md").read_text(encoding="utf-8")
    for item in [f"U{i}" for i in range(1, 14)] + [f"A{i}" for i in range(1, 20)] + ["S1", "S2", "S3"]:
        assert f"**{item} —" in readings, f"docs/readings.md does not write up {item}"


def _modules_with_examples():
    for top in ("metaswarm", "plugins", "problems"):
        for path in sorted((ROOT / top).rglob("*.py")):
            if ">>>" in path.read_text(encoding="utf-8"):
                rel = path.relative_to(ROOT / top if top != "metaswarm" else ROOT).with_suffix("")
                parts = [p for p in rel.parts if p != "__init__"]
                yield ".".join(parts)


@pytest.mark.parametrize("module", list(_modules_with_examples()))
def test_docstring_examples_run(module):
    """Every ``>>>`` example in a docstring runs and prints what it shows."""
    import doctest
    import importlib

    mod = importlib.import_module(module)
    failures, tried = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert tried > 0, f"{module} has '>>>' but no example doctest could find"
    assert failures == 0, f"{failures} of {tried} docstring examples of {module} failed (run python -m doctest -v)"
