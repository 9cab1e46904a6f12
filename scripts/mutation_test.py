"""Mutation testing of metaswarm with mutmut 3 (not part of CI: it takes a long time).

mutmut mutates the modules it finds under the folder it runs in, so this script lays out a
flat copy of the sources (``metaswarm/``, every plugin and problem package, ``tests/``) in a
work folder, writes the mutmut configuration there and runs ``mutmut run``; the mutated
copies then shadow the installed (editable) packages. Results stay in the work folder:
``mutmut results`` / ``mutmut show NAME`` there, or ``--report`` here.

    pip install -e ".[dev]"
    python scripts/mutation_test.py --sample 1500 --seed 1  # a random sample of the scope (MUTATE)
    python scripts/mutation_test.py                         # every mutant (hours on two cores)
    python scripts/mutation_test.py --only "metaswarm/termination.py" --max-children 1
    python scripts/mutation_test.py --rerun --survivors     # after adding tests
    python scripts/mutation_test.py --report --diffs build/mutation/not-killed.md

Tests marked ``dask`` (a Dask cluster or client) are left out: in mutmut's forked workers they
can hang until the wall-clock timeout, which would count a hang as a kill.

See docs/mutation-testing.md.
"""

from __future__ import annotations

import argparse
import random
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Packages copied into the work folder (as top-level packages, the names the tests import).
PACKAGES = {
    "metaswarm": ROOT / "metaswarm",
    **{p.name: p for p in sorted((ROOT / "plugins").glob("metaswarm_*")) if p.is_dir()},
    **{p.name: p for p in sorted((ROOT / "problems").glob("metaswarm_*")) if p.is_dir()},
}
#: What is mutated (glob patterns in the flat layout; ``*`` also matches ``/``): all of the core
#: ``metaswarm/`` (with the command line, the experiment runner and the conformance suite), every
#: algorithm plugin of ``plugins/``, the benchmark functions and the UCAV cost.
MUTATE = [
    "metaswarm/*.py",
    "metaswarm_standard/*.py",
    "metaswarm_pso/*.py",
    "metaswarm_pio/*.py",
    "metaswarm_de/*.py",
    "metaswarm_cmaes/*.py",
    "metaswarm_benchmarks/*.py",
    "metaswarm_ucav/cost.py",
]
#: ``python -m metaswarm``'s two lines, and the hook specifications (signatures without bodies).
SKIP = ["metaswarm/__main__.py", "metaswarm/hookspecs.py"]
#: Every test file: mutmut runs, for each mutant, only the tests that reach the function it
#: changed (found by running them once), fastest first, stopping at the first failure.
TESTS = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests").glob("test_*.py"))
#: Folders the tests read besides the packages (copied next to them; the tests themselves first).
COPIED = ("tests", "examples", "docs", "benchmarks", "scripts", ".ci")
#: Top-level names of the scopes the report counts separately.
SCOPES = {
    "metaswarm/ core": ("metaswarm.",),
    "metaswarm/testing/": ("metaswarm.testing.",),
    "metaswarm/experiments/": ("metaswarm.experiments.",),
    "algorithm plugins": tuple(f"{n}." for n in ("metaswarm_standard", "metaswarm_pso", "metaswarm_pio", "metaswarm_de", "metaswarm_cmaes")),
    "benchmark problems": ("metaswarm_benchmarks.",),
    "metaswarm_ucav/cost.py": ("metaswarm_ucav.cost.",),
}


def scope_of(name: str) -> str:
    """The report's scope of a mutant name (the most specific prefix that matches)."""
    best = ""
    for scope, prefixes in SCOPES.items():
        for prefix in prefixes:
            if name.startswith(prefix) and len(prefix) > len(best):
                best, found = prefix, scope
    return found if best else "other"


def _toml_list(items) -> str:
    return "[" + ", ".join(f'"{i}"' for i in items) + "]"


