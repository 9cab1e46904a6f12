"""A third-party package written only from docs/writing-a-plugin.md registers and runs.

The test extracts the files the guide shows, builds and installs the package into a
temporary directory with pip, and uses it through the real console entry point.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

#: installs packages or runs another checkout: the slow tier (tests/README.md)
pytestmark = pytest.mark.slow

GUIDE = Path(__file__).resolve().parents[2] / "docs" / "writing-a-plugin.md"
FILE_BLOCK = re.compile(r"File `([^`]+)`:\s*\n\s*```[a-z]*\n(.*?)\n```", re.S)


def guide_files() -> dict[str, str]:
    files = dict(FILE_BLOCK.findall(GUIDE.read_text(encoding="utf-8")))
    assert {"pyproject.toml", "metaswarm_gauss/__init__.py"} <= set(files), "the guide lost its package files"
    return files


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    src = tmp_path_factory.mktemp("metaswarm-gauss")
    for rel, text in guide_files().items():
        path = src / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text + "\n", encoding="utf-8")
    target = tmp_path_factory.mktemp("site")
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation", "--no-index",
         "--target", str(target), str(src)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    env = dict(os.environ, PYTHONPATH=str(target) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return env


def metaswarm(env, *args):
    return subprocess.run([sys.executable, "-m", "metaswarm.cli.main", *args], capture_output=True, text=True, env=env, timeout=120)


def test_guide_package_appears_in_list(installed):
    proc = metaswarm(installed, "list", "--json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    by_name = {r["name"]: r for kind in data.values() for r in kind}
    for name in ("gauss", "gaussian_walk", "tilted_bowl"):
        assert by_name[name]["plugin"] == "gauss"
        assert by_name[name]["distribution"] == "metaswarm-gauss 0.1.0"
    assert "random_search" in by_name  # the built-ins are still there


def test_guide_package_runs(installed):
    proc = metaswarm(installed, "run", "--problem", "tilted_bowl", "--algorithm", "gauss", "--set", "sigma=0.05",
                     "--evaluations", "2000", "--seed", "1", "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert result["evaluations"] == 2000 and result["best_cost"] < 0.5
    bad = metaswarm(installed, "run", "--problem", "tilted_bowl", "--algorithm", "gauss", "--set", "sigma=2")
    assert bad.returncode == 2 and "sigma = 2" in bad.stderr


def test_guide_operator_composes_in_a_run_file(installed, tmp_path):
    f = tmp_path / "run.toml"
    f.write_text('seed = 3\n[problem]\nname = "tilted_bowl"\n[algorithm]\nlabel = "walk"\npopulation_size = 10\n'
                 '[[algorithm.phases]]\nsteps = [{ operator = "gaussian_walk", sigma = 0.02 }, "reflect", "evaluate"]\n'
                 '[termination]\niterations = 50\n')
    proc = metaswarm(installed, "run", "--config", str(f), "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["evaluations"] == 10 + 10 * 50


def test_guide_conformance_snippet_passes(installed):
    code = ("from metaswarm.registry import get_registry\n"
            "from metaswarm.testing import check_algorithm, check_operator, check_problem\n"
            "from metaswarm_gauss import GaussianWalk, TiltedBowl\n"
            "check_operator(GaussianWalk)\ncheck_algorithm(get_registry().algorithm('gauss'))\ncheck_problem(TiltedBowl(3))\nprint('ok')\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=installed, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr


def test_guide_conformance_tests_pass_one_per_object_and_check(installed, tmp_path):
    """The guide's tests/test_conformance.py, run by pytest as a third party would."""
    test_file = tmp_path / "test_guide_conformance.py"
    test_file.write_text(guide_files()["tests/test_conformance.py"] + "\n", encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rA", str(test_file)],
                          capture_output=True, text=True, env=installed, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    passed = re.findall(r"^PASSED \S+::test_conformance\[(\S+)\]$", proc.stdout, re.M)
    assert {"gaussian_walk-check_survives_no_finite_cost", "gaussian_walk-check_randomness_from_ctx_rng",
            "gauss-check_fe_budget_exact", "gauss-check_params_consumed", "TiltedBowl-check_optimum_not_beaten"} <= set(passed)
    from metaswarm.testing._checks import checks_for

    expected = (len(checks_for("operator", frozenset({"stochastic", "has_params"})))
                + len(checks_for("algorithm", frozenset({"has_params", "population_size", "reading_sets"})))
                + len(checks_for("problem", frozenset({"known_optimum"}))))
    assert len(passed) == len(set(passed)) == expected
