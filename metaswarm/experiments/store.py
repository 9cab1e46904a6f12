"""The store: one JSON record per run, written atomically, with a checksum of its content.

Layout under the output directory::

    records/<section>/<problem>/<algorithm>/run-0000.json

A record holds ``format``, ``key`` (hash of what determines the run's numbers: problem,
algorithm, termination, seed), ``task`` (section, labels, run index, seed), ``run_spec`` (a
complete :class:`~metaswarm.tools.config.RunSpec`: ``metaswarm run --config`` repeats the run
alone), ``command`` (the same as a ``metaswarm run`` command line, for named algorithms),
``result`` (:meth:`Result.to_dict <metaswarm.core.result.Result.to_dict>`), ``metrics`` (from the
``metaswarm_solution_metrics`` hook), ``cpu_s`` (CPU time of the run in its worker) and ``checksum`` (SHA-256 of the canonical JSON of all
the rest). A record that does not parse, lacks a field or fails its checksum is *corrupt*: it
is never used; ``--resume`` moves it aside (``*.corrupt``) and redoes the run.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from metaswarm.base.errors import MetaswarmError, shorten
from metaswarm.base.io import MAX_SLUG, check_no_links, prepare_out_dir, slug, sync_files, write_text_atomic  # noqa: F401 (slug, MAX_SLUG: re-exported)

RECORD_FORMAT = "metaswarm-run-record/1"
#: Seconds between flushes of new records to disk (see :meth:`Store.write`).
SYNC_INTERVAL = 1.0
RECORD_FIELDS = ("format", "key", "task", "run_spec", "command", "result", "metrics", "cpu_s", "checksum")


def canonical(data: Any) -> str:
    """Canonical JSON (sorted keys, no spaces): what keys and checksums are computed over."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def digest(data: Any) -> str:
    return hashlib.sha256(canonical(data).encode("ascii")).hexdigest()


def plain(value: Any) -> Any:
    """JSON-safe copy of hook output: numpy scalars/arrays to Python, non-finite floats to strings."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")
    if value is None or isinstance(value, str):
        return value
    return str(value)


@dataclass
class Task:
    """One run to do: its identity, its complete run spec and its key."""

    section: str
    problem_label: str
    algorithm_label: str
    run: int
    seed: int
    run_spec: dict[str, Any]
    key: str
    path: str  # record path relative to the output directory

    def identity(self) -> dict[str, Any]:
        return {"section": self.section, "problem": self.problem_label, "algorithm": self.algorithm_label,
                "run": self.run, "seed": self.seed}


def task_key(run_spec: Mapping[str, Any]) -> str:
    """Hash of everything that determines a run's numbers (labels and section do not)."""
    return digest(run_spec)[:32]


class CorruptRecord(Exception):
    """A record that cannot be trusted; the message says why."""


def make_record(task: Task, payload: Mapping[str, Any]) -> dict[str, Any]:
    record = {
        "format": RECORD_FORMAT,
        "key": task.key,
        "task": task.identity(),
        "run_spec": task.run_spec,
        "command": run_command(task.run_spec),
        "result": payload["result"],
        "metrics": payload["metrics"],
        "cpu_s": payload["cpu_s"],
    }
    record["checksum"] = digest(record)
    return record


def run_command(run_spec: Mapping[str, Any]) -> str | None:
    """The ``metaswarm run`` command line that repeats a run (optimisation runs of named algorithms only)."""
    algorithm = run_spec["algorithm"]
    if "name" not in algorithm or "phases" in algorithm or run_spec.get("kind", "optimize") != "optimize":
        return None
    import shlex

    def value(v):
        return shlex.quote(v if isinstance(v, str) and not _json_like(v) else json.dumps(v))

    parts = ["metaswarm", "run", "--problem", shlex.quote(run_spec["problem"]["name"])]
    for k, v in run_spec["problem"].get("params", {}).items():
        parts += ["--problem-set", f"{k}={value(v)}"]
    parts += ["--algorithm", shlex.quote(algorithm["name"])]
    for k, v in algorithm.get("params", {}).items():
        parts += ["--set", f"{k}={value(v)}"]
    term = run_spec.get("termination") or {}
    if term.get("iterations") is not None:
        parts += ["--iterations", str(term["iterations"])]
    if term.get("evaluations") is not None:
        parts += ["--evaluations", str(term["evaluations"])]
    if term.get("target") is not None:
        parts += ["--target", repr(term["target"])]
    if term.get("stagnation") is not None or term.get("seconds") is not None:
        return None  # not expressible on the run command line; use run_spec with --config
    parts += ["--seed", str(run_spec["seed"])]
    return " ".join(parts)


