"""Every example of README.md and docs/*.md is executed or parsed, and every output shown is compared.

The pages are parsed with sybil; each fenced block becomes one example of its page, evaluated in
page order with one Python namespace and one temporary working folder per page (tests/README.md
describes the rules and the markers):

- a block whose lines start with ``$ `` is a console session. If any ``metaswarm`` command in it
  is followed by output lines, every ``metaswarm`` command of the block runs in-process
  (``metaswarm.cli.main.main(argv)``), and the lines after each command are compared with what it
  printed (stdout; stderr when it exits with an error) by :func:`match_output`;
- every other ``metaswarm`` command (a console block without output, or a ``bash`` block) is
  parsed with the real parser, and the files it names must exist: in the repository, or inside
  the ``--out`` folder of an earlier command of the page;
- a ``toml`` block must parse as TOML;
- a ``python`` block runs in the page's namespace; a following block marked
  ``<!-- docs: output -->`` is compared with what it printed; a ``>>>`` session is a doctest;
- an HTML comment just before a block changes this: ``<!-- docs: slow -->`` (run only by
  ``pytest -m docs_slow``; parsed otherwise), ``<!-- docs: run -->`` (execute a console block
  that shows no output, e.g. one that writes the files a later block reads), ``<!-- docs: no-run
  -->`` (a Python fragment: compiled, not run), ``<!-- docs: skip -->`` (not checked here; the
  comment says what checks it), ``<!-- docs: file PATH -->`` (the block is the file PATH of the
  repository, verbatim), ``<!-- docs: given FILE ... -->`` (the commands name files the reader
  writes, such as their own scenario: they are parsed, never run).
"""

from __future__ import annotations

import argparse
import contextlib
import doctest
import io
import math
import re
import shlex
import shutil
import textwrap
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from sybil import Document, Example, Region, Sybil

ROOT = Path(__file__).resolve().parents[2]
PAGES = ["README.md"] + sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md"))

FENCE = re.compile(r"^```(?P<language>[\w-]*)[^\n]*\n(?P<body>.*?)^```[ \t]*$", re.M | re.S)
MARKER = re.compile(r"<!--\s*docs:\s*(?P<spec>(?:(?!-->).)*?)\s*-->\s*\Z", re.S)
KNOWN_MARKERS = {"slow", "run", "no-run", "skip", "output", "file", "given"}
FILE_SUFFIXES = (".toml", ".json", ".npy", ".npz", ".tif", ".tiff", ".csv", ".ckpt")
WRITTEN_DESTS = {"out", "checkpoint"}  # options that name a file or folder the command writes

# ---------------------------------------------------------------------------------------------
# Comparing an output with the lines a page shows

NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
TIME_UNIT = re.compile(r"\s?(?:s|ms|µs|us|min|h|FE/s)\b")
TIMING_LINE = re.compile(r"\b(?:ETA|CPU)\b")
MAX_DIGITS = 4  # numbers with more significant digits are compared to 4


def _significant_digits(shown: str) -> int:
    mantissa = re.split(r"[eE]", shown.lstrip("+-"))[0]
    digits = mantissa.replace(".", "").lstrip("0")
    if "." not in mantissa:
        digits = digits.rstrip("0") or digits
    return max(1, len(digits))


def number_matches(shown: str, actual: str) -> bool:
    """``actual`` agrees with ``shown`` to the significant digits ``shown`` has, at most 4: the two
    differ by at most one unit of the last compared digit (24.85 matches 24.9 and 24.8, not 24.7;
    0.545103 matches 0.5451). Integers of up to 4 digits compare exactly."""
    s, a = float(shown), float(actual)
    if s == a:
        return True
    if not (math.isfinite(s) and math.isfinite(a)):
        return False
    is_integer = re.fullmatch(r"[-+]?\d+", shown) is not None
    digits = _significant_digits(shown)
    if is_integer and len(shown.lstrip("+-")) <= MAX_DIGITS:
        return False
    digits = min(digits, MAX_DIGITS)
    exponent = math.floor(math.log10(abs(s))) if s != 0 else math.floor(math.log10(abs(a)))
    unit = 10.0 ** (exponent - digits + 1)
    return abs(a - s) <= unit * (1 + 1e-9)


