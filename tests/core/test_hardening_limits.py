"""Limits up front: the work of a command is sized from its options before any work, and every
environment variable the project reads is validated."""

import time

import pytest

from metaswarm.base.errors import ConfigError, LimitError
from metaswarm.base.limits import check_environment
from metaswarm.tools.sizing import (WORKER_PROCESS_BYTES, coco_work, count_work, experiment_work, index_ranges,
                                   interval_work, sample_work, worker_work)


def test_a_huge_range_is_refused_before_it_is_expanded():
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match=r"--instances '1-1000000000000' is invalid: 1-1000000000000 is outside 1-10000"):
        index_ranges("1-1000000000000", "--instances", high=10_000)
    assert time.perf_counter() - t0 < 1.0  # refused without making the range (a correctness check, not a speed target)
    assert index_ranges("1-3, 7,2", "--functions", high=24) == (1, 2, 3, 7)
    for bad, words in [("3-1", "empty"), ("0", "outside"), ("a", "numbers and ranges"), ("", "numbers and ranges"),
                       ("1" * 30, "numbers and ranges")]:
        with pytest.raises(ConfigError, match=words):
            index_ranges(bad, "--instances", high=10_000)


def test_run_counts_obey_metaswarm_max_runs(monkeypatch):
    monkeypatch.setenv("METASWARM_MAX_RUNS", "100")
    assert coco_work(2, (2, 3), tuple(range(1, 6)), (1, 2, 3, 4, 5)) == 100
    with pytest.raises(LimitError, match="the coco suite plans 120 runs, over the limit of 100; .*METASWARM_MAX_RUNS"):
        coco_work(2, (2, 3), tuple(range(1, 7)), (1, 2, 3, 4, 5))
    with pytest.raises(LimitError, match="--frames 101: .*over the limit of 100"):
        count_work(101, "--frames")
    with pytest.raises(ConfigError, match="--frames 0 is invalid"):
        count_work(0, "--frames")


def test_intervals_and_steps_are_sized_before_the_work(monkeypatch):
    monkeypatch.setenv("METASWARM_MAX_RUNS", "1000")
    assert interval_work(10.0, "--replan-every", span=95.0) == 10
    with pytest.raises(LimitError, match="--replan-every"):
        interval_work(0.01, "--replan-every", span=100.0)
    for bad in (0, -1.0, float("nan"), float("inf"), True, "5"):
        with pytest.raises(ConfigError, match="must be a finite number > 0"):
            interval_work(bad, "--replan-every", span=100.0)
    with pytest.raises(ConfigError, match="too small"):
        interval_work(1e-320, "--replan-every", span=1e300)
    monkeypatch.setenv("METASWARM_MAX_MEMORY_MB", "1")
    assert sample_work(1.0, "--sample-step", length=100.0) == 101
    with pytest.raises(LimitError, match=r"--sample-step 1e-06: the samples .* METASWARM_MAX_MEMORY_MB"):
        sample_work(1e-6, "--sample-step", length=100.0)


def test_an_experiment_is_sized_from_its_file(tmp_path, monkeypatch):
    from metaswarm.experiments import load_experiment

    spec = tmp_path / "e.toml"
    spec.write_text('runs = 30\nquick_runs = 2\n[[problems]]\nname = "sphere"\n[[problems]]\nname = "ackley"\n'
                    '[[algorithms]]\nname = "pso"\n[termination]\niterations = 2\n')
    experiment = load_experiment(spec)
    assert experiment_work(experiment) == 60 and experiment_work(experiment, quick=True) == 4
    monkeypatch.setenv("METASWARM_MAX_RUNS", "50")
    with pytest.raises(LimitError, match="plans 60 runs, over the limit of 50"):
        experiment_work(experiment)


