"""docs/flight.md's examples: every console block of the page runs, and where the page shows the
output, the command prints it (wall times masked: they depend on the machine)."""

import re
import shlex
from pathlib import Path

import pytest

from metaswarm.cli.main import main

PAGE = Path(__file__).resolve().parents[2] / "docs" / "flight.md"
#: Printed quantities that depend on the machine (wall-clock times).
MACHINE = re.compile(r"^\s*(replan_ms_\w+|takeoff_ms)\s")


def _examples():
    """``(command, shown output lines)`` of every ``$ metaswarm fly`` in the page's console blocks."""
    text = PAGE.read_text()
    out = []
    for block in re.findall(r"```console\n(.*?)```", text, re.S):
        lines = block.rstrip("\n").split("\n")
        i = 0
        while i < len(lines):
            if not lines[i].startswith("$ "):
                i += 1
                continue
            cmd = lines[i][2:]
            while cmd.endswith("\\"):
                i += 1
                cmd = cmd[:-1] + " " + lines[i].strip()
            i += 1
            shown = []
            while i < len(lines) and not lines[i].startswith("$ "):
                shown.append(lines[i])
                i += 1
            out.append((cmd, shown))
    return out


def _masked(line: str) -> str:
    return re.sub(r"\d+ ms\b", "N ms", line.rstrip())


EXAMPLES = _examples()


def test_the_page_has_checked_examples():
    assert sum(1 for cmd, shown in EXAMPLES if cmd.startswith("metaswarm fly") and shown) >= 2


@pytest.mark.parametrize("cmd, shown", [e for e in EXAMPLES if e[0].startswith("metaswarm fly")],
                         ids=lambda v: v[:60] if isinstance(v, str) else "")
def test_a_documented_fly_command_prints_what_the_page_shows(cmd, shown, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(cmd)[1:]
    assert main(argv) == 0
    printed = capsys.readouterr().out.rstrip("\n").split("\n")
    if not shown:
        return
    want = [_masked(x) for x in shown if not MACHINE.match(x)]
    got = [_masked(x) for x in printed if not MACHINE.match(x)]
    assert got == want
