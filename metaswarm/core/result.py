"""The :class:`Result` of a run, serialisable to and from JSON."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


def _json_float(v: float) -> float | str:
    return v if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")


def _json_value(v: Any) -> Any:
    """``v`` with every non-finite float, however deeply nested, written as ``"inf"``, ``"-inf"`` or ``"nan"``."""
    if isinstance(v, float):
        return _json_float(v)
    if isinstance(v, dict):
        return {k: _json_value(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_value(x) for x in v]
    return v


def _from_json_float(v) -> float:
    return float(v)


#: The stop reasons scipy would call a success: convergence, a target cost, a stagnation limit.
SUCCESS_REASONS = frozenset({"convergence", "target_cost", "stagnation"})

#: scipy's ``OptimizeResult`` keys, first in :meth:`Result.keys`.
SCIPY_KEYS = ("x", "fun", "nfev", "nit", "status", "success", "message")


@dataclass(repr=False)
class Result:
    """Outcome of one run.

    As ``scipy.optimize.OptimizeResult``: ``x``, ``fun``, ``nfev``, ``nit``, ``status``,
    ``success`` and ``message``, as attributes and as keys (``result["x"]``, ``result.keys()``,
    ``dict(result)``); :meth:`plot` draws the convergence curve and :meth:`to_csv` writes the history.

    ``history_best[i]`` is the best-so-far cost after iteration ``history_iterations[i]``,
    when ``history_evaluations[i]`` FEs had been spent; entry 0 is the initial population
    (iteration 0). ``invalid_evaluations`` counts NaN/inf costs, which the engine treats as worst.
    """

    best_x: np.ndarray
    best_cost: float
    evaluations: int
    iterations: int
    stop_reason: str
    seed: int | None
    elapsed_s: float
    history_iterations: np.ndarray
    history_evaluations: np.ndarray
    history_best: np.ndarray
    invalid_evaluations: int = 0
    algorithm: str = ""
    problem: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    problem_params: dict[str, Any] = field(default_factory=dict)
    #: For a constrained problem (C3): ``method``, the best row's ``violation`` and ``objective``
    #: ``f``, the ``first_feasible_evaluation`` (None: no feasible row was seen) and the best
    #: feasible row ``best_feasible_x`` / ``best_feasible_cost`` (None / inf if none). ``None``
    #: for an unconstrained problem.
    constraints: dict[str, Any] | None = None

    # ------------------------------------------------------------------ constraints (C3)
    @property
    def feasible(self) -> bool:
        """Whether the best row meets every constraint (always True without constraints)."""
        return self.constraints is None or self.constraints["violation"] <= 0

    @property
    def violation(self) -> float:
        """The best row's constraint violation ``v`` (C2); 0 without constraints."""
        return 0.0 if self.constraints is None else float(self.constraints["violation"])

    # ------------------------------------------------------------------ scipy-style views
    @property
    def x(self) -> np.ndarray:
        """``best_x``, under scipy's name."""
        return self.best_x

    @property
    def fun(self) -> float:
        """``best_cost``, under scipy's name."""
        return self.best_cost

    @property
    def nfev(self) -> int:
        """``evaluations``, under scipy's name."""
        return self.evaluations

    @property
    def nit(self) -> int:
        """``iterations``, under scipy's name."""
        return self.iterations

    @property
    def success(self) -> bool:
        """As ``scipy.optimize.OptimizeResult.success``: True when the run converged (``tol`` /
        ``atol``, a stagnation limit) or reached its target cost, with a finite, feasible best;
        False when a budget (iterations, evaluations, time, the algorithm's planned length) ran
        out first, when a callback stopped it, or while it is still running."""
        return self.status == 0

    @property
    def status(self) -> int:
        """scipy's termination code: 0 converged or target reached, 1 a budget ran out, 2 stopped
        by a callback, 3 no finite (or no feasible) cost was found, -1 still running."""
        if self.stop_reason == "running":
            return -1
        if not (math.isfinite(self.best_cost) and self.feasible):
            return 3
        if self.stop_reason in SUCCESS_REASONS:
            return 0
        return 2 if self.stop_reason == "callback" else 1

    @property
    def message(self) -> str:
        """Why the run stopped, in words (as ``scipy.optimize.OptimizeResult.message``)."""
        reasons = {
            "max_iterations": f"Iteration budget reached ({self.iterations} iterations) before convergence.",
            "max_evaluations": f"Evaluation budget reached ({self.evaluations} evaluations) before convergence.",
            "target_cost": "Target cost reached.",
            "convergence": "Optimization converged (the tolerance tol/atol is met).",
            "schedule_complete": f"The algorithm's schedule is complete ({self.iterations} iterations).",
            "stagnation": "No improvement for the set number of iterations.",
            "wall_time": "Time limit reached.",
            "callback": "Stopped by a callback.",
            "running": "The run is still in progress.",
        }
        text = reasons.get(self.stop_reason, f"Stopped: {self.stop_reason}.")
        if not self.feasible:
            text += f" No feasible point was found (best violation {self.violation:.3g})."
        if not math.isfinite(self.best_cost):
            text += f" No finite cost was found in {self.evaluations} evaluations."
        elif self.invalid_evaluations:
            text += f" {self.invalid_evaluations} evaluations gave NaN/inf (treated as worst)."
        return text

    # ------------------------------------------------------------------ dict access, as OptimizeResult
    def keys(self) -> list[str]:
        """The names ``result[name]`` accepts: scipy's (``x``, ``fun``, ``nfev``, ``nit``,
        ``status``, ``success``, ``message``) then metaswarm's fields."""
        return [*SCIPY_KEYS, *self.__dataclass_fields__]

    def __getitem__(self, key: str) -> Any:
        if not isinstance(key, str) or key not in self.keys():
            raise KeyError(key)
        return getattr(self, key)

    def __contains__(self, key: object) -> bool:
        return isinstance(key, str) and key in self.keys()

    def __iter__(self):
        return iter(self.keys())

    def __len__(self) -> int:
        return len(self.keys())

    def get(self, key: str, default: Any = None) -> Any:
        return self[key] if key in self else default

    def values(self) -> list[Any]:
        return [self[k] for k in self.keys()]

    def items(self) -> list[tuple[str, Any]]:
        return [(k, self[k]) for k in self.keys()]

    def __repr__(self) -> str:
        shown = ", ".join(f"{v:.6g}" for v in self.best_x[:6]) + (", ..." if self.best_x.size > 6 else "")
        return (f"Result(algorithm={self.algorithm!r}, problem={self.problem!r}, best_cost={self.best_cost:.6g}, "
                f"best_x=[{shown}] (d={self.best_x.size}), evaluations={self.evaluations}, "
                f"iterations={self.iterations}, stop_reason={self.stop_reason!r}, seed={self.seed}, "
                f"elapsed_s={self.elapsed_s:.3g})")

    # ------------------------------------------------------------------ history
    def history_csv(self) -> str:
        """The convergence history as CSV: ``iteration,evaluations,best_cost``, one row per record."""
        rows = ["iteration,evaluations,best_cost"]
        rows += [f"{int(i)},{int(e)},{float(b)!r}" for i, e, b in
                 zip(self.history_iterations, self.history_evaluations, self.history_best)]
        return "\n".join(rows) + "\n"

    def to_csv(self, path: str | Path) -> Path:
        """Write :meth:`history_csv` to ``path`` (atomically); returns the path."""
        from metaswarm.base.io import write_text_atomic

        path = Path(path)
        write_text_atomic(path, self.history_csv())
        return path

    def plot(self, path: str | Path | None = None, *, axis: str = "iterations", title: str | None = None):
        """The convergence curve (best cost so far). With ``path``: saved there, the path returned;
        without: the :class:`matplotlib.figure.Figure`, to show, save or draw on."""
        from metaswarm.base.plotting import convergence_band, convergence_figure

        key = "history_iterations" if axis == "iterations" else "history_evaluations"
        if axis not in ("iterations", "evaluations"):
            raise ValueError("axis must be 'iterations' or 'evaluations'")
        band = convergence_band([(getattr(self, key), self.history_best)])
        title = f"{self.algorithm} on {self.problem}" if title is None else title
        fig = convergence_figure({self.algorithm or "run": band},
                                 xlabel="iteration" if axis == "iterations" else "function evaluations", title=title)
        if path is None:
            return fig
        from metaswarm.base.plotting import save_figure

        return save_figure(fig, path, dpi=110)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        d = _json_value(asdict(self))
        d["best_x"] = [_json_float(float(v)) for v in self.best_x]
        d["best_cost"] = _json_float(float(self.best_cost))
        d["history_iterations"] = [int(v) for v in self.history_iterations]
        d["history_evaluations"] = [int(v) for v in self.history_evaluations]
        d["history_best"] = [_json_float(float(v)) for v in self.history_best]
        if self.constraints is None:
            del d["constraints"]
        else:
            c = dict(self.constraints)
            for key in ("violation", "objective", "best_feasible_cost"):
                c[key] = _json_float(float(c[key]))
            if c.get("best_feasible_x") is not None:
                c["best_feasible_x"] = [_json_float(float(v)) for v in c["best_feasible_x"]]
            d["constraints"] = c
        return d

    def to_json(self, **kwargs) -> str:
        """Standard JSON (RFC 8259): non-finite numbers are the strings ``"inf"``, ``"-inf"``, ``"nan"``."""
        return json.dumps(self.to_dict(), allow_nan=False, **kwargs)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Result":
        d = dict(d)
        d["best_x"] = np.asarray([_from_json_float(v) for v in d["best_x"]], dtype=float)
        d["best_cost"] = _from_json_float(d["best_cost"])
        d["elapsed_s"] = _from_json_float(d["elapsed_s"])
        d["history_iterations"] = np.asarray(d["history_iterations"], dtype=np.int64)
        d["history_evaluations"] = np.asarray(d["history_evaluations"], dtype=np.int64)
        d["history_best"] = np.asarray([_from_json_float(v) for v in d["history_best"]], dtype=float)
        if d.get("constraints") is not None:
            c = dict(d["constraints"])
            for key in ("violation", "objective", "best_feasible_cost"):
                c[key] = _from_json_float(c[key])
            if c.get("best_feasible_x") is not None:
                c["best_feasible_x"] = np.asarray([_from_json_float(v) for v in c["best_feasible_x"]], dtype=float)
            d["constraints"] = c
        known = set(cls.__dataclass_fields__)
        return cls(**{k: v for k, v in d.items() if k in known})

    @classmethod
    def from_json(cls, text: str) -> "Result":
        return cls.from_dict(json.loads(text))

    def save(self, path: str | Path) -> None:
        """Write the JSON atomically (a temporary file renamed into place)."""
        from metaswarm.base.io import write_text_atomic

        write_text_atomic(Path(path), self.to_json(indent=2))

    def __eq__(self, other: object) -> bool:
        """Same outcome: every field but the wall time ``elapsed_s``."""
        if not isinstance(other, Result):
            return NotImplemented
        a, b = self.to_dict(), other.to_dict()
        a.pop("elapsed_s")
        b.pop("elapsed_s")
        return a == b
