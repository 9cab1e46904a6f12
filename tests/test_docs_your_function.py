"""docs/your-function.md and the README's Python stay true: their code runs, their output is the CLI's."""

import re
from pathlib import Path

from metaswarm.cli.main import main

ROOT = Path(__file__).resolve().parents[1]


def test_readme_python_block_runs():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    assert "ms.minimize(lambda x:" in block and "[(-5, 5)] * 4" in block
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    r = namespace["r"]  # the last one: PSO on the bowl, stopped by its target or its budget
    assert r.fun <= 1e-9 if r.success else r.stop_reason == "max_evaluations"


def test_describe_excerpt_matches_the_command(capsys):
    text = (ROOT / "docs" / "your-function.md").read_text()
    excerpt = re.search(r"\$ metaswarm describe pppio\n(.*?)```", text, re.S).group(1)
    assert main(["describe", "pppio"]) == 0
    out = capsys.readouterr().out.splitlines()
    shown = [line for line in excerpt.splitlines() if line.strip() != "..."]
    assert shown and all(line in out for line in shown), [line for line in shown if line not in out]


def test_first_example_of_the_page_runs():
    text = (ROOT / "docs" / "your-function.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    namespace: dict = {}
    exec(compile(block.replace("[(-5, 5)] * 10)", "[(-5, 5)] * 10, iterations=20)"), "doc", "exec"), namespace)
    assert namespace["result"].nit == 20
