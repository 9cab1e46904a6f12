""":class:`Optimizer`: an algorithm (an initialisation and a schedule of pipelines) with
``start``/``ask``/``tell``/``run``/``result``.

One code path serves both modes: :meth:`Optimizer.run` is ``ask``/evaluate/``tell`` in a loop
over the engine's batches (:class:`~metaswarm.core.engine.Run`), so driving an optimizer by hand
gives exactly the result of ``run`` for the same seed.

One module because ``run``'s loop and ``ask``/``tell`` share their checks of what is handed
in and out (the read-only batches and callbacks, the costs, the constraint method): in two
modules, the one code path would be two.
"""

from __future__ import annotations

import secrets
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.io import check_writable
from metaswarm.constraints.rule import ConstraintMethod
from metaswarm.core.checkpoint import Checkpoint
from metaswarm.core.engine import Callback, Run
from metaswarm.base.errors import ConfigError, MetaswarmError, UsageError, shorten
from metaswarm.core.initialization import UniformInit
from metaswarm.core.pipeline import EVALUATE, Pipeline, Schedule, check_fields, per_individual_fields
from metaswarm.core.problem import Problem, box_bounds, start_points
from metaswarm.core.result import Result
from metaswarm.core.state import RunContext, SwarmState
from metaswarm.core.termination import MaxIterations, Termination

