"""Checkpoints of a single run: the explicit state at an iteration boundary, to resume from.

One module because the file format, its validation and the problem's fingerprint are one
contract: a field added to one is added to the others.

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

The file format (version 3) holds data only, so reading a checkpoint never runs code: an
uncompressed ``.npz`` archive whose member ``content`` is the JSON text of every field (arrays
replaced by ``{"$array": "a<i>"}``, tuples by ``{"$tuple": [...]}``), whose members ``a0``,
``a1``, ... are the numeric arrays (read with ``allow_pickle=False``) and whose member
``header`` is JSON ``{"format", "version", "checksum"}``, the checksum being the SHA-256 of
the content and of every array's name, dtype, shape and bytes; the zip comment is the SHA-256
of the whole archive (:func:`seal_archive`), so that no byte of the file can change unnoticed.
``numpy.load(path, allow_pickle=False)`` opens the file. A file is written atomically.

Reading validates everything before the run is touched: the checksum (a flipped bit is
refused), every field's presence, type and shape, the counters against the history, the
generator state. Resuming (:meth:`metaswarm.core.engine.Run.restore`) then compares the
checkpoint's :func:`fingerprint` of the problem (name, bounds, parameters, constraint counts
and the costs of a few fixed points) with the problem given, checks the positions against
the bounds and the best cost against the problem's cost of the best position, and refuses a
budget smaller than the one already spent; every refusal says what differs.
"""

from __future__ import annotations

import glob
import hashlib
import io
import json
import math
import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.errors import ConfigError, shorten

FORMAT = "metaswarm-checkpoint"
VERSION = 3

#: the fields of a checkpoint's content, all required
FIELDS = ("algorithm", "params", "problem", "lower", "upper", "seed", "rng_state", "state", "planned_iterations",
          "elapsed_s", "ledger", "rule_state", "fingerprint")
#: state fields every run has (:data:`metaswarm.core.state.STANDARD_FIELDS`)
STATE_FIELDS = ("X", "costs", "best_x", "best_cost", "iteration", "evaluations")
LEDGER_FIELDS = ("invalid", "last_improvement", "history_iterations", "history_evaluations", "history_best",
                 "first_feasible_evaluation", "best_objective", "best_feasible_x", "best_feasible_cost")
