"""Parallel evaluation inside one run: each batch's rows split over worker processes or Dask.

For an expensive objective, :class:`ParallelEvaluator` cuts every batch ``X`` the engine asks
for into as many contiguous row blocks as there are workers, evaluates the blocks at the same
time and joins the costs in row order. The engine sees the same costs as from
``problem.evaluate(X)``, so a seeded run gives the same result as a serial one, provided the
problem's cost of a row does not depend on the other rows of its batch (the
:class:`~metaswarm.core.problem.Problem` contract).

``workers`` is one of

- a whole number ``N >= 2``: a pool of ``N`` local processes, each holding one copy of the problem;
- a Dask ``distributed.Client``: the problem is sent to every worker once (``scatter``);
- any :class:`concurrent.futures.Executor`: the problem travels with every block.

The problem (for :func:`~metaswarm.core.optimizer.minimize`, your function) must be picklable:
defined at module level, not a lambda or a local function::

    ms.minimize(expensive, bounds, algorithm="pso", evaluations=20_000, workers=4)
"""

from __future__ import annotations

import multiprocessing
import pickle
from contextlib import contextmanager
from typing import Any

import numpy as np

from metaswarm.base.errors import ConfigError, MetaswarmError
from metaswarm.constraints.model import Evaluation


class WorkerLost(MetaswarmError):
    """An evaluation worker process ended in the middle of a batch (killed, out of memory...);
    the message names it and how it ended."""

_PROBLEM = None  # the problem of this worker process (ParallelEvaluator with N processes)


def _install(blob: bytes) -> None:
    global _PROBLEM
    _PROBLEM = pickle.loads(blob)


def _evaluate_installed(X: np.ndarray):
    return _evaluate_with(_PROBLEM, X)


def _evaluate_with(problem, X: np.ndarray):
    """``problem.evaluate(X)`` on a read-only ``X``, as in a serial run: a block that reached a
    worker process as a writeable copy refuses writes there too."""
    X.flags.writeable = False
    value = problem.evaluate(X)
    return value if isinstance(value, Evaluation) else np.asarray(value, dtype=float)


def _joined(parts: list):
    """The evaluations of consecutive blocks as one: costs, or an :class:`Evaluation` (C1)."""
    if len(parts) == 1:
        return parts[0]
    if not isinstance(parts[0], Evaluation):
        return np.concatenate(parts)
    stack = lambda values: None if values[0] is None else np.concatenate(values)  # noqa: E731
    return Evaluation(np.concatenate([p.costs for p in parts]), stack([p.ineq for p in parts]),
                      stack([p.eq for p in parts]))


def _is_dask_client(obj: Any) -> bool:
    return all(callable(getattr(obj, name, None)) for name in ("scatter", "submit", "gather"))


