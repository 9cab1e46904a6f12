"""Parallel evaluation inside one run gives the serial result, on processes, an executor or Dask."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import metaswarm as ms
from metaswarm.base.errors import ConfigError
from metaswarm.core.parallel import ParallelEvaluator


def shifted_sphere(X):
    return np.sum((X - 0.5) ** 2, axis=1)


@pytest.fixture(scope="module")
def ucav():
    return ms.get_registry().make_problem("ucav-case1")


def test_processes_give_the_serial_result():
    serial = ms.minimize(shifted_sphere, [(-3, 3)] * 5, algorithm="pppio", vectorized=True, iterations=8, seed=4,
                         population_size=21)
    parallel = ms.minimize(shifted_sphere, [(-3, 3)] * 5, algorithm="pppio", vectorized=True, iterations=8, seed=4,
                           population_size=21, workers=2)
    assert parallel == serial


def test_an_executor_gives_the_serial_result_on_ucav(ucav):
    opt = lambda: ms.get_registry().make_algorithm("pso", population_size=12)  # noqa: E731
    serial = opt().run(ucav, ms.MaxIterations(3), seed=2)
    with ThreadPoolExecutor(3) as pool:
        threaded = opt().run(ucav, ms.MaxIterations(3), seed=2, workers=pool)
    assert threaded == serial


@pytest.mark.dask
def test_dask_client_gives_the_serial_result():
    distributed = pytest.importorskip("distributed")
    serial = ms.minimize(shifted_sphere, [(-3, 3)] * 3, algorithm="de", vectorized=True, iterations=4, seed=9,
                         population_size=10)
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as client:
        on_dask = ms.minimize(shifted_sphere, [(-3, 3)] * 3, algorithm="de", vectorized=True, iterations=4, seed=9,
                              population_size=10, workers=client)
    assert on_dask == serial


def test_evaluator_keeps_row_order_for_any_batch_size():
    problem = ms.FunctionProblem(shifted_sphere, [-1] * 2, [1] * 2)
    X = np.random.default_rng(0).uniform(-1, 1, (7, 2))
    with ThreadPoolExecutor(4) as pool:
        evaluator = ParallelEvaluator(problem, pool)
        for n in (1, 3, 7):
            assert np.array_equal(evaluator(X[:n]), problem.evaluate(X[:n]))


def test_unpicklable_function_and_bad_workers_are_named():
    with pytest.raises(ConfigError, match="cannot be sent to worker processes.*module level"):
        ms.minimize(lambda X: X.sum(axis=1), [(-1, 1)], vectorized=True, iterations=2, workers=2)
    with pytest.raises(ConfigError, match="workers = 'many' is invalid"):
        ms.minimize(shifted_sphere, [(-1, 1)], vectorized=True, iterations=2, workers="many")
    with pytest.raises(ConfigError, match="workers = 0 is invalid"):
        ms.minimize(shifted_sphere, [(-1, 1)], vectorized=True, iterations=2, workers=0)


@pytest.mark.dask
def test_eval_dask_local_on_the_command_line_gives_the_serial_result(capsys):
    pytest.importorskip("distributed")
    import json

    from metaswarm.cli.main import main

    args = ["run", "--problem", "rastrigin", "--problem-set", "dim=3", "--algorithm", "pso", "--set",
            "population_size=8", "--iterations", "4", "--seed", "2", "--json", "--quiet"]
    assert main(args) == 0
    serial = json.loads(capsys.readouterr().out)
    assert main(args + ["--eval-dask", "local", "--eval-workers", "1"]) == 0
    on_dask = json.loads(capsys.readouterr().out)
    assert on_dask["best_x"] == serial["best_x"] and on_dask["history_best"] == serial["history_best"]
