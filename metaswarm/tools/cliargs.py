"""Argument types and checks shared by the ``metaswarm`` commands (``cli`` and ``experiments.command``).

It sits below both modules so that neither imports the other for its parsers.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from metaswarm.base.errors import UsageError  # also the CLI's: an inconsistent command line (neither --config nor --problem)

__all__ = ["UsageError", "assignments", "check_out_dir", "nonnegative_int", "positive_int"]

def _whole_number_at_least(minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is invalid: must be >= {minimum}")
        return value

    return parse


positive_int = _whole_number_at_least(1)
nonnegative_int = _whole_number_at_least(0)


def assignments(items: Sequence[str] | None) -> dict[str, Any]:
    """``K=V`` options (``--set``, ``--problem-set``) as a mapping."""
    from metaswarm.tools.config import parse_assignment

    return dict(parse_assignment(item) for item in items or ())


def check_out_dir(out: Path, protected: Sequence[str], overwrite: bool) -> None:
    """Fail early, before any work, if ``out`` cannot take the results or would lose earlier ones."""
    from metaswarm.base.io import prepare_out_dir

    prepare_out_dir(out, files=protected)
    if not overwrite:
        for name in protected:
            if (out / name).exists():
                raise UsageError(f"--out {out}: already holds {name} from an earlier run; choose another directory or pass --overwrite")