def _tokens(line: str) -> list[tuple[str, str, bool]]:
    """(kind, text, is_timing) per token: numbers and the text between them, whitespace collapsed."""
    tokens, position = [], 0
    timing_line = TIMING_LINE.search(line) is not None
    for m in NUMBER.finditer(line):
        if m.start() > 0 and (line[m.start() - 1].isalnum() or line[m.start() - 1] == "_"):
            continue  # a digit inside a name (C_ST2, A19a, ucav-case1) is text
        text = " ".join(line[position:m.start()].split())
        if text:
            tokens.append(("text", text, False))
        timing = timing_line or TIME_UNIT.match(line, m.end()) is not None
        tokens.append(("number", m.group(0), timing))
        position = m.end()
    text = " ".join(line[position:].split())
    if text:
        tokens.append(("text", text, False))
    merged: list[tuple[str, str, bool]] = []
    for token in tokens:  # a skipped digit leaves two text tokens side by side
        if merged and token[0] == merged[-1][0] == "text":
            merged[-1] = ("text", merged[-1][1] + token[1], False)
        else:
            merged.append(token)
    return merged


def line_matches(shown: str, actual: str) -> bool:
    """One shown line against one printed line: the same text (runs of spaces count as one) and
    numbers that match by :func:`number_matches`; numbers of timings are not compared. A shown line
    that ends in ``...`` matches every line that begins as it does."""
    prefix = shown.rstrip().endswith("...") and shown.strip() != "..."
    a, b = _tokens(shown.rstrip()[:-3] if prefix else shown), _tokens(actual)
    if len(a) != len(b) and not (prefix and len(b) >= len(a)):
        return False
    for index, ((kind_a, text_a, timing), (kind_b, text_b, _)) in enumerate(zip(a, b)):
        if kind_a != kind_b:
            return False
        last_of_prefix = prefix and index == len(a) - 1
        if kind_a == "text" and text_a.replace(" ", "") != text_b.replace(" ", ""):
            if not (last_of_prefix and text_b.replace(" ", "").startswith(text_a.replace(" ", ""))):
                return False
        if kind_a == "number" and not timing and not number_matches(text_a, text_b):
            return False
    return True


def match_output(shown: list[str], actual: list[str]) -> str | None:
    """None if ``actual`` (the printed lines) matches ``shown`` (the page's lines), else why not.
    A shown line ``...`` matches any number of lines, none included; blank lines are ignored."""
    shown = [line.rstrip() for line in shown if line.strip()]
    actual = [line.rstrip() for line in actual if line.strip()]

    def match(i: int, j: int) -> bool:
        if i == len(shown):
            return j == len(actual)
        if shown[i].strip() == "...":
            return any(match(i + 1, k) for k in range(j, len(actual) + 1))
        return j < len(actual) and line_matches(shown[i], actual[j]) and match(i + 1, j + 1)

    if match(0, 0):
        return None
    j = 0
    for line in shown:  # the first shown line that has no counterpart, for the message
        if line.strip() == "...":
            continue
        found = next((k for k in range(j, len(actual)) if line_matches(line, actual[k])), None)
        if found is None:
            return f"the page shows\n    {line}\nwhich the output does not have (after line {j}):\n" + \
                textwrap.indent("\n".join(actual), "    ")
        j = found + 1
    return "the output has lines the page does not show (end the block with '...' if that is intended):\n" + \
        textwrap.indent("\n".join(actual), "    ")


# ---------------------------------------------------------------------------------------------
# Reading the pages


@dataclass
class Command:
    argv: list[str]          # after 'metaswarm'
    output: list[str] = field(default_factory=list)
    line: int = 0
    piped: bool = False


@dataclass
class Block:
    language: str
    body: str
    line: int
    markers: dict[str, str]


CAPTION = re.compile(r"\n[ \t]*File `[^`\n]+`:[ \t]*\s*\Z")  # a block's caption (writing-a-plugin.md) stays next to it


def _markers(text_before: str, page: str, line: int) -> dict[str, str]:
    markers: dict[str, str] = {}
    text_before = CAPTION.sub("\n", text_before)
    while True:
        m = MARKER.search(text_before.rstrip())
        if not m:
            return markers
        word, _, argument = m.group("spec").partition(" ")  # one marker per comment
        word = word.rstrip(":")
        assert word in KNOWN_MARKERS, f"{page}:{line}: unknown marker 'docs: {word}' ({sorted(KNOWN_MARKERS)})"
        markers[word] = argument.strip()
        text_before = text_before.rstrip()[:m.start()]


