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


@dataclass
class Result:
    """Outcome of one run.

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

    def to_dict(self) -> dict[str, Any]:
        d = _json_value(asdict(self))
        d["best_x"] = [_json_float(float(v)) for v in self.best_x]
        d["best_cost"] = _json_float(float(self.best_cost))
        d["history_iterations"] = [int(v) for v in self.history_iterations]
        d["history_evaluations"] = [int(v) for v in self.history_evaluations]
        d["history_best"] = [_json_float(float(v)) for v in self.history_best]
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
        known = set(cls.__dataclass_fields__)
        return cls(**{k: v for k, v in d.items() if k in known})

    @classmethod
    def from_json(cls, text: str) -> "Result":
        return cls.from_dict(json.loads(text))

    def save(self, path: str | Path) -> None:
        """Write the JSON atomically (a temporary file renamed into place)."""
        from .io import write_text_atomic

        write_text_atomic(Path(path), self.to_json(indent=2))

    def __eq__(self, other: object) -> bool:
        """Same outcome: every field but the wall time ``elapsed_s``."""
        if not isinstance(other, Result):
            return NotImplemented
        a, b = self.to_dict(), other.to_dict()
        a.pop("elapsed_s")
        b.pop("elapsed_s")
        return a == b