def process_context(preload: str = "metaswarm.core.parallel"):
    """Start method of local worker processes: a fork server where there is one (workers start
    without inheriting threads, and quickly: forked from a server that imported ``preload``
    once), else spawn. The one place the project chooses how local processes start."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload([preload])
        return ctx
    return multiprocessing.get_context("spawn")


class ParallelEvaluator:
    """``evaluator(X)`` is ``problem.evaluate(X)`` computed in parallel (see the module docstring).

    Use it as a context manager, or call :meth:`close`, to stop a process pool it started.
    """

    def __init__(self, problem, workers: Any):
        self.problem = problem
        self._owned = None
        self._dask = None
        self._remote = None
        try:
            blob = pickle.dumps(problem)
        except Exception as exc:
            raise ConfigError(
                f"workers: the problem '{getattr(problem, 'name', problem)}' cannot be sent to worker processes "
                f"({type(exc).__name__}: {exc}); define the function at module level (not a lambda or a local "
                f"function)"
            ) from None
        if isinstance(workers, (int, np.integer)) and not isinstance(workers, bool):
            if workers < 1:
                raise ConfigError(f"workers = {workers!r} is invalid: must be a whole number >= 1")
            from concurrent.futures import ProcessPoolExecutor

            self.workers = int(workers)
            self._owned = ProcessPoolExecutor(max_workers=self.workers, mp_context=process_context(),
                                              initializer=_install, initargs=(blob,))
            self.description = f"{self.workers} local processes"
        elif _is_dask_client(workers):
            self._dask = workers
            self._remote = workers.scatter(problem, broadcast=True)
            nthreads = workers.nthreads() if callable(getattr(workers, "nthreads", None)) else {}
            self.workers = max(1, sum(nthreads.values()) if isinstance(nthreads, dict) else 1)
            self.description = f"Dask ({self.workers} worker threads)"
        elif callable(getattr(workers, "submit", None)):
            self._executor = workers
            self.workers = int(getattr(workers, "_max_workers", 0) or 2)
            self.description = type(workers).__name__
        else:
            raise ConfigError(
                f"workers = {workers!r} is invalid: give a number of processes, a Dask Client or a "
                f"concurrent.futures Executor"
            )

    def __call__(self, X: np.ndarray) -> np.ndarray:
        n = X.shape[0]
        blocks = np.array_split(X, min(self.workers, n)) if n else [X]
        if self._owned is not None:
            from concurrent.futures.process import BrokenProcessPool

            try:
                futures = [self._owned.submit(_evaluate_installed, b) for b in blocks]
                parts = [f.result() for f in futures]
            except BrokenProcessPool:
                raise WorkerLost(self._lost_worker()) from None
        elif self._dask is not None:
            futures = [self._dask.submit(_evaluate_with, self._remote, b, pure=False) for b in blocks]
            parts = self._dask.gather(futures)
        else:
            futures = [self._executor.submit(_evaluate_with, self.problem, b) for b in blocks]
            parts = [f.result() for f in futures]
        return _joined(list(parts))

    def _lost_worker(self) -> str:
        """One line naming the worker processes that ended, and how; the pool is shut down."""
        import signal

        processes = dict(getattr(self._owned, "_processes", None) or {})
        ended = []
        for pid, process in processes.items():
            process.join(timeout=1.0)
            code = process.exitcode
            if code is None:
                continue
            how = f"killed by {signal.Signals(-code).name}" if code < 0 and -code in signal.valid_signals() else \
                f"exit code {code}"
            ended.append((code, f"{pid} ({how})"))
        self._owned.shutdown(wait=False, cancel_futures=True)
        self._owned = None
        first = [text for code, text in ended if code != -signal.SIGTERM]  # the pool ends the others with SIGTERM
        ended = first or [text for _, text in ended]
        which = ("process " + ", ".join(ended)) if ended else "a process"
        return (f"evaluation worker {which} of the {self.workers} local processes ended during a batch of "
                f"'{getattr(self.problem, 'name', 'the problem')}'; the run stopped (resume it from its checkpoint, "
                f"if it writes one)")

    def close(self) -> None:
        if self._owned is not None:
            self._owned.shutdown(wait=True, cancel_futures=True)
            self._owned = None

    def __enter__(self) -> "ParallelEvaluator":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<ParallelEvaluator {getattr(self.problem, 'name', '')!r} on {self.description}>"


@contextmanager
def dask_client(address: str, workers: int | None = None):
    """A Dask ``Client`` for the command line's ``--eval-dask``, closed on exit.

    ``"local"`` starts a LocalCluster of ``workers`` processes (default 2) with one thread each;
    anything else is a scheduler address (``tcp://host:8786``).
    """
    try:
        import logging

        from distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("--eval-dask needs the 'distributed' package: pip install 'metaswarm[dask]'") from None
    cluster = None
    if address == "local":
        cluster = LocalCluster(n_workers=workers or 2, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR)
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout="15s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--eval-dask {address}: cannot reach the Dask scheduler ({type(exc).__name__}: {exc})") from None
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