def metaswarm_argv(command: str) -> list[str] | None:
    """The arguments after ``metaswarm`` (or ``python -m metaswarm``), None for another program."""
    words = shlex.split(command, comments=True)
    while "&&" in words:  # the metaswarm command of a chain (python3 -m venv .venv && .venv/bin/metaswarm ...)
        cut = words.index("&&")
        found = metaswarm_argv(shlex.join(words[:cut]))
        if found is not None:
            return found
        words = words[cut + 1:]
    if words and Path(words[0]).name == "metaswarm":
        return words[1:]
    if len(words) >= 3 and Path(words[0]).name.startswith("python") and words[1:3] == ["-m", "metaswarm"]:
        return words[3:]
    return None


def console_commands(body: str) -> list[Command]:
    """The ``$`` commands of a console block with the lines that follow each (continued lines
    ending in ``\\`` joined); other programs' commands are left out."""
    commands: list[Command] = []
    current: Command | None = None
    lines = body.splitlines()
    index = 0
    while index < len(lines):
        line = lines[index]
        if line.startswith("$ "):
            number = index
            text = line[2:]
            while text.rstrip().endswith("\\") and index + 1 < len(lines):
                index += 1
                text = text.rstrip()[:-1] + " " + lines[index].strip()
            piped = "|" in shlex.split(text, comments=True)
            argv = metaswarm_argv(text.split(" | ")[0]) if piped else metaswarm_argv(text)
            current = Command(argv, line=number, piped=piped) if argv is not None else None
            if current is not None:
                commands.append(current)
        elif current is not None:
            current.output.append(line)
        index += 1
    return commands


def bash_commands(body: str) -> list[Command]:
    """The ``metaswarm`` lines of a shell block written without prompts."""
    commands = []
    for number, line in enumerate(body.splitlines()):
        argv = metaswarm_argv(line) if line.strip() else None
        if argv is not None:
            commands.append(Command(argv, line=number))
    return commands


# ---------------------------------------------------------------------------------------------
# Evaluating the blocks


def _page_state(example: Example) -> dict:
    return example.namespace.setdefault("__docs__", {"outs": [], "printed": None})


def _parser():
    from metaswarm.cli.main import all_commands, build_parser
    from metaswarm.registry import get_registry

    parser = build_parser(all_commands(get_registry()))
    _no_abbreviations(parser)
    return parser


def _no_abbreviations(parser: argparse.ArgumentParser) -> None:
    """A page spells options out: ``--iteration`` for ``--iterations`` is refused."""
    parser.allow_abbrev = False
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _no_abbreviations(sub)


def _named_files(args: argparse.Namespace) -> list[str]:
    names = []
    for dest, value in vars(args).items():
        if dest.startswith("_") or dest in WRITTEN_DESTS:
            continue
        for item in value if isinstance(value, list) else [value]:
            if isinstance(item, (str, Path)):
                text = str(item).partition("=")[2] if "=" in str(item) else str(item)
                if text.lower().endswith(FILE_SUFFIXES):
                    names.append(text)
    return names


def _provided(name: str, cwd: Path, outs: list[str]) -> bool:
    if (cwd / name).exists() or (ROOT / name).exists():
        return True
    parts = Path(name).parts
    return any(parts[:len(Path(out).parts)] == Path(out).parts for out in outs)


def check_parses(command: Command, cwd: Path, outs: list[str], where: str) -> None:
    parser = _parser()
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr):
            args = parser.parse_args(command.argv)
    except SystemExit:
        raise AssertionError(f"{where}: 'metaswarm {shlex.join(command.argv)}' does not parse: "
                             f"{stderr.getvalue().strip()}") from None
    for name in _named_files(args):
        assert _provided(name, cwd, outs), (
            f"{where}: 'metaswarm {shlex.join(command.argv)}' names {name}, which is neither in the repository "
            f"nor written by an earlier command of the page")
    if getattr(args, "out", None):
        outs.append(str(args.out))


def run_command(command: Command, cwd: Path, where: str) -> tuple[int, list[str], list[str]]:
    from metaswarm.cli.main import main

    for name in _named_files(_parser().parse_args(command.argv)):
        source, target = ROOT / name, cwd / name
        if not target.exists() and source.is_file():  # the block's files, copied from the repository
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(source, target)
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(command.argv)
    return code, stdout.getvalue().splitlines(), stderr.getvalue().splitlines()


