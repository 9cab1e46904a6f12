"""The benchmark's plain-sampling cost (``benchmarks/ucav_sampled_baseline.py``) gives, bit for bit,
the costs of the commit it reproduces: that commit's own ``metaswarm`` and ``metaswarm_ucav``
are extracted from the git history and run in a subprocess on the same paths. Skipped when the
history (or git) is not there, as in a source distribution or a shallow clone."""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

import numpy as np
import pytest

from metaswarm_ucav.scenario import BUNDLED, bundled_scenario

from test_ucav_cost import random_paths

#: installs packages or runs another checkout: the slow tier (tests/README.md)
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
#: The commit whose ``problems/metaswarm_ucav/cost.py`` the baseline reproduces (its docstring).
COMMIT = "66c42e4c74e1a9a5631dc31ad0a0d340b53a87dd"
STEPS = (0.5, 0.1)

OLD_COSTS = """
import sys
import numpy as np
import metaswarm_ucav.cost as cost
from metaswarm_ucav.scenario import bundled_scenario

assert cost.__file__.startswith(sys.argv[3]), cost.__file__      # the commit's code, not today's
paths = np.load(sys.argv[1], allow_pickle=False)
out = {}
for case in paths.files:
    model = cost.CostModel(bundled_scenario(case))
    out[f"{case}/z_limits"] = np.array([model.z_min, model.z_max])
    for step in (0.5, 0.1):
        terms = model.terms(paths[case], step)
        for key in cost.TERM_KEYS:
            out[f"{case}/{step}/{key}"] = np.asarray(getattr(terms, key))
np.savez(sys.argv[2], **out)
"""


def commit_tree(destination: Path) -> Path | None:
    """``metaswarm/`` and ``problems/metaswarm_ucav/`` of :data:`COMMIT` under ``destination``, or
    ``None`` when git or the commit is not available."""
    git = shutil.which("git")
    if git is None:
        return None
    found = subprocess.run([git, "-C", str(ROOT), "cat-file", "-e", f"{COMMIT}^{{commit}}"], capture_output=True)
    if found.returncode != 0:
        return None
    archive = subprocess.run([git, "-C", str(ROOT), "archive", "--format=tar", COMMIT, "metaswarm",
                              "problems/metaswarm_ucav"], capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(destination, filter="data")
    return destination


def commit_costs(tmp_path: Path, paths: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    tree = commit_tree(tmp_path / "tree")
    if tree is None:
        pytest.skip(f"the git history with commit {COMMIT[:7]} is not available")
    np.savez(tmp_path / "paths.npz", **paths)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tree), str(tree / "problems")]),
           "PYTHONDONTWRITEBYTECODE": "1"}
    subprocess.run([sys.executable, "-c", OLD_COSTS, str(tmp_path / "paths.npz"), str(tmp_path / "costs.npz"),
                    str(tree)], cwd=tmp_path, env=env, check=True, capture_output=True, timeout=300)
    with np.load(tmp_path / "costs.npz", allow_pickle=False) as costs:
        return {key: costs[key] for key in costs.files}


def baseline_module():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import ucav_sampled_baseline
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return ucav_sampled_baseline


def test_the_baseline_names_the_commit_it_reproduces():
    assert COMMIT in baseline_module().__doc__


@pytest.mark.slow
def test_the_baseline_gives_the_costs_of_its_commit(tmp_path):
    baseline = baseline_module()
    # paths across the altitude limits (many cut the terrain) and near the straight line S–T
    paths = {case: np.concatenate([random_paths(bundled_scenario(case), 40, 6, seed),
                                   random_paths(bundled_scenario(case), 20, 6, seed + 1, spread=3.0)])
             for seed, case in enumerate(BUNDLED)}
    expected = commit_costs(tmp_path, paths)
    compared = under = 0
    for case, W in paths.items():
        model = baseline.CostModel(bundled_scenario(case))
        # Z_min/Z_max come from the scenario, today's (a few ulp apart: Eq. 1 with hypot); this
        # compares the baseline's code, so both get the commit's limits
        model.z_min, model.z_max = expected[f"{case}/z_limits"].tolist()
        for step in STEPS:
            terms = model.terms(W, step)
            for key in baseline.TERM_KEYS:
                ours, theirs = np.asarray(getattr(terms, key)), expected[f"{case}/{step}/{key}"]
                assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs), (case, step, key)
                compared += 1
            under += int((terms.L_under > 0).sum())
    assert compared == len(expected) - len(BUNDLED) == len(BUNDLED) * len(STEPS) * len(baseline.TERM_KEYS)
    assert under > 0                     # the collision term was exercised, not only zeros
