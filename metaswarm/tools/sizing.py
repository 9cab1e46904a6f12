"""The size of a command's work, computed from its options before any work is done.

Each function takes the values of a command's size-like options, computes how much work they
ask for (runs, samples, steps, memory) arithmetically, without making any list or array of
that size, and refuses what is over a limit of :mod:`metaswarm.base.limits` with a
:class:`~metaswarm.base.errors.LimitError` that names the option, the limit and how to raise
it; a value that is no size at all (zero, negative, NaN, inf) is a
:class:`~metaswarm.base.errors.ConfigError` naming the option.

=========================  =====================================================================
command                    call before any work
=========================  =====================================================================
every command              :func:`metaswarm.base.limits.check_environment`
``run``                    :func:`run_work` (with ``--eval-workers``: ``workers``, by
                           :func:`worker_work`; with the termination: the convergence
                           history, :func:`history_work`)
``experiment``,            :func:`experiment_work` (after loading the file, with ``--runs`` and
``reproduce``              ``--quick``), :func:`worker_work` for ``--workers``
``coco``                   :func:`index_ranges` for ``--dims``/``--functions``/``--instances``,
                           then :func:`coco_work`, :func:`worker_work` for ``--workers``
``fly``                    :func:`interval_work` for ``--replan-every`` (and ``check_every``,
                           ``measure_step``, ``separation_step``) against the flight's horizon,
                           :func:`count_work` for ``--frames`` and ``--uavs``,
                           :func:`history_work` for each plan's budget
``evaluate``               :func:`sample_work` for ``--sample-step`` against the path's length
=========================  =====================================================================
"""

from __future__ import annotations

import math
import re
from typing import Any

from metaswarm.base.errors import ConfigError, LimitError, shorten
from metaswarm.base.limits import check_memory, check_run_memory, check_runs, limit, population_size_of

#: Bytes one iteration adds to a run's convergence history (iteration, evaluations and best cost,
#: each a Python object in a list: :class:`~metaswarm.core.ledger.Ledger`), counted generously.
HISTORY_BYTES_PER_ITERATION = 96


