"""The constraint model (spec C1, C2): a batch evaluation with constraint values, and its violation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from metaswarm.base.errors import ConfigError

#: ``δ`` of C2: an equality constraint ``|h(x)| ≤ δ`` counts as met (CEC 2006/2010, COCO).
EQUALITY_TOLERANCE = 1e-4


@dataclass(frozen=True)
class Evaluation:
    """What a constrained problem's ``evaluate(X)`` returns for a batch of ``n`` rows (C1).

    ``costs`` (n,) the objective ``f``; ``ineq`` (n, n_ieq) the values ``g_j(x)``, met when
    ``≤ 0``; ``eq`` (n, n_eq) the values ``h_k(x)``, met when ``|h| ≤ δ``. Either constraint
    array may be ``None`` (none of that kind).
    """

    costs: np.ndarray
    ineq: np.ndarray | None = None
    eq: np.ndarray | None = None

    @property
    def rows(self) -> int:
        return int(np.shape(self.costs)[0])


def as_evaluation(value, n: int, n_ieq: int = 0, n_eq: int = 0, *, where: str = "evaluate") -> Evaluation:
    """``value`` (an :class:`Evaluation`, a ``(costs, G[, H])`` tuple, or plain costs) checked
    against ``n`` rows and the declared constraint counts, as float arrays; else a
    :class:`~metaswarm.base.errors.ConfigError` naming what is off."""
    if isinstance(value, Evaluation):
        costs, ineq, eq = value.costs, value.ineq, value.eq
    elif isinstance(value, tuple) and 2 <= len(value) <= 3:
        costs, ineq, eq = (*value, None)[:3]
    else:
        costs, ineq, eq = value, None, None
    try:
        costs = np.asarray(costs, dtype=float)
        ineq = None if ineq is None else np.asarray(ineq, dtype=float)
        eq = None if eq is None else np.asarray(eq, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: costs and constraint values must be numbers") from None
    if costs.shape != (n,):
        raise ConfigError(f"{where}: expected {n} costs, got an array of shape {costs.shape}")
    for name, values, count in (("inequality", ineq, n_ieq), ("equality", eq, n_eq)):
        if values is None:
            if count:
                raise ConfigError(f"{where}: the problem declares {count} {name} constraint(s) but returned no values")
            continue
        if values.ndim == 1 and count == 1:
            values = values[:, None]
        if values.shape != (n, count):
            raise ConfigError(f"{where}: expected {name} constraint values of shape {(n, count)}, got {values.shape}")
    if ineq is not None and ineq.ndim == 1:
        ineq = ineq[:, None]
    if eq is not None and eq.ndim == 1:
        eq = eq[:, None]
    return Evaluation(costs, ineq, eq)


def violation(evaluation: Evaluation, *, tolerance: float = EQUALITY_TOLERANCE,
              ineq_scale: np.ndarray | None = None, eq_scale: np.ndarray | None = None) -> np.ndarray:
    """``v(x) = Σ_j max(0, g_j(x))/s_j + Σ_k max(0, |h_k(x)| − δ)/s_k`` per row (C2).

    The scales ``s`` are those the problem states (its ``constraint_scales``), else 1 (raw). A
    NaN constraint value counts as violated by ``inf``: a row that cannot be judged is not feasible.
    """
    n = evaluation.rows
    total = np.zeros(n)
    if evaluation.ineq is not None:
        terms = np.maximum(evaluation.ineq, 0.0)
        if ineq_scale is not None:
            terms = terms / ineq_scale
        total = total + terms.sum(axis=1)
    if evaluation.eq is not None:
        terms = np.maximum(np.abs(evaluation.eq) - tolerance, 0.0)
        if eq_scale is not None:
            terms = terms / eq_scale
        total = total + terms.sum(axis=1)
    return np.where(np.isnan(total), np.inf, total)
