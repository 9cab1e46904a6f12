"""Mutation testing of metaswarm with mutmut 3 (not part of CI: it takes a long time).

mutmut mutates the modules it finds under the folder it runs in, so this script lays out a
flat copy of the sources (``metaswarm/``, every plugin and problem package, ``tests/``) in a
work folder, writes the mutmut configuration there and runs ``mutmut run``; the mutated
copies then shadow the installed (editable) packages. Results stay in the work folder:
``mutmut results`` / ``mutmut show NAME`` there, or ``--report`` here.

    pip install -e ".[dev]"
    python scripts/mutation_test.py                       # the default scope, see MUTATE
    python scripts/mutation_test.py --only "metaswarm/termination.py" --max-children 1
    python scripts/mutation_test.py --report              # score and surviving mutants

See docs/mutation-testing.md.
"""

from __future__ import annotations

import argparse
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
#: What is mutated: the core, the algorithm plugins and the UCAV cost (glob patterns, flat layout).
MUTATE = [
    "metaswarm/*.py",
    "metaswarm/testing/*.py",
    "metaswarm_standard/*.py",
    "metaswarm_pso/*.py",
    "metaswarm_pio/*.py",
    "metaswarm_de/*.py",
    "metaswarm_benchmarks/*.py",
    "metaswarm_ucav/cost.py",
]
#: Modules of the core outside this scope: the command line, run files, plotting and experiments
#: have their own (slower, end-to-end) tests.
SKIP = ["metaswarm/cli.py", "metaswarm/config.py", "metaswarm/plotting.py", "metaswarm/experiments/*", "metaswarm/io.py"]
#: The fast tests that pin the behaviour of that scope (each mutant runs those that reach it).
TESTS = [
    "tests/test_core_engine.py", "tests/test_core_misuse.py", "tests/test_core_termination.py",
    "tests/test_core_api.py", "tests/test_core_boundary.py",
    "tests/test_core_registry.py", "tests/test_alg_kernels.py", "tests/test_alg_algorithms.py",
    "tests/test_alg_properties.py", "tests/test_testing_suite.py", "tests/test_conformance.py",
    "tests/test_benchmarks.py", "tests/test_ucav_cost.py",
]


def _toml_list(items) -> str:
    return "[" + ", ".join(f'"{i}"' for i in items) + "]"


def prepare(work: Path, only: list[str] | None) -> None:
    work.mkdir(parents=True, exist_ok=True)
    for name, src in PACKAGES.items():
        dst = work / name
        if dst.exists():
            shutil.rmtree(dst)
        shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    for folder in ("tests", "examples", "docs"):
        if (work / folder).exists():
            shutil.rmtree(work / folder)
        shutil.copytree(ROOT / folder, work / folder, ignore=shutil.ignore_patterns("__pycache__"))
    tests = [t for t in TESTS if (ROOT / t).exists()]
    mutate = only or MUTATE
    (work / "pyproject.toml").write_text(
        "[tool.mutmut]\n"
        f"source_paths = {_toml_list(sorted({m.split('/')[0] for m in mutate}))}\n"
        f"only_mutate = {_toml_list(mutate)}\n"
        f"do_not_mutate = {_toml_list(SKIP)}\n"
        f"pytest_add_cli_args_test_selection = {_toml_list(tests)}\n"
        'pytest_add_cli_args = ["-p", "no:cacheprovider", "-p", "no:randomly", "-q"]\n'
        'also_copy = ["examples", "docs"]\n'
        "use_git_change_detection = false\n"
        "\n[tool.pytest.ini_options]\n"
        'filterwarnings = ["error::metaswarm.registry.PluginLoadWarning"]\n'
        'markers = ["slow: long-running tests (still part of the suite)"]\n',
        encoding="utf-8",
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=ROOT / "build" / "mutation", help="work folder (default build/mutation)")
    ap.add_argument("--only", action="append", help="mutate only these glob patterns (repeatable), e.g. metaswarm/termination.py")
    ap.add_argument("--max-children", type=int, default=2, help="mutants tested in parallel (default 2)")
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
    args = ap.parse_args(argv)
    mutmut = [sys.executable, "-m", "mutmut"]
    if not args.report:
        skip = KILLED + (("not checked",) if args.survivors else ())
        again = [name for status, name in _statuses(args.work, mutmut) if status not in skip] if args.rerun else []
        if args.match:
            again = [name for name in again if any(m in name for m in args.match)]
        if args.rerun and not again:
            print("nothing to test again")
            return report(args.work, mutmut)
        prepare(args.work, args.only)
        code = subprocess.call([*mutmut, "run", "--max-children", str(args.max_children), *again], cwd=args.work)
        if code:
            return code
    return report(args.work, mutmut)


KILLED = ("killed", "timeout", "segfault")


def _statuses(work: Path, mutmut: list[str]) -> list[tuple[str, str]]:
    """``(status, mutant name)`` of every mutant of the last run in ``work``."""
    if not (work / "mutants").exists():
        return []
    out = subprocess.run([*mutmut, "results", "--all", "true"], cwd=work, capture_output=True, text=True)
    pairs = []
    for line in out.stdout.splitlines():
        if ":" in line:
            name, status = (s.strip() for s in line.rsplit(":", 1))
            pairs.append((status, name))
    return pairs


def report(work: Path, mutmut: list[str]) -> int:
    """Print the counts per status, the score over the checked mutants and every one not killed."""
    pairs = _statuses(work, mutmut)
    counts: dict[str, int] = {}
    for status, _ in pairs:
        counts[status] = counts.get(status, 0) + 1
    checked = sum(v for k, v in counts.items() if k != "not checked")
    killed = sum(counts.get(k, 0) for k in KILLED)
    print(", ".join(f"{k}: {v}" for k, v in sorted(counts.items())))
    if checked:
        print(f"score: {killed}/{checked} checked mutants killed = {100 * killed / checked:.1f} %")
    for status, name in pairs:
        if status not in KILLED and status != "not checked":
            print(f"{status:>12}  {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