def evaluate_console(block: Block, commands: list[Command], execute: bool):
    def evaluate(example: Example) -> str | None:
        state = _page_state(example)
        state["outs"].extend(block.markers.get("given", "").split())
        cwd = Path.cwd()
        for command in commands:
            where = f"{example.path}:{block.line + command.line + 1}"
            check_parses(command, cwd, state["outs"], where)
            if not execute or command.piped:
                continue
            code, out, err = run_command(command, cwd, where)
            if not command.output:
                assert code == 0, f"{where}: 'metaswarm {shlex.join(command.argv)}' exited with {code}: {err[-3:]}"
                continue
            printed = out if code == 0 else err
            failure = match_output(command.output, printed)
            if failure:
                return f"{where}: 'metaswarm {shlex.join(command.argv)}' (exit code {code}): {failure}"
        return None

    return evaluate


def evaluate_python(block: Block, run: bool):
    def evaluate(example: Example) -> str | None:
        code = compile(block.body, f"{example.path}:{block.line + 1}", "exec")
        if not run:
            _page_state(example)["printed"] = None
            return None
        printed = io.StringIO()
        with contextlib.redirect_stdout(printed):
            exec(code, example.namespace)
        _page_state(example)["printed"] = printed.getvalue().splitlines()
        return None

    return evaluate


def evaluate_session(block: Block):
    """A ``>>>`` session: doctest's comparison (``...`` elides, whitespace normalised), in the page's namespace."""

    def evaluate(example: Example) -> str | None:
        test = doctest.DocTestParser().get_doctest(block.body, example.namespace, str(example.path),
                                                   str(example.path), block.line)
        runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
        report = io.StringIO()
        runner.run(test, out=report.write, clear_globs=False)
        _page_state(example)["printed"] = None
        return report.getvalue() if runner.failures else None

    return evaluate


def evaluate_toml(block: Block):
    def evaluate(example: Example) -> str | None:
        try:
            tomllib.loads(block.body)
        except tomllib.TOMLDecodeError as exc:
            return f"{example.path}:{block.line}: the TOML block does not parse: {exc}"
        return None

    return evaluate


def evaluate_output(block: Block):
    def evaluate(example: Example) -> str | None:
        printed = _page_state(example)["printed"]
        assert printed is not None, f"{example.path}:{block.line}: an output block must follow a Python block that runs"
        failure = match_output(block.body.splitlines(), printed)
        return f"{example.path}:{block.line}: {failure}" if failure else None

    return evaluate


def evaluate_file(block: Block, name: str):
    def evaluate(example: Example) -> str | None:
        text = (ROOT / name).read_text(encoding="utf-8")
        if text != block.body:
            return f"{example.path}:{block.line}: the block is not {name} verbatim"
        return None

    return evaluate


def page_blocks(text: str, page: str) -> list[tuple[int, int, Block]]:
    blocks = []
    for m in FENCE.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        blocks.append((m.start(), m.end(), Block(m.group("language"), m.group("body"), line,
                                                  _markers(text[:m.start()], page, line))))
    return blocks


def make_parser(slow: bool):
    """A sybil parser: one region per fenced block; with ``slow``, the blocks marked slow run too."""

    def parse(document: Document):
        for start, end, block in page_blocks(document.text, document.path):
            markers, language, evaluator = block.markers, block.language, None
            if "skip" in markers:
                continue
            if "file" in markers:
                yield Region(start, end, block, evaluate_file(block, markers["file"]))
                continue
            if "output" in markers:
                evaluator = evaluate_output(block)
            elif language in ("python", "pycon") and block.body.lstrip().startswith(">>>"):
                evaluator = evaluate_session(block) if "no-run" not in markers else None
            elif language == "python":
                run = "no-run" not in markers and ("slow" not in markers or slow)
                evaluator = evaluate_python(block, run)
            elif any(line.startswith("$ ") for line in block.body.splitlines()):
                commands = console_commands(block.body)
                shows_output = any(c.output and any(line.strip() for line in c.output) for c in commands)
                execute = (shows_output or "run" in markers) and ("slow" not in markers or slow) and "given" not in markers
                evaluator = evaluate_console(block, commands, execute)
            elif language == "toml":
                evaluator = evaluate_toml(block)
            elif language in ("bash", "sh", "shell"):
                evaluator = evaluate_console(block, bash_commands(block.body), False)
            if evaluator is not None:
                yield Region(start, end, block, evaluator)

    return parse


