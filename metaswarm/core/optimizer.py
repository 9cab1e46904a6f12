"""The engine: :class:`Optimizer` runs a schedule of pipelines, with ask/tell and ``run``.

One code path serves both modes: :meth:`Optimizer.run` is ``ask``/evaluate/``tell`` in a loop,
so driving an optimizer by hand gives exactly the result of ``run`` for the same seed.
"""

from __future__ import annotations

import math
import secrets
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.core.checkpoint import Checkpoint
from metaswarm.base.errors import ConfigError, UsageError
from metaswarm.core.initialization import UniformInit
from metaswarm.core.pipeline import EVALUATE, Evaluate, Pipeline, Schedule, check_fields, per_individual_fields
from metaswarm.core.problem import Problem, box_bounds, start_points
from metaswarm.core.result import Result
from metaswarm.core.state import RunContext, SwarmState
from metaswarm.core.termination import MaxIterations, Progress, Termination, limits

#: ``callback(state, ctx)`` is called after every iteration; returning ``True`` stops the run.
Callback = Callable[[SwarmState, RunContext], "bool | None"]


class Optimizer:
    """An optimisation algorithm: an initialisation pipeline and a schedule of pipelines.

    Parameters
    ----------
    schedule:
        A :class:`~metaswarm.core.operator.Schedule`, or a :class:`~metaswarm.core.operator.Pipeline`
        run at every iteration.
    init:
        Pipeline that creates and evaluates the first population. Default:
        ``UniformInit(population_size) → EVALUATE`` (spec A5).
    population_size:
        ``Np``, used by the default ``init``.
    planned_iterations:
        ``Nc`` used when the termination sets neither an iteration nor an FE budget (spec A17).
    name, params:
        Reported in the :class:`~metaswarm.core.result.Result`.
    may_leave_box:
        True if the algorithm may ask for positions outside the box (it has no boundary step
        and relies on the problem to handle them). By default every position it asks lies in
        the box, which :func:`metaswarm.testing.check_algorithm` checks.

    Ask/tell::

        opt.start(problem, termination, seed=1)
        while not opt.done:
            X = opt.ask()
            opt.tell(problem.evaluate(X))
        result = opt.result()
    """

    def __init__(
        self,
        schedule: Schedule | Pipeline,
        *,
        init: Pipeline | None = None,
        population_size: int = 50,
        planned_iterations: int = 200,
        name: str = "custom",
        params: dict[str, Any] | None = None,
        may_leave_box: bool = False,
    ):
        self.schedule = Schedule.of(schedule)
        self.init = init if init is not None else Pipeline(UniformInit(population_size=population_size), EVALUATE)
        if self.init.evaluations_per_pass < 1:
            raise ConfigError("the initialisation pipeline must evaluate the first population (add EVALUATE)")
        for number, phase in enumerate(self.schedule.phases, 1):
            if phase.pipeline.evaluations_per_pass < 1:
                raise ConfigError(
                    f"the pipeline of phase {number} has no evaluation step: add EVALUATE ('evaluate') "
                    f"after the steps that move positions, or the run never spends its budget"
                )
        check_fields(self.init, self.schedule)
        if isinstance(planned_iterations, bool) or not isinstance(planned_iterations, int) or planned_iterations < 1:
            raise ConfigError(f"planned_iterations = {planned_iterations!r} is invalid: must be a whole number >= 1")
        self.planned_iterations = planned_iterations
        self.name = name
        self.params = dict(params or {})
        self.may_leave_box = bool(may_leave_box)
        self._gen = None
        self._state: SwarmState | None = None
        self._at_boundary = False

    # ------------------------------------------------------------------ ask/tell
    def start(
        self,
        space: Problem,
        termination: Termination | None = None,
        seed: int | None = None,
        callbacks: Iterable[Callback] = (),
        *,
        x0=None,
        checkpoint: str | Path | None = None,
        checkpoint_every: int = 10,
        resume: Checkpoint | str | Path | None = None,
    ) -> "Optimizer":
        """Begin a run over ``space`` (anything with ``lower``/``upper`` bounds).

        ``x0``: start points, shape ``(d,)`` or ``(k, d)``, that replace the first ``k`` rows of
        the first population before it is evaluated. ``checkpoint``: a file written atomically
        every ``checkpoint_every`` iterations; ``resume``: a :class:`~metaswarm.core.checkpoint.Checkpoint`
        (or its file) to continue from, which gives the result of the uninterrupted run.
        """
        if not (hasattr(space, "lower") and hasattr(space, "upper")):
            raise UsageError(f"start() needs a problem (an object with lower and upper bounds), got {space!r}")
        if termination is None:
            termination = MaxIterations(self.planned_iterations)
        elif not isinstance(termination, Termination):
            raise ConfigError(
                f"termination = {termination!r} is invalid: pass a Termination such as MaxIterations(100) "
                f"or MaxEvaluations(10_000)"
            )
        lower, upper = box_bounds(space.lower, space.upper)
        if resume is not None:
            if not isinstance(resume, Checkpoint):
                resume = Checkpoint.load(resume)
            resume.check_matches(self.name, self.params, getattr(space, "name", ""), lower, upper)
            if seed is not None and seed != resume.seed:
                raise ConfigError(f"seed = {seed!r} differs from the seed {resume.seed} of the checkpoint to resume")
            if x0 is not None:
                raise ConfigError("x0 only applies to a new run, not to one resumed from a checkpoint")
            seed = resume.seed
        if seed is None:
            seed = secrets.randbits(63)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ConfigError(f"seed = {seed!r} is invalid: must be a whole number >= 0")
        if checkpoint is not None and (isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int)
                                       or checkpoint_every < 1):
            raise ConfigError(f"checkpoint_every = {checkpoint_every!r} is invalid: must be a whole number >= 1")
        self._seed = int(seed)
        self._at_boundary = False
        self._x0 = None if x0 is None else start_points(x0, lower, upper)
        self._checkpoint = None if checkpoint is None else (Path(checkpoint), checkpoint_every)
        self._ctx = RunContext(
            lower, upper, np.random.default_rng(self._seed), self.planned_iterations,
            per_individual_fields(self.init, self.schedule),
        )
        self._space = space
        self._termination = termination
        self._max_iterations, max_fe = limits(termination)
        self._max_fe = max_fe if max_fe is not None else math.inf
        self._other_criteria = tuple(
            c for c in termination.criteria if c.reason not in ("max_iterations", "max_evaluations")
        )
        self._callbacks = tuple(callbacks)
        self._state = SwarmState(
            X=np.empty((0, lower.shape[0])), costs=np.empty(0), best_x=None, best_cost=math.inf,
            iteration=0, evaluations=0,
        )
        self._invalid = 0
        self._last_improvement = 0
        self._hist_it: list[int] = []
        self._hist_fe: list[int] = []
        self._hist_best: list[float] = []
        self._stop_reason: str | None = None
        self._t0 = time.perf_counter()
        self._elapsed = 0.0
        self._pending: np.ndarray | None = None
        self._asked = False
        if resume is not None:
            self._restore(resume)
        self._gen = self._engine(resumed=resume is not None)
        self._advance(None)
        return self

    def _restore(self, ckpt: Checkpoint) -> None:
        """Put the run back in the state of ``ckpt`` (an iteration boundary)."""
        self._ctx.rng.bit_generator.state = ckpt.rng_state
        self._ctx.planned_iterations = ckpt.planned_iterations
        self._state = SwarmState(**{k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in ckpt.state.items()})
        self._invalid = ckpt.invalid_evaluations
        self._last_improvement = ckpt.last_improvement
        self._hist_it = list(ckpt.history_iterations)
        self._hist_fe = list(ckpt.history_evaluations)
        self._hist_best = list(ckpt.history_best)
        self._t0 = time.perf_counter() - ckpt.elapsed_s

    def checkpoint(self) -> Checkpoint:
        """The explicit state of the run at this iteration boundary, to resume from later.

        Valid between iterations, i.e. inside a callback; ``start(..., checkpoint=FILE)`` writes
        one every few iterations without any callback.
        """
        if not self._at_boundary:
            raise UsageError("a checkpoint is taken between iterations: call checkpoint() from a callback, "
                               "or pass checkpoint=FILE to start() or run()")
        st = self._state
        return Checkpoint(
            algorithm=self.name, params=dict(self.params), problem=getattr(self._space, "name", ""),
            lower=self._ctx.lower.copy(), upper=self._ctx.upper.copy(), seed=self._seed,
            rng_state=self._ctx.rng.bit_generator.state, state=st.copy().fields(),
            planned_iterations=self._ctx.planned_iterations, invalid_evaluations=self._invalid,
            last_improvement=self._last_improvement, elapsed_s=time.perf_counter() - self._t0,
            history_iterations=list(self._hist_it), history_evaluations=list(self._hist_fe),
            history_best=list(self._hist_best),
        )

    _pending: np.ndarray | None = None  # positions handed out by the engine, awaiting their costs
    _asked = False  # ask() was called since the last tell()

    @property
    def done(self) -> bool:
        """True once the run has terminated."""
        return self._gen is None and self._state is not None

    @property
    def state(self) -> SwarmState:
        """The live state of the current run (read it, do not modify it)."""
        if self._state is None:
            raise UsageError("no run started: call start() or run() first")
        return self._state

    def ask(self) -> np.ndarray:
        """Positions to evaluate next, shape ``(k, d)``: a copy, so writing to it leaves the swarm
        as it is. Evaluate them and pass the costs to :meth:`tell`."""
        if self._pending is None:
            raise UsageError("nothing to ask: " + ("the run is over" if self.done else "call start() first"))
        self._asked = True
        return self._pending.copy()

    def tell(self, costs) -> None:
        """Report the costs of the positions from the last :meth:`ask`, one per row."""
        if not self._asked:
            if self._pending is None:
                raise UsageError("tell() without a run: " + ("the run is over" if self.done else "call start() first"))
            raise UsageError("tell() without ask(): call ask() for the positions, then tell() their costs once")
        try:
            costs = np.asarray(costs, dtype=float)
        except (TypeError, ValueError):
            raise UsageError(f"tell() expects {self._pending.shape[0]} numbers, got {type(costs).__name__}") from None
        if costs.shape != (self._pending.shape[0],):
            raise UsageError(f"tell() expects {self._pending.shape[0]} costs, got an array of shape {costs.shape}")
        self._asked = False
        self._advance(costs)

    def _advance(self, costs) -> None:
        try:
            self._pending = self._gen.send(costs)
        except StopIteration:
            self._pending = None
            self._gen = None
            self._elapsed = time.perf_counter() - self._t0

    # ------------------------------------------------------------------ engine
    def _account(self, X: np.ndarray, k: int, costs: np.ndarray) -> bool:
        """Record the costs of the first ``k`` rows of ``X``; True when the FE budget is spent."""
        st = self._state
        i = int(costs.argmin())
        c, worst = costs[i], costs[costs.argmax()]
        if not (-math.inf < c and worst < math.inf):  # a NaN fails both comparisons
            bad = ~np.isfinite(costs)
            self._invalid += int(bad.sum())
            costs = np.where(bad, math.inf, costs)
            i = int(costs.argmin())
            c = costs[i]
        n = X.shape[0]
        if k < n:  # rows past the FE budget were not evaluated
            full = np.full(n, math.inf)
            full[:k] = costs
            costs = full
        st.costs = costs
        st.evaluations += k
        if c < st.best_cost:
            st.best_cost = float(c)
            st.best_x = X[i].copy()
            self._last_improvement = st.iteration
        return st.evaluations >= self._max_fe

    def _record(self) -> None:
        st = self._state
        self._hist_it.append(st.iteration)
        self._hist_fe.append(st.evaluations)
        self._hist_best.append(st.best_cost)

    def _pass(self, steps):
        """Run ``steps`` once, yielding at every EVALUATE; returns True when the FE budget is spent."""
        st, ctx = self._state, self._ctx
        for step in steps:
            if type(step) is Evaluate:
                if self._x0 is not None:  # the first evaluation of a run given start points
                    st.X = self._with_start_points(st.X)
                X = st.X
                k = self._rows_to_evaluate(X)
                costs = yield (X if k == X.shape[0] else X[:k])
                if self._account(X, k, costs):
                    self._stop_reason = "max_evaluations"
                    self._record()
                    return True
            else:
                st.update(step.step(st, ctx))
        return False

    def _with_start_points(self, X: np.ndarray) -> np.ndarray:
        points, self._x0 = self._x0, None
        if points.shape[0] > X.shape[0]:
            raise ConfigError(f"x0 has {points.shape[0]} points, more than the first population of {X.shape[0]}")
        X = X.copy()
        X[: points.shape[0]] = points
        return X

    def _engine(self, resumed: bool = False):
        """The run as a generator: yields each batch to evaluate and receives its costs.

        A resumed run (:meth:`_restore`) skips the initialisation and the operators' ``setup``
        (their results are in the restored state) and continues after the checkpoint's iteration.
        """
        st, ctx = self._state, self._ctx
        phases = self.schedule.phases
        if not resumed:
            if (yield from self._pass(self.init.steps)):
                return
            self._record()
            progress = Progress(0, st.evaluations, st.best_cost, self._t0, self._last_improvement)
            for criterion in self._other_criteria:  # e.g. a target cost the initial population meets
                if criterion.met(progress):
                    self._stop_reason = criterion.reason
                    return
            fes_per_iteration = phases[0].pipeline.evaluations_per_pass * st.X.shape[0]
            if self._max_iterations is not None:
                ctx.planned_iterations = self._max_iterations
            elif self._max_fe != math.inf and fes_per_iteration > 0:
                ctx.planned_iterations = max(1, int(self._max_fe // fes_per_iteration))
        ends = self.schedule.phase_ends(ctx.planned_iterations)
        last = phases[-1]
        schedule_end = None
        if last.iterations is not None or last.share is not None:
            schedule_end = self.schedule.total_length(ctx.planned_iterations)

        if not resumed:
            seen: set[int] = set()
            for op in self.schedule.operators:
                if id(op) not in seen:
                    seen.add(id(op))
                    extra = op.setup(st, ctx)
                    if extra:
                        st.update(extra)

        callbacks = self._callbacks
        phase_index = 0
        steps = phases[0].pipeline.steps
        t = st.iteration
        if resumed:  # a checkpoint taken in a callback may be at the run's last iteration
            stop = "max_evaluations" if st.evaluations >= self._max_fe else self._criteria_stop(t, schedule_end)
            if stop is not None:
                self._stop_reason = stop
                return
        while True:
            t += 1
            st.iteration = t
            while phase_index < len(ends) and t > ends[phase_index]:
                phase_index += 1
                steps = phases[phase_index].pipeline.steps
            if (yield from self._pass(steps)):
                return
            self._record()
            stop = None
            self._at_boundary = True
            for callback in callbacks:
                if callback(st, ctx):
                    stop = "callback"
            self._at_boundary = False
            stop = self._criteria_stop(t, schedule_end) or stop
            if stop is not None:
                self._stop_reason = stop
                return
            if self._checkpoint is not None and t % self._checkpoint[1] == 0:
                self._at_boundary = True
                self.checkpoint().save(self._checkpoint[0])
                self._at_boundary = False

    def _criteria_stop(self, t: int, schedule_end: int | None) -> str | None:
        """The termination criterion met after iteration ``t``, if any."""
        if self._max_iterations is not None and t >= self._max_iterations:
            return "max_iterations"
        if schedule_end is not None and t >= schedule_end:
            return "schedule_complete"
        if self._other_criteria:
            st = self._state
            progress = Progress(t, st.evaluations, st.best_cost, self._t0, self._last_improvement)
            for criterion in self._other_criteria:
                if criterion.met(progress):
                    return criterion.reason
        return None

    def _rows_to_evaluate(self, X: np.ndarray) -> int:
        n = X.shape[0]
        remaining = self._max_fe - self._state.evaluations
        return n if remaining >= n else int(remaining)

    # ------------------------------------------------------------------ results
    def result(self) -> Result:
        """The :class:`~metaswarm.core.result.Result` of the run (also available mid-run)."""
        st = self.state
        elapsed = self._elapsed if self.done else time.perf_counter() - self._t0
        best_x = st.best_x if st.best_x is not None else np.full(self._ctx.dimension, np.nan)
        return Result(
            best_x=np.array(best_x, dtype=float),
            best_cost=float(st.best_cost),
            evaluations=int(st.evaluations),
            iterations=int(st.iteration),
            stop_reason=self._stop_reason or "running",
            seed=self._seed,
            elapsed_s=float(elapsed),
            history_iterations=np.asarray(self._hist_it, dtype=np.int64),
            history_evaluations=np.asarray(self._hist_fe, dtype=np.int64),
            history_best=np.asarray(self._hist_best, dtype=float),
            invalid_evaluations=self._invalid,
            algorithm=self.name,
            problem=getattr(self._space, "name", ""),
            params=dict(self.params),
        )

    def run(
        self,
        problem: Problem,
        termination: Termination | None = None,
        seed: int | None = None,
        callbacks: Iterable[Callback] = (),
        *,
        workers=None,
        x0=None,
        checkpoint: str | Path | None = None,
        checkpoint_every: int = 10,
        resume: Checkpoint | str | Path | None = None,
    ) -> Result:
        """Minimise ``problem`` until ``termination``; the same seed gives the same result.

        ``workers``: evaluate each batch in parallel, on ``N`` local processes, a Dask
        ``Client`` or a ``concurrent.futures`` executor (:mod:`metaswarm.core.parallel`); the result
        is that of the serial run. ``x0``, ``checkpoint``, ``checkpoint_every``, ``resume``: as
        in :meth:`start`.
        """
        evaluator = None
        if workers is not None and not (isinstance(workers, int) and not isinstance(workers, bool) and workers == 1):
            from metaswarm.core.parallel import ParallelEvaluator

            evaluator = ParallelEvaluator(problem, workers)
        try:
            self.start(problem, termination, seed, callbacks, x0=x0, checkpoint=checkpoint,
                       checkpoint_every=checkpoint_every, resume=resume)
            evaluate = evaluator if evaluator is not None else problem.evaluate
            while self._pending is not None:
                self.tell(evaluate(self.ask()))
        finally:
            if evaluator is not None:
                evaluator.close()
        return self.result()

    # ------------------------------------------------------------------ misc
    def __getstate__(self):
        d = dict(self.__dict__)
        for key in list(d):
            if key.startswith("_") and key not in ("_gen", "_state"):
                del d[key]
        d["_gen"] = None
        d["_state"] = None
        return d

    def __repr__(self) -> str:
        return f"<Optimizer {self.name!r} {self.params}>"