#: The dtype of a cost array that needs no conversion (the fast path of :meth:`Optimizer.tell`).
FLOAT = np.dtype(float)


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
        constraint_handling: ConstraintMethod | None = None,
    ) -> "Optimizer":
        """Begin a run over ``space`` (anything with ``lower``/``upper`` bounds).

        ``x0``: start points, shape ``(d,)`` or ``(k, d)``, that replace the first ``k`` rows of
        the first population before it is evaluated. ``checkpoint``: a file written atomically
        every ``checkpoint_every`` iterations; ``resume``: a :class:`~metaswarm.core.checkpoint.Checkpoint`
        (or its file) to continue from, which gives the result of the uninterrupted run.
        ``constraint_handling``: the :class:`~metaswarm.constraints.ConstraintMethod` whose rule
        compares rows (C9) when ``space`` declares constraints; default: the problem's own
        (``space.constraint_handling``), else ``feasibility`` (C6). It changes nothing for an
        unconstrained problem.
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
        if checkpoint is not None:
            check_writable(Path(checkpoint), "checkpoint")  # found now, not at the first save
        method = constraint_method_for(space, constraint_handling)
        rng = np.random.default_rng(int(seed))
        ctx = RunContext(lower, upper, rng, self.planned_iterations, per_individual_fields(self.init, self.schedule),
                         method.rule(space, rng))
        self._run = Run(
            init=self.init, schedule=self.schedule, space=space, ctx=ctx, seed=int(seed), termination=termination,
            callbacks=read_only_callbacks(callbacks), x0=None if x0 is None else start_points(x0, lower, upper),
            checkpoint_to=None if checkpoint is None else (Path(checkpoint), checkpoint_every),
            describe=lambda: {"algorithm": self.name, "params": dict(self.params),
                              "problem": getattr(space, "name", "")},
        )
        self._method = method
        self._pending = None
        self._asked = False
        self._elapsed = 0.0
        if resume is not None:
            self._run.restore(resume, may_leave_box=self.may_leave_box)
        self._gen = self._run.batches(resumed=resume is not None)
        self._advance(None)
        return self

    def checkpoint(self) -> Checkpoint:
        """The explicit state of the run at this iteration boundary, to resume from later.

        Valid between iterations, i.e. inside a callback; ``start(..., checkpoint=FILE)`` writes
        one every few iterations without any callback.
        """
        if self._run is None or not self._run.at_boundary:
            raise UsageError("a checkpoint is taken between iterations: call checkpoint() from a callback, "
                             "or pass checkpoint=FILE to start() or run()")
        return self._run.checkpoint()

    _run: Run | None = None
    _gen = None
    _pending: np.ndarray | None = None  # positions handed out by the engine, awaiting their costs
    _asked = False  # ask() was called since the last tell()

    @property
    def done(self) -> bool:
        """True once the run has terminated."""
        return self._gen is None and self._run is not None

    @property
    def state(self) -> SwarmState:
        """The live state of the current run (read it, do not modify it)."""
        if self._run is None:
            raise UsageError("no run started: call start() or run() first")
        return self._run.state

    def ask(self) -> np.ndarray:
        """Positions to evaluate next, shape ``(k, d)``: a read-only view of the swarm's rows, so
        that writing into it raises numpy's ``ValueError`` instead of changing the run (copy it,
        ``X.copy()``, to get an array of your own). Evaluate them and pass the costs to :meth:`tell`."""
        if self._pending is None:
            raise UsageError("nothing to ask: " + ("the run is over" if self.done else "call start() first"))
        self._asked = True
        return self._pending

    def tell(self, costs) -> None:
        """Report the evaluation of the positions from the last :meth:`ask`: their costs, one per
        row, or for a constrained problem what its ``evaluate`` returns (an
        :class:`~metaswarm.constraints.Evaluation`, or ``(costs, G[, H])``, C1)."""
        if not self._asked:
            if self._pending is None:
                raise UsageError("tell() without a run: " + ("the run is over" if self.done else "call start() first"))
            raise UsageError("tell() without ask(): call ask() for the positions, then tell() their costs once")
        if not self._run.constrained:
            costs = self._checked_costs(costs)
        self._asked = False
        self._advance(costs)

    def _checked_costs(self, costs) -> np.ndarray:
        """``costs`` as the float array of shape ``(k,)`` the pending batch needs, or a :class:`UsageError`."""
        n = self._pending.shape[0]
        if type(costs) is np.ndarray and costs.dtype is FLOAT and costs.shape == (n,):
            return costs
        try:
            costs = np.asarray(costs, dtype=float)
        except (TypeError, ValueError):
            raise UsageError(f"tell() expects {n} numbers, got {type(costs).__name__}") from None
        if costs.shape != (n,):
            raise UsageError(f"tell() expects {n} costs, got an array of shape {costs.shape}")
        return costs

    def _advance(self, costs) -> None:
        try:
            self._pending = self._gen.send(costs)
        except StopIteration:
            self._pending = None
            self._gen = None
            self._elapsed = time.perf_counter() - self._run.t0

    # ------------------------------------------------------------------ results
    def result(self) -> Result:
        """The :class:`~metaswarm.core.result.Result` of the run (also available mid-run)."""
        run = self._run
        if run is None:
            raise UsageError("no run started: call start() or run() first")
        st, ledger = run.state, run.ledger
        elapsed = self._elapsed if self.done else time.perf_counter() - run.t0
        best_x = st.best_x if st.best_x is not None else np.full(run.ctx.dimension, np.nan)
        constraints = None
        if run.constrained:
            constraints = {
                "method": self._method.name,
                "violation": float(st.best_violation),
                "objective": float(ledger.best_objective),
                "first_feasible_evaluation": ledger.first_feasible_evaluation,
                "best_feasible_x": None if ledger.best_feasible_x is None else ledger.best_feasible_x.copy(),
                "best_feasible_cost": float(ledger.best_feasible_cost),
            }
        return Result(
            best_x=np.array(best_x, dtype=float),
            best_cost=float(st.best_cost),
            evaluations=int(st.evaluations),
            iterations=int(st.iteration),
            stop_reason=run.stop_reason or "running",
            seed=run.seed,
            elapsed_s=float(elapsed),
            history_iterations=np.asarray(ledger.history_iterations, dtype=np.int64),
            history_evaluations=np.asarray(ledger.history_evaluations, dtype=np.int64),
            history_best=np.asarray(ledger.history_best, dtype=float),
            invalid_evaluations=ledger.invalid,
            algorithm=self.name,
            problem=getattr(run.space, "name", ""),
            params=dict(self.params),
            constraints=constraints,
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
        constraint_handling: ConstraintMethod | None = None,
    ) -> Result:
        """Minimise ``problem`` until ``termination``; the same seed gives the same result.

        ``workers``: evaluate each batch in parallel, on ``N`` local processes, a Dask
        ``Client`` or a ``concurrent.futures`` executor (:mod:`metaswarm.core.parallel`); the result
        is that of the serial run. ``x0``, ``checkpoint``, ``checkpoint_every``, ``resume``: as
        in :meth:`start`; ``constraint_handling`` too.
        """
        evaluator = None
        if workers is not None and not (isinstance(workers, int) and not isinstance(workers, bool) and workers == 1):
            from metaswarm.core.parallel import ParallelEvaluator

            evaluator = ParallelEvaluator(problem, workers)
        try:
            self.start(problem, termination, seed, callbacks, x0=x0, checkpoint=checkpoint,
                       checkpoint_every=checkpoint_every, resume=resume, constraint_handling=constraint_handling)
            self._drive(evaluator if evaluator is not None else problem.evaluate, problem)
        finally:
            if evaluator is not None:
                evaluator.close()
        return self.result()

    def _drive(self, evaluate, problem) -> None:
        """``tell(evaluate(ask()))`` until the run ends, with the checks of :meth:`ask` and
        :meth:`tell` that a loop of its own makes needless left out: the same batches, the same
        costs, the same result as the loop written with the methods."""
        if self._gen is None:  # e.g. resumed from a checkpoint of the run's last iteration
            return
        send = self._gen.send
        X = self._pending
        constrained = self._run.constrained
        try:
            while True:
                try:
                    value = evaluate(X)
                except BaseException as exc:
                    self._asked = True  # the batch was handed out and not told
                    if isinstance(exc, ValueError) and wrote_into_positions(exc):
                        raise ConfigError(
                            f"problem {getattr(problem, 'name', type(problem).__name__)!r}: its evaluate() wrote "
                            f"into the positions it was given ({shorten(str(exc), 120)}); they are the swarm's own "
                            f"rows, read-only: copy them first (X = X.copy()) and change the copy"
                        ) from exc
                    raise
                if not constrained and not (type(value) is np.ndarray and value.dtype is FLOAT
                                            and value.shape == (X.shape[0],)):
                    self._asked = True
                    value = self._checked_costs(value)
                    self._asked = False
                X = self._pending = send(value)
        except StopIteration:
            self._pending = None
            self._gen = None
            self._elapsed = time.perf_counter() - self._run.t0

    # ------------------------------------------------------------------ misc
    def __getstate__(self):
        """An optimizer pickles as its configuration, ready for a new run (a finished run's result
        stays with :meth:`result`). One with a run in progress refuses: the run is a generator that
        no copy could carry on, so a copy would silently have lost it (take a checkpoint instead)."""
        if self._run is not None and not self.done:
            raise UsageError(
                f"cannot pickle optimizer {self.name!r} in the middle of a run: a copy could not carry the run on; "
                f"save checkpoint() (or pass checkpoint=FILE) to resume it later, or pickle it before start()"
            )
        return {k: v for k, v in self.__dict__.items() if k not in ("_run", "_gen", "_pending", "_asked", "_method",
                                                                    "_elapsed")}

    def __repr__(self) -> str:
        return f"<Optimizer {self.name!r} {self.params}>"


class ReadOnlyCallback:
    """A callback that is handed a read-only view of the state: a copy whose arrays are not
    writeable, so a callback cannot change the run (or its reported best) behind the engine's
    back. An exception the callback raises becomes a :class:`ConfigError` naming it (the
    original chained as the cause): writing into the view's arrays is one."""

    def __init__(self, callback: Callback):
        self.callback = callback

    def __call__(self, state: SwarmState, ctx: RunContext):
        try:
            return self.callback(read_only_view(state), ctx)
        except MetaswarmError:
            raise
        except Exception as exc:
            name = getattr(self.callback, "__name__", type(self.callback).__name__)
            extra = " (the state a callback gets is read-only: read it, do not write into it)" \
                if isinstance(exc, ValueError) and "read-only" in str(exc) else ""
            raise ConfigError(f"callback {name} raised {type(exc).__name__} after iteration {state.iteration}: "
                              f"{str(exc)[:120]}{extra}") from exc