def _json_like(text: str) -> bool:
    try:
        json.loads(text)
    except (json.JSONDecodeError, ValueError):
        return False
    return True


def verify(record: Any) -> dict[str, Any]:
    """Return the record if it is complete and its checksum matches; else raise CorruptRecord."""
    if not isinstance(record, dict):
        raise CorruptRecord("not a JSON object")
    missing = [f for f in RECORD_FIELDS if f not in record]
    if missing:
        raise CorruptRecord(f"missing field(s) {', '.join(missing)}")
    if record["format"] != RECORD_FORMAT:
        raise CorruptRecord(f"unknown format {record['format']!r}")
    body = {k: v for k, v in record.items() if k != "checksum"}
    try:
        actual = digest(body)
    except (TypeError, ValueError) as exc:
        raise CorruptRecord(f"content is not plain JSON ({exc})") from None
    if actual != record["checksum"]:
        raise CorruptRecord("checksum mismatch (the file was changed or damaged)")
    return record


def read_record(path: Path) -> dict[str, Any]:
    """Read and verify a record file; CorruptRecord if it cannot be trusted."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise CorruptRecord("not UTF-8 text") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CorruptRecord(f"invalid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}): truncated?") from None
    except RecursionError:
        raise CorruptRecord("nested too deeply to be a record") from None
    except ValueError:  # an integer of more digits than Python converts
        raise CorruptRecord("a number too long to be a record's") from None
    return verify(data)


def record_path(section: str, problem_label: str, algorithm_label: str, run: int) -> str:
    """Where the record of a run lies, relative to the output directory (a function of its identity)."""
    return f"records/{section}/{slug(problem_label)}/{slug(algorithm_label)}/run-{run:04d}.json"


def _home(record: dict[str, Any]) -> str | None:
    task = record.get("task")
    try:
        return record_path(task["section"], task["problem"], task["algorithm"], int(task["run"]))
    except (TypeError, KeyError, ValueError):
        return None


class Store:
    """The records of one experiment output directory."""

    def __init__(self, out: Path, *, sync_interval: float = SYNC_INTERVAL):
        self.out = Path(out)
        self.root = self.out / "records"
        #: seconds between flushes of the records to disk (0: an fsync per record)
        self.sync_interval = sync_interval
        self._unsynced: list[Path] = []
        self._last_sync = time.monotonic()

    def path(self, task: Task) -> Path:
        """Where ``task``'s record lies; refused if a symbolic link was planted on the way."""
        path = self.out / task.path
        check_no_links(self.out, path)
        return path

    def sections(self) -> list[str]:
        """The section folders under ``records/`` (the sections whose records this directory holds)."""
        if not self.root.is_dir() or self.root.is_symlink():
            return []
        return sorted(p.name for p in self.root.iterdir() if p.is_dir() and not p.is_symlink())

    def check_holds_only(self, sections: set[str], experiment: str = "this experiment") -> None:
        """Refuse to continue in a directory that holds the records of sections ``sections`` has
        not (another experiment's, whose report the run would replace)."""
        foreign = [s for s in self.sections() if s not in sections]
        if foreign:
            raise OutDirError(f"--out {shorten(self.out)}: holds records of section(s) {', '.join(foreign[:5])}, which "
                              f"{experiment} has not: another experiment's results, whose report --resume would "
                              f"replace; choose another directory (nothing was changed)")

    def has_records(self) -> bool:
        return self.root.is_dir() and any(self.root.rglob("run-*.json"))

    def status(self, task: Task) -> tuple[str, str]:
        """``("done", "")``, ``("missing", "")``, ``("corrupt", why)`` or ``("other", why)``.

        ``other``: a sound record of a different run (the experiment file changed since).
        """
        path = self.path(task)
        if not path.exists():
            return "missing", ""
        try:
            record = read_record(path)
        except CorruptRecord as exc:
            return "corrupt", str(exc)
        except OSError as exc:
            return "corrupt", f"cannot read ({exc.strerror or exc})"
        if record["key"] != task.key or record["task"] != task.identity():
            home = _home(record)
            if home is not None and home != task.path:
                t = record["task"]
                return "corrupt", (f"misplaced: it is the record of run {t['run']} of {shorten(t['algorithm'], 80)} on "
                                   f"{shorten(t['problem'], 80)} (section {t['section']}), whose place is {home}")
            return "other", "it holds a run of a different configuration"
        return "done", ""

    def quarantine(self, task: Task) -> Path:
        """Move a corrupt record aside (never deleted, never used) and return its new path."""
        path = self.path(task)
        target = path.with_name(path.name + ".corrupt")
        n = 1
        while target.exists():
            n += 1
            target = path.with_name(f"{path.name}.corrupt{n}")
        path.replace(target)
        return target

    def write(self, task: Task, payload: Mapping[str, Any]) -> Path:
        """Write a task's record atomically (complete or absent, whenever the process is killed).

        Records are made durable against a crash of the machine in batches, every
        ``sync_interval`` seconds and at :meth:`sync`, not one fsync each.
        """
        path = self.path(task)
        batched = self.sync_interval > 0
        write_text_atomic(path, json.dumps(make_record(task, payload), indent=1, allow_nan=False), durable=not batched)
        if batched:
            self._unsynced.append(path)
            if time.monotonic() - self._last_sync >= self.sync_interval:
                self.sync()
        return path

    def sync(self) -> None:
        """Flush the records written since the last flush to disk."""
        sync_files(self._unsynced)
        self._unsynced.clear()
        self._last_sync = time.monotonic()

    def load(self, task: Task) -> dict[str, Any]:
        record = read_record(self.path(task))
        if record["key"] != task.key or record["task"] != task.identity():
            raise CorruptRecord("the record belongs to another run")
        return record

    def clean_temporary(self) -> int:
        """Remove temporary files left by writes that a kill interrupted; returns how many.

        A temporary file names the process writing it (``.run-0000.json.<pid>.<random>.tmp``);
        one whose process is alive is never removed.
        """
        n = 0
        if self.root.is_dir() and not self.root.is_symlink():
            for tmp in self.root.rglob(".run-*.tmp"):  # rglob does not descend into linked folders
                if tmp.is_symlink() or _writer_alive(tmp.name):
                    continue
                try:
                    tmp.unlink()
                    n += 1
                except OSError:
                    pass
        return n


