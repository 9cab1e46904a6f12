"""The engine: one run of a schedule of pipelines, as a generator of batches to evaluate.

:class:`Run` holds everything one run changes (the swarm state, the context with its random
generator and comparison rule, the :class:`~metaswarm.core.ledger.RunLedger`) and
:meth:`Run.batches` is the loop: it yields every batch to evaluate and receives its evaluation,
so :class:`~metaswarm.core.optimizer.Optimizer` serves ``run`` and ``ask``/``tell`` with one code
path. :meth:`Run.checkpoint` and :meth:`Run.restore` are the one call each that save and resume it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.errors import ConfigError, shorten
from metaswarm.base.limits import population_size_of
from metaswarm.constraints.model import as_evaluation, violation as violation_of
from metaswarm.constraints.rule import ComparisonRule
from metaswarm.core.checkpoint import COST_RTOL, Checkpoint, evaluate_objective, fingerprint, remove_stale_temporaries
from metaswarm.core.ledger import RunLedger
from metaswarm.core.pipeline import Evaluate, Pipeline, Schedule
from metaswarm.core.state import STANDARD_FIELDS, RunContext, SwarmState
from metaswarm.core.termination import Progress, Termination, limits

#: ``callback(state, ctx)`` is called after every iteration; returning ``True`` stops the run.
Callback = Callable[[SwarmState, RunContext], "bool | None"]


def read_only(batch: np.ndarray) -> np.ndarray:
    """``batch`` (a view of the swarm's positions) made read-only, as every batch is handed out:
    a problem that writes into its input gets numpy's ``ValueError`` instead of silently
    changing the swarm, at the price of no copy."""
    batch.setflags(write=False)
    return batch


class Run:
    """One run of ``init`` then ``schedule`` on ``space`` (see :meth:`batches`)."""

    def __init__(self, *, init: Pipeline, schedule: Schedule, space: Any, ctx: RunContext, seed: int,
                 termination: Termination, callbacks: Iterable[Callback] = (), x0: np.ndarray | None = None,
                 checkpoint_to: tuple[Path, int] | None = None, describe: Callable[[], dict] | None = None):
        self.init, self.schedule, self.space, self.ctx, self.seed = init, schedule, space, ctx, seed
        self.termination = termination
        self.max_iterations, max_fe = limits(termination)
        self.max_fe = max_fe if max_fe is not None else math.inf
        self.other_criteria = tuple(
            c for c in termination.criteria if c.reason not in ("max_iterations", "max_evaluations")
        )
        self.callbacks = tuple(callbacks)
        self.x0 = x0
        self.checkpoint_to = checkpoint_to
        if checkpoint_to is not None:  # what a run killed while writing its checkpoint left behind
            remove_stale_temporaries(Path(checkpoint_to[0]))
        self.describe = describe or dict
        self.n_ieq = int(getattr(space, "n_ieq", 0) or 0)
        self.n_eq = int(getattr(space, "n_eq", 0) or 0)
        self.constrained = bool(self.n_ieq or self.n_eq)
        d = ctx.dimension
        self.state = SwarmState(
            X=np.empty((0, d)), costs=np.empty(0), best_x=None, best_cost=math.inf, iteration=0, evaluations=0,
        )
        if self.constrained:
            self.state.update({"violation": np.empty(0), "best_violation": math.inf})
        self.ledger = RunLedger()
        self.stop_reason: str | None = None
        self.t0 = time.perf_counter()
        self.at_boundary = False
        self.started_rule = False

    # ------------------------------------------------------------------ checkpoints
    _fingerprint: dict | None = None

    def fingerprint(self) -> dict:
        """The :func:`~metaswarm.core.checkpoint.fingerprint` of the run's problem (computed once)."""
        if self._fingerprint is None:
            self._fingerprint = fingerprint(self.space, self.ctx.lower, self.ctx.upper)
        return self._fingerprint

    def checkpoint(self) -> Checkpoint:
        """The run's explicit state at this iteration boundary."""
        return Checkpoint(
            **self.describe(), lower=self.ctx.lower.copy(), upper=self.ctx.upper.copy(), seed=self.seed,
            rng_state=self.ctx.rng.bit_generator.state, state=self.state.copy().fields(),
            planned_iterations=self.ctx.planned_iterations, elapsed_s=time.perf_counter() - self.t0,
            ledger=self.ledger.fields(), rule_state=self.ctx.rule.state(), fingerprint=dict(self.fingerprint()),
        )

    def check_resumable(self, ckpt: Checkpoint, may_leave_box: bool = False) -> None:
        """Refuse ``ckpt`` unless it is a state this run can continue from: the same problem (by
        its fingerprint), positions of this box, the best cost the problem gives the best
        position, a rule state of this run's rule, and a budget not already overspent."""
        where = f"checkpoint at iteration {ckpt.iteration}"
        ckpt.check_fingerprint(self.fingerprint())
        st = ckpt.state
        lower, upper = self.ctx.lower, self.ctx.upper
        if not may_leave_box:
            for name in ("X", "best_x"):
                value = st.get(name)
                if value is not None and not np.all((value >= lower) & (value <= upper)):
                    raise ConfigError(f"{where}: state.{name} has positions outside the problem's bounds")
        # at an iteration boundary the state holds what setup() made and what the iterations read
        made = {f for op in self.schedule.operators for f in getattr(op, "setup_provides", ())}
        read = {f for op in self.schedule.operators for f in op.requires}
        provided = set(STANDARD_FIELDS) | made | (read & {f for op in self.init.operators for f in op.provides})
        if self.constrained:
            provided |= {"violation", "best_violation"}
        else:  # an unconstrained run keeps no violations beside its costs (C9, row_violation)
            provided = {f for f in provided if not f.endswith("violation")}
        missing = sorted(provided - set(st))
        if missing:
            raise ConfigError(f"{where}: state has no field(s) {', '.join(missing)}, which the algorithm's operators read")
        n = st["X"].shape[0]
        per_pass = max([self.init.evaluations_per_pass] + [ph.pipeline.evaluations_per_pass for ph in self.schedule.phases])
        rows = max(n, population_size_of(self) or 0)  # the largest population_size of the run's operators
        spent = [0] + list(ckpt.ledger["history_evaluations"])
        if any(b - a > per_pass * rows for a, b in zip(spent, spent[1:])):
            raise ConfigError(f"{where}: ledger.history_evaluations counts more evaluations in one iteration than "
                              f"{per_pass} evaluation step(s) of {rows} rows spend")
        for name in self.ctx.per_individual:
            value = st.get(name)
            if isinstance(value, np.ndarray) and value.shape[:1] != (n,):
                raise ConfigError(f"{where}: state.{name} has {value.shape[0] if value.ndim else 0} rows, the "
                                  f"population {n}")
        if not self.constrained and st["best_x"] is not None:
            again = evaluate_objective(self.space, st["best_x"][None, :])
            if again is not None and not np.isclose(again[0], st["best_cost"], rtol=COST_RTOL, atol=0.0):
                raise ConfigError(f"{where}: state.best_cost = {st['best_cost']!r}, but the problem's cost of "
                                  f"state.best_x is {float(again[0])!r}")
        live = self.ctx.rule.state()
        if set(ckpt.rule_state) != set(live) or not all(
                isinstance(ckpt.rule_state[k], type(v)) or (isinstance(v, float) and type(ckpt.rule_state[k]) is int)
                for k, v in live.items()):
            raise ConfigError(f"{where}: rule_state {shorten(repr(ckpt.rule_state), 80)} is not a state of this run's "
                              f"comparison rule (fields {sorted(live)})")
        if ckpt.evaluations > self.max_fe:
            raise ConfigError(f"{where}: {ckpt.evaluations:,} evaluations are already spent, more than the budget of "
                              f"{int(self.max_fe):,}: nothing is left to resume; give a budget larger than "
                              f"{ckpt.evaluations:,}")
        if self.max_iterations is not None and ckpt.iteration > self.max_iterations:
            raise ConfigError(f"{where}: {ckpt.iteration} iterations are already done, more than the limit of "
                              f"{self.max_iterations}: nothing is left to resume; give more iterations")

    def restore(self, ckpt: Checkpoint, may_leave_box: bool = False) -> None:
        """Put the run back in the state of ``ckpt`` (an iteration boundary), once
        :meth:`check_resumable` accepted it."""
        self.check_resumable(ckpt, may_leave_box)
        self.ctx.rng.bit_generator.state = ckpt.rng_state
        self.ctx.planned_iterations = ckpt.planned_iterations
        self.state = SwarmState(**{k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in ckpt.state.items()})
        self.ledger = RunLedger.from_fields(ckpt.ledger)
        self.ctx.rule.restore(ckpt.rule_state)
        self.started_rule = True
        self.t0 = time.perf_counter() - ckpt.elapsed_s

    # ------------------------------------------------------------------ the loop
    def book(self, X: np.ndarray, k: int, value: Any) -> bool:
        """Book the evaluation of the first ``k`` rows of ``X``; True when the FE budget is spent."""
        if self.constrained:
            ev = as_evaluation(value, k, self.n_ieq, self.n_eq, where="tell()")
            v = violation_of(ev, ineq_scale=getattr(self.space, "ineq_scale", None),
                             eq_scale=getattr(self.space, "eq_scale", None))
            if not self.started_rule:
                self.ctx.rule.start(v, self.ctx.planned_iterations)
                self.started_rule = True
            self.ledger.account_constrained(self.state, X, k, ev.costs, v, self.ctx.rule, ev)
        else:
            self.ledger.account(self.state, X, k, value)
        return self.state.evaluations >= self.max_fe

    def _pass(self, steps):
        """Run ``steps`` once, yielding at every EVALUATE; returns True when the FE budget is spent.

        The per-step work is inlined (no call per step beyond the operator's own ``step``): with
        a swarm of tens of rows, it is a visible share of a generation."""
        st, ctx = self.state, self.ctx
        update = st.update
        for step in steps:
            if type(step) is Evaluate:
                if self.x0 is not None:  # the first evaluation of a run given start points
                    st.X = self._with_start_points(st.X)
                X = st.X
                n = X.shape[0]
                remaining = self.max_fe - st.evaluations
                if remaining >= n:
                    value = yield read_only(X.view())
                    k = n
                else:
                    k = int(remaining)
                    value = yield read_only(X[:k])
                if self.book(X, k, value):
                    self.stop_reason = "max_evaluations"
                    self.ledger.record(st)
                    return True
            else:
                update(step.step(st, ctx))
        return False

    def _with_start_points(self, X: np.ndarray) -> np.ndarray:
        points, self.x0 = self.x0, None
        if points.shape[0] > X.shape[0]:
            raise ConfigError(f"x0 has {points.shape[0]} points, more than the first population of {X.shape[0]}")
        X = X.copy()
        X[: points.shape[0]] = points
        return X

    def batches(self, resumed: bool = False):
        """The run as a generator: yields each batch to evaluate and receives its evaluation.

        A resumed run (:meth:`restore`) skips the initialisation and the operators' ``setup``
        (their results are in the restored state) and continues after the checkpoint's iteration.
        """
        st, ctx = self.state, self.ctx
        phases = self.schedule.phases
        if not resumed:
            if (yield from self._pass(self.init.steps)):
                return
            self.ledger.record(st)
            progress = self._progress(0)
            for criterion in self.other_criteria:  # e.g. a target cost the initial population meets
                if criterion.met(progress):
                    self.stop_reason = criterion.reason
                    return
            fes_per_iteration = phases[0].pipeline.evaluations_per_pass * st.X.shape[0]
            if self.max_iterations is not None:
                ctx.planned_iterations = self.max_iterations
            elif self.max_fe != math.inf and fes_per_iteration > 0:
                ctx.planned_iterations = max(1, int(self.max_fe // fes_per_iteration))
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

        phase_index = 0
        # each phase's steps as their bound step methods, None for EVALUATE: no type test and no
        # attribute look-up per step in the loop
        bound_steps = [tuple(None if type(step) is Evaluate else step.step for step in ph.pipeline.steps)
                       for ph in phases]
        steps = bound_steps[0]
        t = st.iteration
        if resumed:  # a checkpoint taken in a callback may be at the run's last iteration
            stop = "max_evaluations" if st.evaluations >= self.max_fe else self._criteria_stop(t, schedule_end)
            if stop is not None:
                self.stop_reason = stop
                return
        record, callbacks, advance = self.ledger.record, self.callbacks, ctx.rule.advance
        if type(ctx.rule).advance is ComparisonRule.advance:  # a rule without a schedule: nothing to advance
            advance = None
        update = st.__dict__.update  # SwarmState.update, without its frame
        max_iterations, other_criteria = self.max_iterations, self.other_criteria
        constrained, account, max_fe = self.constrained, self.ledger.account, self.max_fe
        checkpoint_to = self.checkpoint_to
        ledger = self.ledger  # record(), inlined below
        record_iteration, record_evaluations, record_best = (
            ledger.history_iterations.append, ledger.history_evaluations.append, ledger.history_best.append)
        while True:
            t += 1
            st.iteration = t
            if advance is not None:
                advance(t)
            while phase_index < len(ends) and t > ends[phase_index]:
                phase_index += 1
                steps = bound_steps[phase_index]
            # one pass of the phase's pipeline: _pass, inlined in the hot loop (no generator per iteration)
            for step in steps:
                if step is None:  # EVALUATE
                    if self.x0 is not None:
                        st.X = self._with_start_points(st.X)
                    X = st.X
                    n = X.shape[0]
                    remaining = max_fe - st.evaluations
                    if remaining >= n:
                        batch = X.view()
                        batch.setflags(write=False)  # read_only(), inlined
                        value = yield batch
                        k = n
                    else:
                        k = int(remaining)
                        value = yield read_only(X[:k])
                    if constrained:
                        spent = self.book(X, k, value)
                    else:  # book(), unconstrained
                        account(st, X, k, value)
                        spent = st.evaluations >= max_fe
                    if spent:
                        self.stop_reason = "max_evaluations"
                        record(st)
                        return
                else:
                    update(step(st, ctx))
            record_iteration(st.iteration)
            record_evaluations(st.evaluations)
            record_best(st.best_cost)
            stop = None
            if callbacks:
                self.at_boundary = True
                for callback in callbacks:
                    if callback(st, ctx):
                        stop = "callback"
                self.at_boundary = False
            if max_iterations is not None and t >= max_iterations:
                stop = "max_iterations"
            elif schedule_end is not None and t >= schedule_end:  # _criteria_stop(), its cheap part inlined
                stop = "schedule_complete"
            elif other_criteria:
                stop = self._criteria_stop(t, schedule_end) or stop
            if stop is not None:
                self.stop_reason = stop
                return
            if checkpoint_to is not None and t % checkpoint_to[1] == 0:
                self.checkpoint().save(checkpoint_to[0])

    def _progress(self, t: int) -> Progress:
        st = self.state
        best = st.best_cost
        if self.constrained and not st.best_violation <= 0:
            best = math.inf  # an infeasible best meets no target (C9)
        return Progress(t, st.evaluations, best, self.t0, self.ledger.last_improvement)

    def _criteria_stop(self, t: int, schedule_end: int | None) -> str | None:
        """The termination criterion met after iteration ``t``, if any."""
        if self.max_iterations is not None and t >= self.max_iterations:
            return "max_iterations"
        if schedule_end is not None and t >= schedule_end:
            return "schedule_complete"
        if self.other_criteria:
            progress = self._progress(t)
            for criterion in self.other_criteria:
                if criterion.met(progress):
                    return criterion.reason
        return None

    def _rows_to_evaluate(self, X: np.ndarray) -> int:
        n = X.shape[0]
        remaining = self.max_fe - self.state.evaluations
        return n if remaining >= n else int(remaining)
