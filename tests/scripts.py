"""Loading a script of the repository (``benchmarks/``, ``scripts/``) as a module, for the tests
that check what it computes."""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_script(relative: str):
    """The module of the script at ``relative`` (from the repository root), executed once more on
    each call; its folder goes on ``sys.path`` first, so that it imports its sibling modules."""
    path = ROOT / relative
    if str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def refusal(main, argv, capsys) -> str:
    """What a script's ``main(argv)`` writes to standard error when it refuses ``argv``, after
    checking that it stops with exit code 2 (argparse's usage error)."""
    import pytest

    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    return capsys.readouterr().err
