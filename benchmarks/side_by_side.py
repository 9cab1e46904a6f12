"""Timing a benchmark's cases in this checkout and in another one, side by side.

A benchmark script that offers ``--against TREE`` also answers ``--serve-cases``: it then prints
one JSON line, ``{case: digest of its result}``, and for each case name read from standard input
the CPU seconds per call of that case, until standard input closes. :func:`interleaved` starts
that script once per tree (its package first on the path) and times every case in one tree and
then in the other, in alternating order, so that a shared machine's slow drifts touch both alike.
"""

from __future__ import annotations

import hashlib
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

#: The checkout this module belongs to.
HERE = Path(__file__).resolve().parent.parent


def is_checkout(root: Path) -> bool:
    """Whether ``root`` looks like a checkout of this project: it has the core and the UCAV problem
    packages (a folder without ``__init__.py`` would let this checkout's package stand in)."""
    return all((root / package / "__init__.py").is_file() for package in ("metaswarm", "problems/metaswarm_ucav"))


def tree_environment(root: Path) -> dict[str, str]:
    """The environment that puts the package of the checkout ``root`` first on the path."""
    return dict(os.environ, PYTHONPATH=os.pathsep.join(str(root / d) for d in ("", "plugins", "problems")))


def interleaved(script: Path, other: Path, rounds: int) -> tuple[dict[str, dict[str, list[float]]], bool]:
    """CPU seconds per call of every case ``script --serve-cases`` offers, in this tree and in
    ``other``: one worker process per tree, each case timed in one tree and then in the other (in
    alternating order) while the other worker waits, ``rounds`` rounds over every case. Returns
    ``{"this" | "other": {case: [seconds per round]}}`` and whether both trees give the same
    digests in every case."""
    workers = {}
    try:
        for label, root in (("this", HERE), ("other", other.resolve())):
            workers[label] = subprocess.Popen([sys.executable, str(Path(script).resolve()), "--serve-cases"],
                                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=root,
                                              env=tree_environment(root))
        digests = {}
        for label, w in workers.items():
            first = w.stdout.readline()
            if not first:
                raise RuntimeError(f"the {label} tree's worker stopped before it started (exit {w.wait()})")
            digests[label] = json.loads(first)
        cases = list(digests["this"])
        times = {label: {case: [] for case in cases} for label in workers}
        for r in range(rounds):
            for i, case in enumerate(cases):
                for label in (("this", "other") if (r + i) % 2 == 0 else ("other", "this")):
                    w = workers[label]
                    w.stdin.write(case + "\n")
                    w.stdin.flush()
                    answer = w.stdout.readline()
                    if not answer:
                        raise RuntimeError(f"the {label} tree's worker stopped (exit {w.wait()})")
                    times[label][case].append(json.loads(answer))
    finally:
        for w in workers.values():
            w.stdin.close()
            w.wait(timeout=60)
    return times, digests["this"] == digests["other"]


def spread(ratios: list[float]) -> str:
    """``median×  q1–q3×`` of per-round ratios."""
    q1, _, q3 = statistics.quantiles(sorted(ratios), n=4)
    return f"{statistics.median(ratios):>5.2f}×  {q1:.2f}–{q3:.2f}×"


def serve(cases: dict) -> int:
    """The worker's side (``--serve-cases``), for ``cases = {name: (call, calls per timing)}``,
    each call returning an array: the digests of every case's result as one JSON line, then for
    each case name read from standard input the CPU seconds per call of that case (one call to
    warm the caches, then its calls timed), until standard input closes."""
    print(json.dumps({name: hashlib.sha256(call().tobytes()).hexdigest() for name, (call, _) in cases.items()}),
          flush=True)
    for line in sys.stdin:
        call, reps = cases[line.strip()]
        call()
        c0 = time.process_time()
        for _ in range(reps):
            call()
        print(json.dumps((time.process_time() - c0) / reps), flush=True)
    return 0


def against(parser, other: Path, rounds: int | None, report) -> int:
    """``--against other``: refused through ``parser`` (exit 2) unless ``other`` is a checkout of
    this project; else prints ``report(other, rounds)``'s lines (``rounds`` default 21, at least
    4) and returns 0 if both trees gave the same results, 1 if not or if a tree's worker stopped
    (said in one line: a tree too old for the script's cases, say)."""
    if not is_checkout(other):
        parser.error(f"--against {other}: not a checkout of this project (no metaswarm/ and problems/metaswarm_ucav/ packages)")
    try:
        lines, same = report(other, max(4, rounds or 21))
    except RuntimeError as stopped:
        print(f"{parser.prog}: --against {other}: {stopped}", file=sys.stderr)
        return 1
    print("\n".join(lines))
    return 0 if same else 1