def prepare(work: Path, only: list[str] | None) -> None:
    work.mkdir(parents=True, exist_ok=True)
    for name, src in PACKAGES.items():
        dst = work / name
        if dst.exists():
            shutil.rmtree(dst)
        shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    for folder in COPIED:
        if (work / folder).exists():
            shutil.rmtree(work / folder)
        shutil.copytree(ROOT / folder, work / folder, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy2(ROOT / "README.md", work / "README.md")
    tests = [t for t in TESTS if (ROOT / t).exists()]
    mutate = only or MUTATE
    (work / "pyproject.toml").write_text(
        "[tool.mutmut]\n"
        f"source_paths = {_toml_list(sorted({m.split('/')[0] for m in mutate}))}\n"
        f"only_mutate = {_toml_list(mutate)}\n"
        f"do_not_mutate = {_toml_list(SKIP)}\n"
        f"pytest_add_cli_args_test_selection = {_toml_list(tests)}\n"
        'pytest_add_cli_args = ["-p", "no:cacheprovider", "-p", "no:randomly", "-q", "-m", "not dask"]\n'
        f"also_copy = {_toml_list([*COPIED[1:], 'README.md'])}\n"
        "use_git_change_detection = false\n"
        "\n[tool.pytest.ini_options]\n"
        'filterwarnings = ["error::metaswarm.registry.manager.PluginLoadWarning"]\n'
        'markers = ["slow: long-running tests", "dask: starts a Dask cluster"]\n',
        encoding="utf-8",
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=ROOT / "build" / "mutation", help="work folder (default build/mutation)")
    ap.add_argument("--only", action="append", help="mutate only these glob patterns (repeatable), e.g. metaswarm/termination.py")
    ap.add_argument("--max-children", type=int, default=2, help="mutants tested in parallel (default 2)")
    ap.add_argument(
        "--sample", type=int, metavar="N",
        help="test a simple random sample of N of the generated mutants (drawn with --seed) instead of all of them",
    )
    ap.add_argument("--seed", type=int, default=0, help="seed of --sample's draw (default 0)")
    ap.add_argument("--report", action="store_true", help="print the score and the survivors of the last run, run nothing")
    ap.add_argument(
        "--rerun", action="store_true",
        help="test again, against the current sources and tests, every mutant of the last run that was not killed",
    )
    ap.add_argument(
        "--survivors", action="store_true",
        help="with --rerun: only the mutants that survived or had no tests (not those never checked)",
    )
    ap.add_argument("--match", action="append", help="with --rerun: only mutants whose name contains this text (repeatable)")
    ap.add_argument("--diffs", type=Path, metavar="FILE", help="with --report: write every mutant not killed, with its change, to FILE")
    args = ap.parse_args(argv)
    mutmut = [sys.executable, "-m", "mutmut"]
    if args.report:
        return report(args.work, mutmut, args.diffs)
    if args.rerun:
        previous = _statuses(args.work, mutmut)
        skip = KILLED + (("not checked",) if args.survivors else ())
        again = [name for status, name in previous if status not in skip]
        if args.match:
            again = [name for name in again if any(m in name for m in args.match)]
        if not again:
            print("nothing to test again")
            return report(args.work, mutmut, args.diffs)
        # a changed configuration (tests, pytest options) makes mutmut forget its verdicts: keep
        # them, so that a mutant killed before and not tested again still counts as killed
        (args.work / "previous.txt").write_text("".join(f"{st}:{name}\n" for st, name in previous), encoding="utf-8")
        prepare(args.work, args.only)
    else:
        prepare(args.work, args.only)
        again = []
        if args.sample:
            again = draw_sample(args.work, mutmut, args.sample, args.seed)
    code = subprocess.call([*mutmut, "run", "--max-children", str(args.max_children), *again], cwd=args.work)
    if code:
        return code
    return report(args.work, mutmut, args.diffs)


def draw_sample(work: Path, mutmut: list[str], n: int, seed: int) -> list[str]:
    """Generate the mutants and collect which tests reach what, then draw ``n`` names at random.

    ``mutmut run`` with a name that matches nothing generates the mutants and runs the tests once
    (the stats it keeps for the real run), then stops; the sample is drawn from the names it made.
    """
    subprocess.run([*mutmut, "run", "--max-children", "1", "__draw_sample_first__"], cwd=work, capture_output=True)
    names = sorted(name for _, name in _statuses(work, mutmut))
    if not names:
        raise SystemExit("mutmut generated no mutants: see `python -m mutmut run` in " + str(work))
    sample = sorted(random.Random(seed).sample(names, min(n, len(names))))
    (work / "sample.txt").write_text("\n".join(sample) + "\n", encoding="utf-8")
    print(f"testing a random sample of {len(sample)} of {len(names)} mutants (seed {seed}; names in {work / 'sample.txt'})")
    return sample


KILLED = ("killed", "timeout", "segfault")


def _statuses(work: Path, mutmut: list[str]) -> list[tuple[str, str]]:
    """``(status, mutant name)`` of every mutant of the last run in ``work`` (of its sample, if drawn)."""
    if not (work / "mutants").exists():
        return []
    out = subprocess.run([*mutmut, "results", "--all", "true"], cwd=work, capture_output=True, text=True)
    pairs = []
    for line in out.stdout.splitlines():
        if ":" in line:
            name, status = (s.strip() for s in line.rsplit(":", 1))
            pairs.append((status, name))
    previous = work / "previous.txt"
    if previous.exists():
        before = dict(line.split(":", 1)[::-1] for line in previous.read_text(encoding="utf-8").splitlines() if line)
        pairs = [(before.get(name, status) if status == "not checked" else status, name) for status, name in pairs]
    sample = work / "sample.txt"
    if sample.exists():
        drawn = set(sample.read_text(encoding="utf-8").split())
        pairs = [(status, name) for status, name in pairs if name in drawn]
    return pairs


def report(work: Path, mutmut: list[str], diffs: Path | None = None) -> int:
    """Print the counts per status and per scope, the score over the checked mutants (with a 95 %
    Wilson interval when a sample was tested) and every mutant not killed."""
    pairs = _statuses(work, mutmut)
    counts: dict[str, int] = {}
    by_scope: dict[str, list[int]] = {}
    for status, name in pairs:
        counts[status] = counts.get(status, 0) + 1
        if status != "not checked":
            row = by_scope.setdefault(scope_of(name), [0, 0])
            row[0] += 1
            row[1] += status in KILLED
    checked = sum(v for k, v in counts.items() if k != "not checked")
    killed = sum(counts.get(k, 0) for k in KILLED)
    print(", ".join(f"{k}: {v}" for k, v in sorted(counts.items())))
    sampled = (work / "sample.txt").exists()
    for scope, (n, k) in sorted(by_scope.items()):
        print(f"  {scope:<24} {k:>5}/{n:<5} killed = {100 * k / n:5.1f} %")
    if checked:
        line = f"score: {killed}/{checked} checked mutants killed = {100 * killed / checked:.1f} %"
        if sampled:
            from metaswarm.experiments.stats import wilson_interval

            lo, hi = wilson_interval(killed, checked)
            line += f" (95 % interval over all mutants {100 * lo:.1f}-{100 * hi:.1f} %)"
        print(line)
    rest = [(status, name) for status, name in pairs if status not in KILLED and status != "not checked"]
    for status, name in rest:
        print(f"{status:>12}  {name}")
    if diffs is not None:
        with diffs.open("w", encoding="utf-8") as out:
            for status, name in rest:
                shown = subprocess.run([*mutmut, "show", name], cwd=work, capture_output=True, text=True).stdout
                change = [ln for ln in shown.splitlines() if ln[:1] in "+-" and not ln.startswith(("+++", "---"))]
                out.write(f"## {name} ({status})\n" + "\n".join(change) + "\n\n")
        print(f"changes of the {len(rest)} mutants not killed: {diffs}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
