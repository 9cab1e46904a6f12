"""Constraints given as functions, in scipy's form (spec C1): what ``minimize(..., constraints=...)``
and :class:`~metaswarm.core.problem.FunctionProblem` take.

Accepted, alone or in a list:

- scipy's dicts ``{'type': 'ineq' | 'eq', 'fun': f, 'args': (...)}``: ``'ineq'`` means
  ``f(x) ≥ 0`` (scipy's sign), so its C1 value is ``g = −f(x)``; ``'eq'`` means ``f(x) = 0``;
- ``scipy.optimize.NonlinearConstraint(fun, lb, ub)`` (or any object with ``fun``, ``lb``,
  ``ub``): ``lb ≤ fun(x) ≤ ub`` componentwise; a component with ``lb == ub`` is one equality
  ``fun(x) − lb = 0``, else each finite side is one inequality (``lb − fun(x) ≤ 0``,
  ``fun(x) − ub ≤ 0``).

``f`` may return one number or an array of them (several constraints of one kind). With
``vectorized=True`` (as for the objective), every constraint function takes the whole batch
``X`` (n, d) and returns ``(n,)`` or ``(n, m)``; else it takes one point ``x`` (d,) and is
called row by row. How many values each function returns is learnt from one call at the
centre of the box, when the problem is made.

:func:`call_user_function` and :func:`user_values` are the one place where what a user's
function returns (the objective of :class:`~metaswarm.core.problem.FunctionProblem` and every
constraint function) is converted and checked: real numbers only, a :class:`ConfigError` naming
the call, the row and the value otherwise.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from metaswarm.base.errors import ConfigError, MetaswarmError, shorten


@dataclass(frozen=True)
class ConstraintFunction:
    """One function of a constraint and how its values map onto C1's ``G`` and ``H``.

    ``fun(x, *args)`` gives raw values ``r``; the inequality columns are ``ineq_sign·r − ineq_shift``
    (one row per selected component) and the equality columns ``r − eq_shift``. The masks and
    shifts are set once the number of values is known (:meth:`sized`).
    """

    fun: Callable[..., Any]
    args: tuple = ()
    kind: str = "ineq"  # "ineq" (scipy sign: fun ≥ 0), "eq", or "bounds" (NonlinearConstraint)
    lb: Any = None
    ub: Any = None
    label: str = "constraint"

    def raw(self, X: np.ndarray, vectorized: bool) -> np.ndarray:
        """The raw values for the rows of ``X``, shape ``(n, m)``."""
        n = X.shape[0]
        if vectorized:
            out = self._call(X, f"{self.label}(X) with a batch X of shape {X.shape}")
            if out.ndim == 1 and out.shape[0] == n:
                return out[:, None]
            if out.ndim == 2 and out.shape[0] == n:
                return out
            raise ConfigError(f"{self.label}(X) returned an array of shape {out.shape} for a batch X of shape "
                              f"{X.shape}: expected ({n},) or ({n}, m); a function of one point needs vectorized=False")
        rows = [self._call(X[i], f"{self.label}(x) with one point x of shape {X[i].shape}").reshape(-1)
                for i in range(n)]
        width = {r.shape[0] for r in rows}
        if len(width) > 1:
            raise ConfigError(f"{self.label}(x) returned a different number of values for different points: "
                              f"{sorted(width)}")
        return np.stack(rows) if rows else np.empty((0, 0))

    def _call(self, value, what: str) -> np.ndarray:
        X = value if value.ndim == 2 else value[None, :]
        return call_user_function(self.fun, value, self.args, f"constraint {what}", X)

    def columns(self, raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(G, H)`` columns of raw values ``(n, m)`` in C1's sign (``G ≤ 0``, ``H = 0`` when met)."""
        n, m = raw.shape
        if self.kind == "ineq":
            return -raw, np.empty((n, 0))
        if self.kind == "eq":
            return np.empty((n, 0)), raw
        lb, ub = self.bounds(m)
        equal = lb == ub
        lower_side = np.isfinite(lb) & ~equal
        upper_side = np.isfinite(ub) & ~equal
        G = np.concatenate([lb[lower_side] - raw[:, lower_side], raw[:, upper_side] - ub[upper_side]], axis=1)
        return G, raw[:, equal] - lb[equal]

    def bounds(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        try:
            lb = np.broadcast_to(np.asarray(self.lb, dtype=float), (m,))
            ub = np.broadcast_to(np.asarray(self.ub, dtype=float), (m,))
        except ValueError:
            raise ConfigError(f"{self.label}: lb and ub must have one value or one per component of fun(x) "
                              f"({m})") from None
        if np.isnan(lb).any() or np.isnan(ub).any() or (lb > ub).any():
            raise ConfigError(f"{self.label}: needs lb <= ub, numbers, in every component")
        return lb, ub


# ---------------------------------------------------------------- the one conversion of user values
def _point_text(X: np.ndarray, row: int) -> str:
    x = np.asarray(X)[row] if np.ndim(X) == 2 else np.asarray(X)
    shown = ", ".join(f"{v:.6g}" for v in x[:6]) + (", ..." if x.size > 6 else "")
    return f"x = [{shown}]"


def user_values(out: Any, where: str, X: np.ndarray | None = None) -> np.ndarray:
    """What a user's function returned, as a float array, or a :class:`ConfigError` naming the
    call ``where``, the row and the value. The one conversion of user values (costs, constraint
    values): real numbers only (Python, numpy, or anything registered as
    :class:`numbers.Real`); strings are refused, never parsed ("1.5" is not a cost), and so are
    complex numbers, booleans, ``None``, dicts and other objects. NaN and inf are numbers: the
    engine treats them as worst."""
    if isinstance(out, np.ndarray) and out.dtype.kind in "iuf":
        return out.astype(float, copy=False)
    if isinstance(out, numbers.Real) and not isinstance(out, (bool, np.bool_)):
        try:
            return np.asarray(float(out))
        except OverflowError:
            raise ConfigError(f"{where} returned {shorten(repr(out), 60)}: a number beyond the largest float "
                              f"(about 1.8e308); return float('inf') for a worst value") from None
    bad = _first_non_number(out)
    if bad is None:
        try:
            return np.asarray(out, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise ConfigError(f"{where} returned {shorten(repr(out), 60)}: expected real numbers ({exc})") from None
    index, value = bad
    row = ""
    if index and X is not None and np.ndim(X) == 2 and X.shape[0] > 1 and index[0] < X.shape[0]:
        row = f" at row {index[0]} ({_point_text(X, index[0])})"
    elif X is not None and np.ndim(X) == 2 and X.shape[0] == 1:
        row = f" ({_point_text(X, 0)})"
    kind = type(value).__name__
    hint = " (a string is not parsed as a number)" if isinstance(value, (str, bytes)) else ""
    what = "a constraint value" if where.startswith("constraint") else "a cost"
    raise ConfigError(f"{where} returned {shorten(repr(value), 60)} ({kind}){row}: {what} must be a real "
                      f"number{hint}")


def _first_non_number(out: Any, index: tuple = ()) -> tuple[tuple, Any] | None:
    """The index and value of the first element of ``out`` that is not a real number, or None."""
    if isinstance(out, np.ndarray):
        if out.dtype.kind in "iuf":
            return None
        if out.dtype.kind != "O":
            flat = out.reshape(-1)
            return (np.unravel_index(0, out.shape) if out.size else (), flat[0] if out.size else out)
        out = out.tolist()
    if isinstance(out, (bool, np.bool_)) or not isinstance(out, (numbers.Real, list, tuple)):
        return index, out
    if isinstance(out, (list, tuple)):
        for i, item in enumerate(out):
            found = _first_non_number(item, (*index, i))
            if found is not None:
                return found
    return None


def call_user_function(function: Callable[..., Any], value: np.ndarray, args: tuple, where: str,
                       X: np.ndarray | None = None, hint: str = "") -> np.ndarray:
    """``function(value, *args)`` converted by :func:`user_values`; an exception it raises becomes a
    :class:`ConfigError` naming the call and the point, then ``hint`` (the original exception is
    chained, its traceback kept as the cause)."""
    try:
        out = function(value, *args)
    except MetaswarmError:
        raise
    except Exception as exc:
        at = f" at {_point_text(X, 0)}" if X is not None and np.ndim(X) == 2 and X.shape[0] == 1 else ""
        raise ConfigError(f"{where} raised {type(exc).__name__}: {shorten(str(exc), 120)}{at}"
                          + (f"; {hint}" if hint else "")) from exc
    return user_values(out, where, X)


def constraint_functions(constraints: Any) -> list[ConstraintFunction]:
    """scipy's ``constraints`` argument (a dict, a ``NonlinearConstraint``, or a list of them) as
    :class:`ConstraintFunction` objects; a :class:`ConfigError` names what is wrong."""
    if constraints is None:
        return []
    items = [constraints] if isinstance(constraints, dict) or hasattr(constraints, "fun") else constraints
    if not isinstance(items, Sequence) or isinstance(items, (str, bytes)):
        raise ConfigError(_expected(constraints))
    out = []
    for number, item in enumerate(items, 1):
        label = f"constraint {number}"
        if isinstance(item, dict):
            unknown = set(item) - {"type", "fun", "args", "jac"}
            if unknown:
                raise ConfigError(f"{label}: unknown key(s) {', '.join(sorted(map(str, unknown)))}; a constraint dict "
                                  f"has 'type', 'fun' and optionally 'args' (and 'jac', which is not used)")
            kind = item.get("type")
            if kind not in ("ineq", "eq"):
                raise ConfigError(f"{label}: 'type' = {shorten(repr(kind), 40)} is invalid: 'ineq' (fun(x) >= 0) "
                                  f"or 'eq' (fun(x) = 0)")
            fun = item.get("fun")
            args = item.get("args", ())
            if not isinstance(args, tuple):
                args = (args,)
            if not callable(fun):
                raise ConfigError(f"{label}: 'fun' must be callable, got {type(fun).__name__}")
            out.append(ConstraintFunction(fun, args, kind, label=f"{label} ({kind})"))
        elif hasattr(item, "fun") and hasattr(item, "lb") and hasattr(item, "ub"):
            if not callable(item.fun):
                raise ConfigError(f"{label}: fun must be callable, got {type(item.fun).__name__}")
            out.append(ConstraintFunction(item.fun, (), "bounds", item.lb, item.ub, label=f"{label} (lb <= fun <= ub)"))
        else:
            raise ConfigError(f"{label}: {_expected(item)}")
    return out


def _expected(value) -> str:
    return (f"constraints: expected scipy's form, a dict {{'type': 'ineq' | 'eq', 'fun': f}} or a "
            f"NonlinearConstraint(fun, lb, ub), or a list of them; got {type(value).__name__}")
