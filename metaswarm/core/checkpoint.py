"""Checkpoints of a single run: the explicit state at an iteration boundary, to resume from.

A :class:`Checkpoint` holds everything the engine needs to continue a run exactly: the swarm
state's fields (positions, costs, velocities, personal bests, ...), the random generator's
state, the counters (iteration, evaluations, invalid costs, last improvement), the run's
planned length ``Nc`` (A17) and the convergence history so far. No generator or operator is
stored: operators keep no state of their own (they return new state fields), so the engine
rebuilds its loop from these values and the resumed run draws exactly the numbers the
uninterrupted run would have drawn.

>>> import metaswarm as ms
>>> from metaswarm.core.checkpoint import Checkpoint
>>> # opt.run(problem, termination, seed=1, checkpoint="run.ckpt", checkpoint_every=10)
>>> # opt.run(problem, termination, resume="run.ckpt")   # same Result as without interruption

The file is a pickle of plain values (numpy arrays, numbers, strings), written atomically;
load checkpoints only from sources you trust, as with any pickle.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.errors import ConfigError

FORMAT = "metaswarm-checkpoint"
VERSION = 2


@dataclass
class Checkpoint:
    """The state of a run after iteration ``iteration`` (see the module docstring)."""

    algorithm: str
    params: dict[str, Any]
    problem: str
    lower: np.ndarray
    upper: np.ndarray
    seed: int
    rng_state: dict[str, Any]
    state: dict[str, Any]
    planned_iterations: int
    elapsed_s: float
    #: :meth:`RunLedger.fields <metaswarm.core.ledger.RunLedger.fields>`: FE bookkeeping and history
    ledger: dict[str, Any] = field(default_factory=dict)
    #: the comparison rule's run state (e.g. ε's level, C7)
    rule_state: dict[str, Any] = field(default_factory=dict)

    @property
    def iteration(self) -> int:
        return int(self.state["iteration"])

    @property
    def evaluations(self) -> int:
        return int(self.state["evaluations"])

    @property
    def history_best(self) -> list[float]:
        return list(self.ledger.get("history_best", []))

    def save(self, path: str | Path) -> Path:
        """Write the checkpoint atomically: a reader sees the previous checkpoint or this one; a file
        that cannot be written raises :class:`~metaswarm.base.errors.OutputError` naming it."""
        from metaswarm.base.io import write_bytes_atomic

        payload = {"format": FORMAT, "version": VERSION, **self.__dict__}
        path = Path(path)
        write_bytes_atomic(path, pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL))  # OutputError names the file
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Checkpoint":
        """Read a checkpoint file; a :class:`ConfigError` says why a file is not one."""
        path = Path(path)
        try:
            payload = pickle.loads(path.read_bytes())
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such checkpoint file") from None
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from None
        except Exception:
            raise ConfigError(f"{path}: not a metaswarm checkpoint (unreadable or truncated)") from None
        if not isinstance(payload, dict) or payload.get("format") != FORMAT:
            raise ConfigError(f"{path}: not a metaswarm checkpoint")
        if payload.get("version") != VERSION:
            raise ConfigError(f"{path}: checkpoint format version {payload.get('version')!r}; this metaswarm reads version {VERSION}")
        fields = {k: v for k, v in payload.items() if k in cls.__dataclass_fields__}
        try:
            return cls(**fields)
        except TypeError:
            raise ConfigError(f"{path}: incomplete metaswarm checkpoint") from None

    def check_matches(self, algorithm: str, params: dict[str, Any], problem: str, lower, upper) -> None:
        """Raise :class:`ConfigError` unless the run to resume is the one this checkpoint is of."""
        where = f"checkpoint of '{self.algorithm}' on '{self.problem}' (iteration {self.iteration})"
        if algorithm != self.algorithm or params != self.params:
            raise ConfigError(f"{where}: cannot resume with algorithm '{algorithm}' {params}; "
                              f"it was made with {self.params}")
        if problem != self.problem:
            raise ConfigError(f"{where}: cannot resume on problem '{problem}'")
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        if lower.shape != self.lower.shape or not (np.array_equal(lower, self.lower) and np.array_equal(upper, self.upper)):
            raise ConfigError(f"{where}: the problem's bounds differ from the checkpoint's "
                              f"(dimension {lower.shape[0]} vs {self.lower.shape[0]})")

    def __repr__(self) -> str:
        return (f"<Checkpoint {self.algorithm!r} on {self.problem!r}: iteration {self.iteration}, "
                f"{self.evaluations} evaluations>")