def _writer_alive(name: str) -> bool:
    """Whether the process named in a temporary file's name (``.<file>.<pid>.<random>.tmp``) is alive."""
    parts = name.split(".")
    pid = parts[-3] if len(parts) >= 4 else ""
    if not pid.isdigit() or int(pid) == os.getpid():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # alive, another user's
    return True


class OutDirError(MetaswarmError):
    """An output directory cannot take an experiment's records, or already holds another's."""


#: Files an experiment writes at the top of its output directory.
REPORT_FILES = ("REPORT.md", "summary.json", "summary.csv")


def check_resume_or_overwrite(resume: bool, overwrite: bool, error: type[Exception] = OutDirError) -> None:
    """Refuse ``--resume`` with ``--overwrite`` (``error``: the commands raise their usage error,
    checked before any work; :func:`prepare_out` raises :class:`OutDirError` for callers of the API)."""
    if resume and overwrite:
        raise error("--overwrite discards the records that --resume keeps: give one of them")


def prepare_out(out: Path, resume: bool, overwrite: bool = False) -> None:
    """Fail before any work if ``out`` cannot take the records or already holds some (without
    ``resume``); with ``overwrite``, discard an earlier experiment's records, figures and report
    instead (:func:`discard_records`). Call it with the output directory's lock held
    (:func:`metaswarm.base.io.out_dir_lock`) and once everything else has been checked: nothing
    is deleted before then."""
    check_resume_or_overwrite(resume, overwrite)
    prepare_out_dir(out, files=REPORT_FILES, dirs=("records", "figures"))
    for name in REPORT_FILES:
        check_no_links(out, Path(out) / name)
    if overwrite:
        discard_records(out)
    elif not resume and Store(out).has_records():
        raise OutDirError(f"--out {out}: already holds run records; pass --resume to continue that experiment, "
                          f"--overwrite to discard them, or choose another directory")


def discard_records(out: Path) -> None:
    """Remove an earlier experiment's run records (``records/``), figures (``figures/``) and
    report files (:data:`REPORT_FILES`) from ``out``; nothing else there is touched."""
    import shutil

    for name in ("records", "figures"):
        folder = Path(out) / name
        if folder.is_symlink() or folder.is_file():
            raise OutDirError(f"--out {out}: {name} is not a folder; remove it or choose another directory")
        if folder.is_dir():
            shutil.rmtree(folder)
    for name in REPORT_FILES:
        if (Path(out) / name).is_file():
            (Path(out) / name).unlink()
