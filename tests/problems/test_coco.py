"""COCO's bbob suite: the problem, FE accounting against COCO's counter, the coco command, kill
and resume, COCO's data read by cocopp, runtime ECDFs."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from metaswarm.cli.main import main
from metaswarm_coco.bbob import FUNCTION_GROUPS, coco_problem, function_group
from metaswarm_coco.command import run_suite
from metaswarm_coco.ecdf import TARGETS, RunRuntimes, ecdf, runtimes
from metaswarm_coco.suite import CocoSuite, execute_coco_run, parse_algorithms, parse_indices, plan_suite

cocoex = pytest.importorskip("cocoex")


def small_suite(**kw):
    base = dict(algorithms=parse_algorithms(["cmaes"], "test"), dims=(2, 5), functions=(1, 8, 15), instances=(1, 2),
                budget_multiplier=200)
    base.update(kw)
    return CocoSuite(**base)


def coco_files(folder: Path) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): p.read_text() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_bbob_problem_is_cocoex(registry):
    p = registry.make_problem("bbob", function=8, instance=3, dim=5)
    _, raw = coco_problem(8, 3, 5)
    X = np.random.default_rng(1).uniform(-5, 5, (7, 5))
    assert np.array_equal(p.evaluate(X), np.array([raw(x) for x in X]))
    assert p.coco.evaluations == 7  # every row reaches cocoex, counted by it
    assert p.coco_id == "bbob_f008_i03_d05"
    assert p.optimum_cost == pytest.approx(raw(p.optimum_x), abs=1e-12)
    assert np.all(p.evaluate(X) > p.optimum_cost)


def test_bbob_pickles_by_its_parameters(registry):
    import pickle

    p = registry.make_problem("bbob", function=21, instance=2, dim=3)
    X = np.random.default_rng(2).uniform(-5, 5, (5, 3))
    q = pickle.loads(pickle.dumps(p))
    assert np.array_equal(q.evaluate(X), p.evaluate(X)) and q.optimum_cost == p.optimum_cost
    assert q.coco.evaluations == 5  # a fresh cocoex problem, not the original's counter


def test_bbob_rejects_bad_parameters(registry):
    from metaswarm import ConfigError

    for bad in ({"function": 25}, {"dim": 7}, {"instance": 0}):
        with pytest.raises(ConfigError):
            registry.make_problem("bbob", **bad)


def test_function_groups_cover_bbob():
    assert sorted(f for g in FUNCTION_GROUPS.values() for f in g) == list(range(1, 25))
    assert function_group(10) == "ill-conditioned" and function_group(24) == "weakly structured"


def test_observed_run_counts_exactly_what_coco_counts():
    suite = small_suite(functions=(15,), instances=(1,), dims=(5,), budget_multiplier=157 / 5)
    task = plan_suite(suite)[0]
    payload = execute_coco_run(task)
    result, metrics = payload["result"], payload["metrics"]
    assert result["evaluations"] == metrics["coco_evaluations"] == 157  # Rastrigin is not solved in 157 FEs
    info = next(v for k, v in metrics["coco_data"].items() if k.endswith(".info"))
    assert info.strip().endswith("1:157|" + info.strip().rsplit("|", 1)[1])  # COCO's own count in its index


@pytest.mark.parametrize("text, expected", [("1-3,5", (1, 2, 3, 5)), ([2, 3], (2, 3)), (4, (4,)), ("2, 2", (2,))])
def test_parse_indices(text, expected):
    assert parse_indices(text, "x") == expected


@pytest.mark.parametrize("argv, message", [
    (["coco", "cmaes", "--dims", "7"], "--dims: 7 is not available"),
    (["coco", "cmaes", "--functions", "0-3"], "0-3 is outside 1-24"),
    (["coco", "no_such_algorithm"], "no_such_algorithm"),
    (["coco"], "give at least one ALGORITHM"),
    (["coco", "cmaes", "cmaes"], "appears twice"),
    (["coco", "cmaes", "--budget-multiplier", "1e20"], "--budget-multiplier 1e+20 is invalid: must be > 0 and at most 1e+09"),
    (["coco", "cmaes", "--budget-multiplier", "0"], "--budget-multiplier 0 is invalid: must be > 0"),
])
def test_coco_command_rejects_bad_input(argv, message, capsys, tmp_path):
    assert main(argv + ["--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_coco_output_opens_in_cocopp(tmp_path):
    pytest.importorskip("cocopp")
    suite = small_suite(algorithms=parse_algorithms(["cmaes", "jade"], "test"), instances=(1, 2, 3))
    report = run_suite(suite, tmp_path / "o", workers=1, cocopp=False, progress=False)
    text = report.read_text()
    assert "(equal)" in text and "![runtime ECDFs, d = 5](figures/ecdf-d05.png)" in text
    assert (tmp_path / "o" / "figures" / "ecdf-d02.png").stat().st_size > 0
    from cocopp.pproc import DataSetList

    for alg in ("cmaes", "jade"):
        datasets = DataSetList(str(tmp_path / "o" / "coco" / alg))
        assert sorted((ds.funcId, ds.dim) for ds in datasets) == sorted((f, d) for f in (1, 8, 15) for d in (2, 5))
        for ds in datasets:
            assert sorted(ds.instancenumbers) == [1, 2, 3] and ds.algId == alg
            assert np.all(ds.maxevals <= 200 * ds.dim)
    # cmaes solves the sphere in every instance: COCO's data says so too
    sphere = [ds for ds in DataSetList(str(tmp_path / "o" / "coco" / "cmaes")) if ds.funcId == 1]
    assert all(np.isfinite(ds.detERT([1e-8])[0]) for ds in sphere)


@pytest.mark.slow
def test_coco_resumes_after_a_kill_with_the_uninterrupted_data(tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "metaswarm.cli.main", "coco", "cmaes", "pso", "--dims", "2,5", "--functions", "1-4",
           "--instances", "1-3", "--budget-multiplier", "200", "--out", str(out), "--workers", "1", "--no-cocopp"]
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    records = out / "records"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if records.exists() and len(list(records.rglob("run-*.json"))) >= 5:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the suite ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    done = len(list(records.rglob("run-*.json")))
    assert 5 <= done < 48 and not (out / "REPORT.md").exists()
    p = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    assert f"{done} reused" in p.stdout
    full = tmp_path / "full"
    suite = small_suite(algorithms=parse_algorithms(["cmaes", "pso"], "test"), functions=(1, 2, 3, 4),
                        instances=(1, 2, 3))
    run_suite(suite, full, workers=1, cocopp=False, progress=False)
    for alg in ("cmaes", "pso"):
        assert coco_files(out / "coco" / alg) == coco_files(full / "coco" / alg)


def test_existing_records_need_resume(tmp_path, capsys):
    suite = small_suite(functions=(1,), instances=(1,), dims=(2,))
    run_suite(suite, tmp_path, workers=1, cocopp=False, progress=False)
    assert main(["coco", "cmaes", "--dims", "2", "--functions", "1", "--instances", "1", "--budget-multiplier", "200",
                 "--out", str(tmp_path), "--no-cocopp"]) == 2
    assert "--resume" in capsys.readouterr().err


# ------------------------------------------------------------------------------------- ECDFs
@settings(max_examples=60)
@given(st.lists(st.floats(-3, 5), min_size=1, max_size=30), st.floats(-100, 100))
def test_runtimes_are_first_hits(log_precisions, f_opt):
    best = f_opt + 10.0 ** np.minimum.accumulate(np.asarray(log_precisions))
    fes = np.arange(1, best.size + 1) * 10
    rt = runtimes(fes, best, f_opt)
    for t, r in zip(TARGETS, rt):
        hits = np.nonzero(best - f_opt <= t)[0]
        assert (r == fes[hits[0]]) if hits.size else np.isinf(r)
    assert np.all(np.diff(np.where(np.isinf(rt), 1e300, rt)) >= 0)  # harder targets never take fewer FEs


def test_ecdf_counts_run_target_pairs():
    a = RunRuntimes("x", 1, 2, 1, "separable", 100, np.array([2.0, 10.0, np.inf]))
    b = RunRuntimes("x", 1, 2, 2, "separable", 100, np.array([4.0, np.inf, np.inf]))
    assert ecdf([a, b], np.array([0.5, 1.0, 2.0, 5.0, 1e9])).tolist() == [0, 1 / 6, 2 / 6, 3 / 6, 3 / 6]


def test_a_suite_file_has_the_flag_s_budget_limit(tmp_path, capsys):
    suite = tmp_path / "s.toml"
    suite.write_text('algorithms = ["cmaes"]\ndims = [2]\nfunctions = [1]\ninstances = [1]\nbudget_multiplier = 1e12\n')
    assert main(["coco", "--suite", str(suite), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "budget_multiplier 1e+12 is invalid: must be > 0 and at most 1e+09" in err and len(err.strip().splitlines()) == 1