def _evaluate_page(page: str, slow: bool, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("METASWARM_PROGRESS_SECONDS", "3600")
    document = Sybil(parsers=[make_parser(slow)]).parse(ROOT / page)
    for example in document:
        example.evaluate()


def _slow_pages() -> list[str]:
    return [p for p in PAGES if any("slow" in b.markers for _, _, b in page_blocks((ROOT / p).read_text(encoding="utf-8"), p))]


@pytest.mark.parametrize("page", PAGES)
def test_page_examples(page, tmp_path, monkeypatch):
    """Every example of the page parses, runs and prints what it shows (blocks marked slow: parsed)."""
    _evaluate_page(page, False, tmp_path, monkeypatch)


@pytest.mark.docs_slow
@pytest.mark.parametrize("page", _slow_pages())
def test_page_examples_with_slow_blocks(page, tmp_path, monkeypatch, request):
    """The pages again with the blocks marked ``<!-- docs: slow -->`` run too (``pytest -m docs_slow``)."""
    if "docs_slow" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("a slow doc example: run with pytest -m docs_slow")
    _evaluate_page(page, True, tmp_path, monkeypatch)


# ---------------------------------------------------------------------------------------------
# The mechanism itself


def test_numbers_compare_to_the_digits_shown():
    assert number_matches("24.9", "24.85") and number_matches("24.9", "24.95")
    assert not number_matches("9.7", "24.85") and not number_matches("24.9", "24.7")
    assert number_matches("0.545103", "0.545149") and not number_matches("0.545103", "0.6470")
    assert number_matches("12", "12") and not number_matches("12", "13")
    assert number_matches("155919", "155900") and not number_matches("155919", "150000")
    assert number_matches("1e-09", "1e-09") and not number_matches("-0.37", "0.37")


def test_lines_compare_text_exactly_and_skip_timings():
    assert line_matches("  F (total)          0.545103", "  F (total)   0.5451")
    assert not line_matches("  F (total)          0.545103", "  F (total)          0.647000")
    assert not line_matches("feasible     yes", "feasible     no")
    assert line_matches("done in 3.2 s, 120 ms per run", "done in 41.0 s, 9 ms per run")
    assert line_matches("5400/30000 FE (18%), ETA 15 s", "5400/30000 FE (18%), ETA 2 s")
    assert not line_matches("5400/30000 FE (18%), 1630 FE/s", "5400/30000 FE (19%), 12 FE/s")
    assert line_matches("spec items: A8, A14, A19a", "spec items: A8, A14, A19a")
    assert not line_matches("spec items: A8, A14", "spec items: A8, A15")
    assert line_matches("metaswarm: error: unknown ...", "metaswarm: error: unknown problem 'x'")
    assert not line_matches("metaswarm: error: unknown ...", "metaswarm: error: missing file")


def test_an_ellipsis_line_matches_any_lines():
    actual = ["head", "a", "b", "tail 1.0"]
    assert match_output(["head", "...", "tail 1.0"], actual) is None
    assert match_output(["head", "...", "a", "...", "tail 1"], actual) is None
    assert match_output(["...", "tail 1.0"], actual) is None
    assert match_output(["head", "a", "b", "tail 1.0", "..."], actual) is None
    assert "does not have" in match_output(["head", "...", "c"], actual)
    assert "lines the page does not show" in match_output(["head", "a"], actual)


def test_console_blocks_split_into_commands_and_outputs():
    body = ("$ metaswarm run --problem sphere \\\n      --seed 1   # a comment\nline 1\n\nline 2\n"
            "$ pip install .\n$ metaswarm list | grep gauss\n  gauss\n$ python -m metaswarm describe pso\n")
    commands = console_commands(body)
    assert [c.argv for c in commands] == [["run", "--problem", "sphere", "--seed", "1"], ["list"], ["describe", "pso"]]
    assert commands[0].output == ["line 1", "", "line 2"] and commands[1].piped and commands[1].output == ["  gauss"]
    assert bash_commands("python3 -m venv .venv && .venv/bin/pip install . && .venv/bin/metaswarm list --json\n"
                         "pip install .\n")[0].argv == ["list", "--json"]


def test_a_wrong_option_or_a_missing_file_fails_the_parse_check(tmp_path):
    with pytest.raises(AssertionError, match="does not parse"):
        check_parses(Command(["run", "--problem", "sphere", "--generations", "10"]), tmp_path, [], "page:1")
    with pytest.raises(AssertionError, match="does not parse"):
        check_parses(Command(["run", "--problem", "sphere", "--iteration", "10"]), tmp_path, [], "page:1")
    with pytest.raises(AssertionError, match="names path.json"):
        check_parses(Command(["evaluate", "--problem", "ucav-case1", "--path", "path.json"]), tmp_path, [], "page:1")
    outs: list[str] = []
    check_parses(Command(["run", "--problem", "ucav-case1", "--algorithm", "pso", "--out", "out/c1"]), tmp_path, outs, "p")
    check_parses(Command(["evaluate", "--problem", "ucav-case1", "--path", "out/c1/path.json"]), tmp_path, outs, "p")
    check_parses(Command(["run", "--config", "examples/pp-pso.toml"]), tmp_path, outs, "p")


def test_markers_are_read_from_the_comment_before_a_block():
    text = "text\n\n<!-- docs: slow -->\n<!-- docs: file examples/study.toml -->\n\n```toml\na = 1\n```\n\n```console\n$ x\n```\n"
    (_, _, first), (_, _, second) = page_blocks(text, "page")
    assert first.markers == {"slow": "", "file": "examples/study.toml"} and first.language == "toml"
    assert second.markers == {}
    (_, _, captioned), = page_blocks("<!-- docs: no-run -->\n\nFile `tests/test_x.py`:\n\n```python\nimport x\n```\n", "p")
    assert captioned.markers == {"no-run": ""}
    with pytest.raises(AssertionError, match="unknown marker"):
        page_blocks("<!-- docs: sloww -->\n```python\npass\n```\n", "page")


def _write_page(tmp_path: Path, text: str) -> Path:
    page = tmp_path / "page.md"
    page.write_text(text, encoding="utf-8")
    return page


def _evaluate_file(page: Path, monkeypatch, slow: bool = False) -> None:
    work = page.parent / "work"
    work.mkdir(exist_ok=True)
    monkeypatch.chdir(work)
    for example in Sybil(parsers=[make_parser(slow)]).parse(page):
        example.evaluate()


PYTHON_PAGE = "```python\nx = 6 * 7\nprint(x, x / 3)\n```\n\n<!-- docs: output -->\n```text\n{shown}\n```\n\n" \
              "```python\n>>> x + 1\n{session}\n```\n"


def test_a_page_runs_its_python_in_one_namespace_and_compares_outputs(tmp_path, monkeypatch):
    from sybil.example import SybilFailure

    _evaluate_file(_write_page(tmp_path, PYTHON_PAGE.format(shown="42 14.0", session="43")), monkeypatch)
    with pytest.raises(SybilFailure, match="the page shows"):
        _evaluate_file(_write_page(tmp_path, PYTHON_PAGE.format(shown="42 15.0", session="43")), monkeypatch)
    with pytest.raises(SybilFailure, match="Expected"):
        _evaluate_file(_write_page(tmp_path, PYTHON_PAGE.format(shown="42 14.0", session="44")), monkeypatch)


CONSOLE_PAGE = """```console
$ metaswarm run --problem sphere --problem-set dim=3 --algorithm random_search --evaluations 200 --seed 1 --out out/s
...
$ metaswarm evaluate --problem ucav-case1 --path out/s/result.json
{error}
```
"""


def test_a_console_block_runs_in_process_and_compares_its_output(tmp_path, monkeypatch):
    from sybil.example import SybilFailure

    _evaluate_file(_write_page(tmp_path, CONSOLE_PAGE.format(error="metaswarm: error: ...")), monkeypatch)
    assert (tmp_path / "work" / "out" / "s" / "result.json").is_file()
    with pytest.raises(SybilFailure, match="exit code 2"):
        _evaluate_file(_write_page(tmp_path, CONSOLE_PAGE.format(error="ucav-case1: path out/s/result.json")), monkeypatch)


def test_slow_blocks_run_only_in_the_slow_target(tmp_path, monkeypatch):
    from sybil.example import SybilFailure

    page = _write_page(tmp_path, "<!-- docs: slow -->\n```console\n$ metaswarm describe pso\nnot what it prints\n```\n")
    _evaluate_file(page, monkeypatch)  # parsed only
    with pytest.raises(SybilFailure, match="the page shows"):
        _evaluate_file(page, monkeypatch, slow=True)


def test_a_toml_block_must_parse(tmp_path, monkeypatch):
    from sybil.example import SybilFailure

    _evaluate_file(_write_page(tmp_path, "```toml\n[run]\nkind = \"flight\"\n```\n"), monkeypatch)
    with pytest.raises(SybilFailure, match="does not parse"):
        _evaluate_file(_write_page(tmp_path, "```toml\n[run]\nkind = flight\n```\n"), monkeypatch)


def test_the_example_files_load():
    from metaswarm.experiments import load_experiment

    load_experiment(ROOT / "examples" / "study.toml")