@pytest.mark.parametrize("name, value, words", [
    ("METASWARM_MAX_RUNS", "many", "METASWARM_MAX_RUNS='many' is invalid: must be a whole number"),
    ("METASWARM_MAX_MEMORY_MB", "0", "METASWARM_MAX_MEMORY_MB=0 is invalid: must be >= 1"),
    ("METASWARM_PROGRESS_SECONDS", "soon", "METASWARM_PROGRESS_SECONDS='soon' is invalid"),
    ("METASWARM_PROGRESS_SECONDS", "-1", "METASWARM_PROGRESS_SECONDS='-1' is invalid"),
    ("METASWARM_PROGRESS_SECONDS", "nan", "METASWARM_PROGRESS_SECONDS='nan' is invalid"),
    ("METASWARM_ALLOW_MODULES", "good, os;rm", "'os;rm' is not a module name"),
    ("METASWARM_DISABLE_PLUGINS", "pso, $(rm)", "'\\$\\(rm\\)' is not a plugin name"),
    ("METASWARM_MAX_RUN", "5", "METASWARM_MAX_RUN is not one metaswarm reads \\(did you mean METASWARM_MAX_RUNS\\?\\)"),
])
def test_every_environment_variable_is_validated(name, value, words):
    with pytest.raises(ConfigError, match=words):
        check_environment({name: value})


def test_valid_environments_pass():
    check_environment({"METASWARM_MAX_RUNS": "10", "METASWARM_PROGRESS_SECONDS": "0.5", "PATH": "/bin",
                       "METASWARM_ALLOW_MODULES": "mymodel, pkg.models", "METASWARM_DISABLE_PLUGINS": "pso,metaswarm-x",
                       "METASWARM_MAX_INPUT_MB": ""})


def test_a_run_history_is_sized_from_its_budget(monkeypatch):
    from metaswarm.tools.sizing import HISTORY_BYTES_PER_ITERATION, history_work

    monkeypatch.setenv("METASWARM_MAX_MEMORY_MB", "1")
    assert history_work(None, None) == 0.0
    assert history_work(100, None) == 100 * HISTORY_BYTES_PER_ITERATION
    assert history_work(None, 4000, population_size=40) == 100 * HISTORY_BYTES_PER_ITERATION  # one point per 40 FEs
    assert history_work(50, 4000, population_size=40) == 50 * HISTORY_BYTES_PER_ITERATION    # the tighter budget
    with pytest.raises(LimitError, match=r"--iterations 20,000: the convergence history of the run \(20,000 "
                                         r"iterations\) needs about 1.83 MB of memory, over the limit of 1 MB"):
        history_work(20_000, 10**9, population_size=10)
    with pytest.raises(LimitError, match=r"--budget 100,000: the convergence history of a plan \(100,000 iterations\)"):
        history_work(None, 100_000, options=("", "--budget"), what="a plan")  # population unknown: one point per FE


def test_worker_processes_are_sized_by_their_memory(monkeypatch):
    monkeypatch.setenv("METASWARM_MAX_MEMORY_MB", "1024")
    fits = 1024 * 2**20 // WORKER_PROCESS_BYTES
    assert worker_work(fits, "--workers") == fits
    with pytest.raises(LimitError, match=rf"--workers {fits + 1}: the experiment on {fits + 1} worker processes needs "
                                         r"about .* over the limit of 1 GB; .*METASWARM_MAX_MEMORY_MB"):
        worker_work(fits + 1, "--workers", "the experiment")
    with pytest.raises(ConfigError, match="--workers 0 is invalid"):
        worker_work(0, "--workers")


@pytest.mark.parametrize("command", [["experiment", "{spec}"], ["reproduce"], ["coco", "pso"],
                                     ["run", "--problem", "sphere", "--algorithm", "pso"]])
def test_a_command_refuses_more_workers_than_memory_holds_before_any_work(command, tmp_path, capsys):
    from metaswarm.cli import main

    spec = tmp_path / "e.toml"
    spec.write_text('name = "e"\nruns = 2\n[termination]\nevaluations = 60\n[[problems]]\nname = "sphere"\n'
                    '[[algorithms]]\nname = "pso"\n')
    option = "--eval-workers" if command[0] == "run" else "--workers"
    out = tmp_path / "out"
    args = [a.format(spec=spec) for a in command] + [option, "100000"]
    if command[0] != "run":
        args += ["--out", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert f"{option} 100,000:" in err and "worker processes" in err and err.count("\n") == 1
    assert not out.exists()