#: the fixed points at which :func:`fingerprint` evaluates the problem
PROBE_POINTS = 3
PROBE_SEED = 20_240_611
#: relative tolerance of the probe costs and of the best cost re-evaluated on resume
COST_RTOL = 1e-9
_NUMERIC_KINDS = "biuf"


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
    #: :func:`fingerprint` of the problem the run is on
    fingerprint: dict[str, Any] = field(default_factory=dict)

    @property
    def iteration(self) -> int:
        return int(self.state["iteration"])

    @property
    def evaluations(self) -> int:
        return int(self.state["evaluations"])

    @property
    def history_best(self) -> list[float]:
        return list(self.ledger.get("history_best", []))

    # ------------------------------------------------------------------ the file
    def to_bytes(self) -> bytes:
        """The checkpoint file's bytes (see the module docstring)."""
        arrays: dict[str, np.ndarray] = {}
        content = json.dumps({name: _encode(getattr(self, name), arrays, name) for name in FIELDS},
                             sort_keys=True, allow_nan=True).encode("utf-8")
        header = {"format": FORMAT, "version": VERSION, "checksum": content_checksum(content, arrays)}
        buffer = io.BytesIO()
        np.savez(buffer, header=_text_array(json.dumps(header)), content=np.frombuffer(content, dtype=np.uint8),
                 **arrays)
        return seal_archive(buffer.getvalue())

    def save(self, path: str | Path) -> Path:
        """Write the checkpoint atomically: a reader sees the previous checkpoint or this one; a file
        that cannot be written raises :class:`~metaswarm.base.errors.OutputError` naming it.
        Temporary files that a killed process left beside it are removed first."""
        from metaswarm.base.io import write_bytes_atomic

        path = Path(path)
        remove_stale_temporaries(path)
        write_bytes_atomic(path, self.to_bytes())  # OutputError names the file
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Checkpoint":
        """Read and validate a checkpoint file; a :class:`ConfigError` says why a file is not one."""
        from metaswarm.base.io import read_limited

        path = Path(path)
        remove_stale_temporaries(path)
        try:
            data = read_limited(path)
        except FileNotFoundError:
            raise ConfigError(f"{shorten(path)}: no such checkpoint file") from None
        except IsADirectoryError:
            raise ConfigError(f"{shorten(path)}: is a directory, not a checkpoint file") from None
        except OSError as exc:
            raise ConfigError(f"{shorten(path)}: cannot read: {exc.strerror or exc}") from None
        try:
            return cls.from_bytes(data)
        except ConfigError as exc:
            raise ConfigError(f"{shorten(path)}: {exc}") from None

    @classmethod
    def from_bytes(cls, data: bytes) -> "Checkpoint":
        """The checkpoint in ``data``, validated (see the module docstring)."""
        header, content, arrays = _read_archive(unseal_archive(data))
        if not isinstance(header, dict) or header.get("format") != FORMAT:
            raise ConfigError("not a metaswarm checkpoint")
        if header.get("version") != VERSION:
            raise ConfigError(f"checkpoint format version {shorten(repr(header.get('version')), 20)}; this metaswarm "
                              f"reads version {VERSION} (older checkpoints cannot be resumed: start the run again)")
        if header.get("checksum") != content_checksum(content, arrays):
            raise ConfigError("the checkpoint's checksum does not match its content: the file was changed or "
                              "damaged after it was written")
        try:
            raw = json.loads(content.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise ConfigError("not a metaswarm checkpoint (its content is not JSON)") from None
        if not isinstance(raw, dict):
            raise ConfigError("not a metaswarm checkpoint (its content is not a table)")
        _check_names(raw, FIELDS, "the checkpoint")
        used: set[str] = set()
        values = {name: _decode(raw[name], arrays, used, name) for name in FIELDS}
        unused = sorted(set(arrays) - used)
        if unused:
            raise ConfigError(f"the checkpoint holds arrays no field refers to: {', '.join(unused[:5])}")
        ckpt = cls(**values)
        ckpt.validate()
        return ckpt

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Check every field on its own and against the others; a :class:`ConfigError` names the first wrong one."""
        _check_type("algorithm", self.algorithm, str)
        _check_type("problem", self.problem, str)
        _check_type("params", self.params, dict)
        _check_type("rule_state", self.rule_state, dict)
        _check_type("fingerprint", self.fingerprint, dict)
        lower = _float_vector("lower", self.lower)
        upper = _float_vector("upper", self.upper, lower.shape[0])
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower < upper)):
            raise ConfigError("field lower/upper: not a finite box with lower < upper")
        d = lower.shape[0]
        self.lower, self.upper = lower, upper
        self.seed = _whole("seed", self.seed, 0)
        self.planned_iterations = _whole("planned_iterations", self.planned_iterations, 1)
        if not (_is_number(self.elapsed_s) and math.isfinite(self.elapsed_s) and self.elapsed_s >= 0):
            raise ConfigError(f"field elapsed_s = {shorten(repr(self.elapsed_s), 40)}: must be a number of seconds >= 0")
        check_generator_state(self.rng_state)
        self._validate_state(d)
        self._validate_ledger(d)
        self._validate_fingerprint(d)

    def _validate_state(self, d: int) -> None:
        st = self.state
        _check_type("state", st, dict)
        missing = [k for k in STATE_FIELDS if k not in st]
        if missing:
            raise ConfigError(f"field state: missing {', '.join(missing)}")
        X = st["X"]
        if not (isinstance(X, np.ndarray) and X.ndim == 2 and X.shape[1] == d and X.shape[0] >= 1
                and X.dtype.kind == "f" and np.all(np.isfinite(X))):
            raise ConfigError(f"field state.X: must be a finite float array of shape (n, {d}), n >= 1; got "
                              f"{_describe(X)}")
        n = X.shape[0]
        costs = st["costs"]
        if not (isinstance(costs, np.ndarray) and costs.shape == (n,) and costs.dtype.kind == "f"
                and not np.any(np.isnan(costs))):
            raise ConfigError(f"field state.costs: must be a float array of shape ({n},) without NaN; got "
                              f"{_describe(costs)}")
        iteration = st["iteration"] = _whole("state.iteration", st["iteration"], 0)
        evaluations = st["evaluations"] = _whole("state.evaluations", st["evaluations"], 0)
        if evaluations < 1:
            raise ConfigError("field state.evaluations = 0: a checkpoint is taken after evaluations")
        if not (_is_number(st["best_cost"]) and not math.isnan(st["best_cost"])):
            raise ConfigError(f"field state.best_cost = {shorten(repr(st['best_cost']), 40)}: must be a number")
        best_x = st["best_x"]
        if best_x is not None and not (isinstance(best_x, np.ndarray) and best_x.shape == (d,)
                                       and best_x.dtype.kind == "f" and np.all(np.isfinite(best_x))):
            raise ConfigError(f"field state.best_x: must be a finite float array of shape ({d},) or null; got "
                              f"{_describe(best_x)}")
        if (best_x is None) != (st["best_cost"] == math.inf) and "best_violation" not in st:
            raise ConfigError("field state.best_x/best_cost: a best position needs a finite best cost and the other way "
                              "round")
        if "best_violation" in st and not (_is_number(st["best_violation"]) and st["best_violation"] >= 0):
            raise ConfigError(f"field state.best_violation = {shorten(repr(st['best_violation']), 40)}: must be a "
                              f"number >= 0")
        for name, value in st.items():
            _check_type(f"state.{name}", name, str)
            if isinstance(value, np.ndarray) and value.dtype.kind not in _NUMERIC_KINDS:
                raise ConfigError(f"field state.{name}: an array of {value.dtype} is not run state")
        if iteration == 0 and evaluations > n:
            raise ConfigError(f"field state.evaluations = {evaluations}: more than the {n} rows of the initial "
                              f"population at iteration 0")

    def _validate_ledger(self, d: int) -> None:
        led = self.ledger
        _check_type("ledger", led, dict)
        _check_names(led, LEDGER_FIELDS, "field ledger")
        st = self.state
        led["invalid"] = _whole("ledger.invalid", led["invalid"], 0)
        led["last_improvement"] = _whole("ledger.last_improvement", led["last_improvement"], 0)
        if led["invalid"] > st["evaluations"]:
            raise ConfigError(f"field ledger.invalid = {led['invalid']}: more than the {st['evaluations']} evaluations")
        if led["last_improvement"] > st["iteration"]:
            raise ConfigError(f"field ledger.last_improvement = {led['last_improvement']}: after iteration "
                              f"{st['iteration']}")
        iterations, evaluations, best = (led[k] for k in ("history_iterations", "history_evaluations", "history_best"))
        for name, values in (("history_iterations", iterations), ("history_evaluations", evaluations),
                             ("history_best", best)):
            if not isinstance(values, list) or not values or len(values) != len(iterations):
                raise ConfigError(f"field ledger.{name}: must be a non-empty list as long as history_iterations")
        for name, values in (("history_iterations", iterations), ("history_evaluations", evaluations)):
            if not all(_is_whole(v) and v >= 0 for v in values) or any(b < a for a, b in zip(values, values[1:])):
                raise ConfigError(f"field ledger.{name}: must be whole numbers that never decrease")
        if not all(_is_number(v) and not math.isnan(v) for v in best):
            raise ConfigError("field ledger.history_best: must be numbers")
        # a constrained run's best fitness may rise as its rule tightens (C7); an unconstrained best is elitist
        if "best_violation" not in st and any(b > a for a, b in zip(best, best[1:])):
            raise ConfigError("field ledger.history_best: must never increase (the best-so-far of an elitist run)")
        if iterations[-1] != st["iteration"]:
            raise ConfigError(f"field state.iteration = {st['iteration']}: the history ends at iteration {iterations[-1]}")
        if evaluations[-1] != st["evaluations"]:
            raise ConfigError(f"field state.evaluations = {st['evaluations']}: the history ends at {evaluations[-1]} "
                              f"evaluations")
        if best[-1] != st["best_cost"]:
            raise ConfigError(f"field state.best_cost = {st['best_cost']!r}: the history ends at {best[-1]!r}")
        first = led["first_feasible_evaluation"]
        if first is not None and not (_is_whole(first) and 1 <= first <= st["evaluations"]):
            raise ConfigError(f"field ledger.first_feasible_evaluation = {shorten(repr(first), 40)}: must be null or "
                              f"a whole number from 1 to the evaluations spent")
        for name in ("best_objective", "best_feasible_cost"):
            if not (_is_number(led[name]) and not math.isnan(led[name])):
                raise ConfigError(f"field ledger.{name} = {shorten(repr(led[name]), 40)}: must be a number")
        x = led["best_feasible_x"]
        if x is not None and not (isinstance(x, np.ndarray) and x.shape == (d,) and x.dtype.kind == "f"
                                  and np.all(np.isfinite(x))):
            raise ConfigError(f"field ledger.best_feasible_x: must be null or a finite float array of shape ({d},)")

    def _validate_fingerprint(self, d: int) -> None:
        fp = self.fingerprint
        _check_names(fp, ("problem", "dimension", "params", "n_ieq", "n_eq", "probe"), "field fingerprint")
        if fp["problem"] != self.problem or fp["dimension"] != d:
            raise ConfigError("field fingerprint: its problem or dimension differs from the checkpoint's")
        probe = fp["probe"]
        if probe is not None and not (isinstance(probe, list) and len(probe) == PROBE_POINTS
                                      and all(_is_number(v) for v in probe)):
            raise ConfigError(f"field fingerprint.probe: must be null or {PROBE_POINTS} numbers")
        for name in ("n_ieq", "n_eq"):
            _whole(f"fingerprint.{name}", fp[name], 0)

    # ------------------------------------------------------------------ matching the run
    def check_matches(self, algorithm: str, params: dict[str, Any], problem: str, lower, upper) -> None:
        """Raise :class:`ConfigError` unless the run to resume is the one this checkpoint is of."""
        where = f"checkpoint of '{shorten(self.algorithm, 60)}' on '{shorten(self.problem, 60)}' (iteration {self.iteration})"
        if algorithm != self.algorithm or _plain(params) != _plain(self.params):
            raise ConfigError(f"{where}: cannot resume with algorithm '{algorithm}' {shorten(repr(params), 200)}; "
                              f"it was made with {shorten(repr(self.params), 200)}")
        if problem != self.problem:
            raise ConfigError(f"{where}: cannot resume on problem '{shorten(problem, 60)}'")
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        if lower.shape != self.lower.shape or not (np.array_equal(lower, self.lower) and np.array_equal(upper, self.upper)):
            raise ConfigError(f"{where}: the problem's bounds differ from the checkpoint's "
                              f"(dimension {lower.shape[0]} vs {self.lower.shape[0]})")

    def check_fingerprint(self, current: dict[str, Any]) -> None:
        """Raise :class:`ConfigError` naming every part of :func:`fingerprint` that differs."""
        differ = []
        saved = self.fingerprint
        for name in ("problem", "dimension", "params", "n_ieq", "n_eq"):
            if _plain(saved.get(name)) != _plain(current.get(name)):
                differ.append(f"{name} {shorten(repr(saved.get(name)), 80)} in the checkpoint, "
                              f"{shorten(repr(current.get(name)), 80)} now")
        a, b = saved.get("probe"), current.get("probe")
        if a is not None and b is not None and not np.allclose(a, b, rtol=COST_RTOL, atol=0.0, equal_nan=True):
            differ.append(f"the costs at {PROBE_POINTS} fixed points ({_floats(a)} in the checkpoint, {_floats(b)} now): "
                          f"another function with the same bounds, or one whose costs are not deterministic")
        if differ:
            raise ConfigError(f"checkpoint of '{shorten(self.algorithm, 60)}' on '{shorten(self.problem, 60)}': made on "
                              f"another problem: " + "; ".join(differ))

    def __repr__(self) -> str:
        return (f"<Checkpoint {self.algorithm!r} on {self.problem!r}: iteration {self.iteration}, "
                f"{self.evaluations} evaluations>")


# ---------------------------------------------------------------------------------- fingerprint
def probe_points(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The fixed points of :func:`fingerprint`: ``PROBE_POINTS`` seeded uniform points in the box."""
    rng = np.random.default_rng(PROBE_SEED)
    return lower + (upper - lower) * rng.random((PROBE_POINTS, lower.shape[0]))


def evaluate_objective(space: Any, X: np.ndarray) -> np.ndarray | None:
    """The objective costs of the rows of ``X`` on ``space``, or ``None`` where it cannot say
    (no ``evaluate``, or an evaluation that fails)."""
    evaluate = getattr(space, "evaluate", None)
    if not callable(evaluate):
        return None
    try:
        with np.errstate(all="ignore"):
            value = evaluate(np.array(X, dtype=float))
        n_ieq, n_eq = int(getattr(space, "n_ieq", 0) or 0), int(getattr(space, "n_eq", 0) or 0)
        if n_ieq or n_eq:
            from metaswarm.constraints.model import as_evaluation

            value = as_evaluation(value, X.shape[0], n_ieq, n_eq, where="the checkpoint's probe").costs
        costs = np.asarray(value, dtype=float).reshape(-1)
    except Exception:  # a probe that fails is left out; the run itself reports the problem's errors
        return None
    return costs if costs.shape == (X.shape[0],) else None


def fingerprint(space: Any, lower: np.ndarray, upper: np.ndarray) -> dict[str, Any]:
    """What identifies the problem of a run: name, dimension, parameters, constraint counts and
    the costs of :func:`probe_points` (which tell apart two functions with the same bounds)."""
    costs = evaluate_objective(space, probe_points(lower, upper))
    params = getattr(space, "params", None)
    return {
        "problem": str(getattr(space, "name", "")), "dimension": int(lower.shape[0]),
        "params": _plain(params if isinstance(params, dict) else {}),
        "n_ieq": int(getattr(space, "n_ieq", 0) or 0), "n_eq": int(getattr(space, "n_eq", 0) or 0),
        "probe": None if costs is None else [float(c) for c in costs],
    }


# ---------------------------------------------------------------------------------- generator
def check_generator_state(state: Any) -> None:
    """Refuse anything but a well-formed ``PCG64`` state (the generator of every run)."""
    ok = (isinstance(state, dict) and set(state) == {"bit_generator", "state", "has_uint32", "uinteger"}
          and state["bit_generator"] == "PCG64" and isinstance(state["state"], dict)
          and set(state["state"]) == {"state", "inc"}
          and all(_is_whole(v) and 0 <= v < 2**128 for v in state["state"].values())
          and state["state"]["inc"] % 2 == 1
          and state["has_uint32"] in (0, 1) and _is_whole(state["has_uint32"])
          and _is_whole(state["uinteger"]) and 0 <= state["uinteger"] < 2**32)
    if ok:
        try:
            np.random.PCG64().state = state
        except (TypeError, ValueError, OverflowError):
            ok = False
    if not ok:
        raise ConfigError("field rng_state: not the state of a PCG64 generator")


# ---------------------------------------------------------------------------------- temporaries
def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove the temporary files (``.NAME.PID.*.tmp``) that an atomic write of ``path`` by a
    process no longer running left behind; returns them."""
    removed = []
    pattern = os.path.join(glob.escape(str(path.parent)), "." + glob.escape(path.name) + ".*.tmp")
    for candidate in glob.glob(pattern):
        pid_text = Path(candidate).name[len(path.name) + 2:].split(".", 1)[0]
        if not pid_text.isdigit() or _alive(int(pid_text)):
            continue
        try:
            if not os.path.islink(candidate) and os.path.isfile(candidate):
                os.unlink(candidate)
                removed.append(Path(candidate))
        except OSError:
            pass
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True
    return True


# ---------------------------------------------------------------------------------- encoding
def content_checksum(content: bytes, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of the content and of every array's name, dtype, shape and bytes."""
    h = hashlib.sha256()
    h.update(len(content).to_bytes(8, "little"))
    h.update(content)
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(json.dumps([name, a.dtype.str, list(a.shape)]).encode("ascii"))
        h.update(a.tobytes())
    return h.hexdigest()


_END_OF_DIRECTORY = b"PK\x05\x06"
_SEAL_SIZE = 64


def seal_archive(archive: bytes) -> bytes:
    """``archive`` (a zip without comment) with the SHA-256 of its bytes as its zip comment, so
    that a change to any byte of the file, the zip's own bookkeeping included, is detected."""
    if archive[-22:-18] != _END_OF_DIRECTORY or archive[-2:] != b"\x00\x00":
        raise ValueError("seal_archive: expects a zip archive without a comment")
    digest = hashlib.sha256(archive).hexdigest().encode("ascii")
    return archive[:-2] + len(digest).to_bytes(2, "little") + digest


def unseal_archive(data: bytes) -> bytes:
    """The archive :func:`seal_archive` sealed, once its digest is checked."""
    end = len(data) - _SEAL_SIZE - 22
    if end < 0 or data[end:end + 4] != _END_OF_DIRECTORY or data[-_SEAL_SIZE - 2:-_SEAL_SIZE] != (
            _SEAL_SIZE).to_bytes(2, "little"):
        raise ConfigError("not a metaswarm checkpoint (unreadable, truncated or damaged)")
    archive = data[:-_SEAL_SIZE - 2] + b"\x00\x00"
    if hashlib.sha256(archive).hexdigest().encode("ascii") != data[-_SEAL_SIZE:]:
        raise ConfigError("the checkpoint's checksum does not match its content: the file was changed or damaged "
                          "after it was written")
    return archive


def _text_array(text: str) -> np.ndarray:
    return np.frombuffer(text.encode("utf-8"), dtype=np.uint8)


def _encode(value: Any, arrays: dict[str, np.ndarray], where: str) -> Any:
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in _NUMERIC_KINDS:
            raise TypeError(f"checkpoint field {where}: an array of {value.dtype} cannot be saved (numbers only)")
        name = f"a{len(arrays)}"
        arrays[name] = np.ascontiguousarray(value)
        return {"$array": name}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str) or k.startswith("$"):
                raise TypeError(f"checkpoint field {where}: key {k!r} cannot be saved (a string not starting with $)")
            out[k] = _encode(v, arrays, f"{where}.{k}")
        return out
    if isinstance(value, tuple):
        return {"$tuple": [_encode(v, arrays, where) for v in value]}
    if isinstance(value, list):
        return [_encode(v, arrays, where) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"checkpoint field {where}: a {type(value).__name__} cannot be saved (plain data only)")