def read_only_view(state: SwarmState) -> SwarmState:
    """A copy of ``state`` whose array fields are not writeable."""
    view = state.copy()
    for value in view.__dict__.values():
        if isinstance(value, np.ndarray):
            value.flags.writeable = False
    return view


def read_only_callbacks(callbacks: Iterable[Callback]) -> tuple[ReadOnlyCallback, ...]:
    """``callbacks`` wrapped in :class:`ReadOnlyCallback`, or a :class:`ConfigError` naming the first
    one that is not callable."""
    if callable(callbacks) or isinstance(callbacks, (str, bytes)):
        raise ConfigError("callbacks: expected a list of functions callback(state, ctx), got one "
                          f"{type(callbacks).__name__}; write callbacks=[f]")
    try:
        items = list(callbacks)
    except TypeError:
        raise ConfigError(f"callbacks: expected a list of functions callback(state, ctx), got "
                          f"{type(callbacks).__name__}") from None
    for number, callback in enumerate(items):
        if not callable(callback):
            raise ConfigError(f"callbacks[{number}] = {callback!r:.60} is not callable: a callback is a function "
                              f"callback(state, ctx)")
    return tuple(c if isinstance(c, ReadOnlyCallback) else ReadOnlyCallback(c) for c in items)


def wrote_into_positions(exc: BaseException) -> bool:
    """True if ``exc`` (or the exception it was raised from) is numpy's refusal to write into a
    read-only array, which is what a problem that writes into its batch of positions gets."""
    while exc is not None:
        if isinstance(exc, ValueError) and not isinstance(exc, MetaswarmError) and "read-only" in str(exc):
            return True
        exc = exc.__cause__
    return False


def constraint_method_for(space: Any, method: ConstraintMethod | None) -> ConstraintMethod:
    """The method a run on ``space`` uses: ``method``, else the problem's own
    ``constraint_handling`` (a :class:`ConstraintMethod`), else ``feasibility`` (C6)."""
    if method is None:
        method = getattr(space, "constraint_handling", None)
    if method is None:
        from metaswarm.constraints.methods import Feasibility

        return Feasibility()
    if not isinstance(method, ConstraintMethod):
        raise ConfigError(f"constraint_handling = {method!r} is invalid: pass a ConstraintMethod, "
                          f"e.g. metaswarm.constraints.Feasibility(), or a registered name where one is taken")
    return method