def _positive(value: Any, option: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        raise ConfigError(f"{option} {shorten(repr(value), 40)} is invalid: must be a finite number > 0")
    return float(value)


def count_work(count: Any, option: str, what: str = "the command") -> int:
    """A whole number of units of work (runs, plans, frames) of ``option``, at most ``METASWARM_MAX_RUNS``."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ConfigError(f"{option} {shorten(repr(count), 40)} is invalid: must be a whole number >= 1")
    cap = limit("METASWARM_MAX_RUNS")
    if count > cap:
        raise LimitError(f"{option} {count:,}: {what} would do {count:,} units of work, over the limit of {cap:,}; "
                         f"lower it, or set METASWARM_MAX_RUNS to allow more")
    return count


#: Memory of one worker process a command starts, counted low: the interpreter with numpy,
#: numba and a problem's compiled passes (a worker of a UCAV experiment reaches some 170 MB).
WORKER_PROCESS_BYTES = 128 * 2**20


def worker_work(workers: Any, option: str, what: str = "the command") -> int:
    """A count of worker processes (``--workers``, ``--eval-workers``): a count of work
    (:func:`count_work`) whose processes, at :data:`WORKER_PROCESS_BYTES` each, fit in
    ``METASWARM_MAX_MEMORY_MB`` (``--workers 100000`` would start as many processes as it has
    runs to do)."""
    count = count_work(workers, option, what)
    check_memory(count * WORKER_PROCESS_BYTES, f"{option} {count:,}: {what} on {count:,} worker processes")
    return count


def index_ranges(text: Any, option: str, *, low: int = 1, high: int) -> tuple[int, ...]:
    """``"1-5,8"`` → ``(1, 2, 3, 4, 5, 8)``, every index in ``[low, high]``; each range is checked
    against the bounds *before* it is expanded, so ``1-10**12`` is refused at once."""
    if not isinstance(text, str) or not text.strip():
        raise ConfigError(f"{option} {shorten(repr(text), 40)} is invalid: give numbers and ranges such as 1-5,8")
    parts = []
    for part in (p.strip() for p in text.split(",")):
        m = re.fullmatch(r"(\d{1,18})(?:\s*-\s*(\d{1,18}))?", part)
        if not m:
            raise ConfigError(f"{option} {shorten(text, 60)!r} is invalid: give numbers and ranges such as 1-5,8")
        a, b = int(m.group(1)), int(m.group(2) or m.group(1))
        if b < a:
            raise ConfigError(f"{option} {shorten(text, 60)!r} is invalid: the range {part} is empty")
        if a < low or b > high:
            raise ConfigError(f"{option} {shorten(text, 60)!r} is invalid: {part} is outside {low}-{high}")
        parts.append((a, b))
    return tuple(sorted({i for a, b in parts for i in range(a, b + 1)}))


def coco_work(algorithms: int, dims, functions, instances) -> int:
    """Runs of a ``coco`` suite (algorithms × dimensions × functions × instances), at most ``METASWARM_MAX_RUNS``."""
    total = int(algorithms) * len(dims) * len(functions) * len(instances)
    check_runs(total, "the coco suite")
    return total


def experiment_work(experiment, *, quick: bool = False, runs: int | None = None, registry=None) -> int:
    """Runs an experiment plans (counted without planning them), at most ``METASWARM_MAX_RUNS``;
    with ``registry``, also each optimisation cell's run length (:func:`run_length_work`)."""
    total = 0
    for section in experiment.sections:  # as metaswarm.experiments.runner.planned_runs counts them
        cells = {(c.problem.label, c.algorithm.label) for c in section.cells()}
        total += len(cells) * section.runs_for(quick=quick, override=runs)
    check_runs(total, f"experiment '{shorten(getattr(experiment, 'name', ''), 60)}'")
    if registry is not None:  # each optimisation cell's run length, as its runs will build it
        for section in experiment.sections:
            for cell in section.cells():
                if section.run_for(cell):
                    continue  # another run kind (a flight...) sizes its own work
                try:
                    optimizer = cell.algorithm.spec.build(registry)
                except ConfigError as exc:  # named as the runs name it
                    raise ConfigError(f"algorithm '{cell.algorithm.label}': {exc}") from None
                run_length_work(optimizer, section.termination_for(cell).build(),
                                what=f"a run of '{shorten(cell.algorithm.label, 40)}' on '{shorten(cell.problem.label, 40)}'")
    return total


def history_work(iterations: int | None, evaluations: int | None, population_size: int | None = None, *,
                 options: tuple[str, str] = ("--iterations", "--evaluations"), what: str = "the run") -> float:
    """Estimated bytes of a run's convergence history (one point per iteration), at most
    ``METASWARM_MAX_MEMORY_MB``: ``iterations`` points, or under an evaluation budget about
    ``evaluations / population_size`` (one point per evaluation when the population is unknown).
    A budget of 10**12 iterations is refused here, before the run starts, not hours later.
    ``options`` name the two budgets in the message."""
    per_iteration = population_size if isinstance(population_size, int) and population_size > 0 else 1
    counts = [float(n) for n in (iterations,) if n is not None]
    counts += [math.ceil(float(evaluations) / per_iteration)] if evaluations is not None else []
    if not counts:
        return 0.0
    points = min(counts)
    by_iterations = iterations is not None and points == float(iterations)
    option, budget = (options[0], iterations) if by_iterations else (options[1], evaluations)
    nbytes = points * HISTORY_BYTES_PER_ITERATION
    check_memory(nbytes, f"{option} {budget:,}: the convergence history of {what} ({points:,.0f} iterations)")
    return nbytes


def run_length_work(optimizer, termination=None, *, what: str = "the run") -> float:
    """The convergence history of one run (:func:`history_work`) under the iteration and FE limits
    of ``termination``, or, with none, under the optimizer's planned length (``planned_iterations``,
    what :meth:`~metaswarm.core.optimizer.Optimizer.start` runs without a termination)."""
    from metaswarm.core.termination import limits

    iterations, evaluations = limits(termination) if termination is not None else (None, None)
    if iterations is None and evaluations is None:
        planned = getattr(optimizer, "planned_iterations", None)
        if isinstance(planned, int) and termination is None:
            return history_work(planned, None, options=("planned_iterations", ""), what=f"{what} (its planned length)")
        return 0.0
    return history_work(iterations, evaluations, population_size_of(optimizer), what=what)


def run_work(optimizer, problem, workers: int | None = None, termination=None) -> None:
    """A run's swarm must fit in memory (``METASWARM_MAX_MEMORY_MB``), and its convergence history
    under ``termination`` or its planned length (:func:`run_length_work`); ``workers``
    (``--eval-workers``) is a count of work."""
    check_run_memory(optimizer, problem)
    run_length_work(optimizer, termination)
    if workers is not None:
        worker_work(workers, "--eval-workers", "the run")


def interval_work(interval: Any, option: str, *, span: float, what: str = "the command") -> int:
    """Steps of length ``interval`` over ``span`` (replans over a flight's horizon, checks over a
    run): ``interval`` > 0, and ``ceil(span / interval)`` at most ``METASWARM_MAX_RUNS``."""
    step = _positive(interval, option)
    steps = max(1, math.ceil(float(span) / step)) if math.isfinite(span / step) else math.inf
    if steps == math.inf:
        raise ConfigError(f"{option} {interval!r} is invalid: too small for a span of {span:g}")
    cap = limit("METASWARM_MAX_RUNS")
    if steps > cap:
        raise LimitError(f"{option} {step:g}: {what} would take {steps:,} steps of {step:g} over {span:g}, over the "
                         f"limit of {cap:,}; give a longer interval, or set METASWARM_MAX_RUNS to allow more")
    return int(steps)


def sample_work(step: Any, option: str, *, length: float, bytes_per_sample: float = 64.0,
                what: str = "the samples") -> int:
    """Samples every ``step`` along ``length``: ``step`` > 0, and their memory at most ``METASWARM_MAX_MEMORY_MB``."""
    step = _positive(step, option)
    count = float(length) / step + 1.0
    if not math.isfinite(count):
        raise ConfigError(f"{option} {step!r} is invalid: too small for a length of {length:g}")
    check_memory(count * bytes_per_sample, f"{option} {step:g}: {what} ({count:,.0f} along {length:g})")
    return int(math.ceil(count))