def _decode(value: Any, arrays: dict[str, np.ndarray], used: set[str], where: str) -> Any:
    if isinstance(value, dict):
        if set(value) == {"$array"}:
            name = value["$array"]
            if not isinstance(name, str) or name not in arrays or name in used:
                raise ConfigError(f"field {where}: refers to a missing array {shorten(repr(name), 20)}")
            used.add(name)
            return arrays[name]
        if set(value) == {"$tuple"} and isinstance(value["$tuple"], list):
            return tuple(_decode(v, arrays, used, where) for v in value["$tuple"])
        if any(k.startswith("$") for k in value):
            raise ConfigError(f"field {where}: unknown tag {shorten(repr(sorted(value)), 40)}")
        return {k: _decode(v, arrays, used, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, list):
        return [_decode(v, arrays, used, where) for v in value]
    return value


def _read_archive(data: bytes) -> tuple[Any, bytes, dict[str, np.ndarray]]:
    from metaswarm.base.limits import format_bytes, max_input_bytes

    cap = max_input_bytes()
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        infos = archive.infolist()
        total = sum(info.file_size for info in infos)
        if total > cap:
            raise ConfigError(f"its members expand to {format_bytes(total)}, over the {format_bytes(cap)} limit of input "
                              f"files; set METASWARM_MAX_INPUT_MB to allow more")
        names = [info.filename for info in infos]
        if len(set(names)) != len(names) or not all(n.endswith(".npy") for n in names):
            raise ConfigError("not a metaswarm checkpoint (unexpected members)")
        members = {}
        for info in infos:
            with archive.open(info) as fh:
                members[info.filename[:-4]] = np.lib.format.read_array(fh, allow_pickle=False)
    except ConfigError:
        raise
    except Exception:  # a zip or .npy that does not parse, a CRC that fails, an object array
        raise ConfigError("not a metaswarm checkpoint (unreadable, truncated or damaged)") from None
    for name in ("header", "content"):
        if name not in members or members[name].dtype != np.uint8 or members[name].ndim != 1:
            raise ConfigError(f"not a metaswarm checkpoint (no {name})")
    try:
        header = json.loads(members.pop("header").tobytes().decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise ConfigError("not a metaswarm checkpoint (unreadable header)") from None
    content = members.pop("content").tobytes()
    for name, a in members.items():
        if not (name[:1] == "a" and name[1:].isdigit()) or a.dtype.kind not in _NUMERIC_KINDS:
            raise ConfigError(f"not a metaswarm checkpoint (member {shorten(name, 20)})")
    return header, content, members


def _check_names(data: Any, names: tuple[str, ...], where: str) -> None:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: must be a table")
    missing = [n for n in names if n not in data]
    if missing:
        raise ConfigError(f"{where}: missing field(s) {', '.join(missing)}")
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ConfigError(f"{where}: unknown field(s) {shorten(', '.join(unknown), 80)}")


def _check_type(name: str, value: Any, kind: type) -> None:
    if not isinstance(value, kind):
        raise ConfigError(f"field {name}: must be a {kind.__name__}, got {type(value).__name__}")


def _is_whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _whole(name: str, value: Any, minimum: int) -> int:
    if not (_is_whole(value) and value >= minimum):
        raise ConfigError(f"field {name} = {shorten(repr(value), 40)}: must be a whole number >= {minimum}")
    return value


def _float_vector(name: str, value: Any, size: int | None = None) -> np.ndarray:
    if not (isinstance(value, np.ndarray) and value.ndim == 1 and value.dtype.kind == "f" and value.shape[0] >= 1
            and (size is None or value.shape[0] == size)):
        raise ConfigError(f"field {name}: must be a float array of shape ({size if size else 'd'},); got {_describe(value)}")
    return value


def _describe(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return f"an array of {value.dtype} of shape {value.shape}"
    return f"a {type(value).__name__}"


def _floats(values) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def _plain(value: Any) -> Any:
    """``value`` as JSON data (tuples as lists, numpy scalars as numbers), to compare saved and live values."""
    try:
        return json.loads(json.dumps(value, default=lambda v: v.tolist() if hasattr(v, "tolist") else repr(v)))
    except (TypeError, ValueError):
        return repr(value)
